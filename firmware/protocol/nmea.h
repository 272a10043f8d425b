// NMEA 0183 framing for the serial protocol: a streaming line assembler fed with the serial
// port's bytes, the verified split of one sentence into its address and comma fields (the
// `*hh` checksum is required), strict number parsers for field text, and a writer that builds
// outgoing sentences with checksum and CR LF. Fixed memory throughout, no heap.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

#include "calib/fixed_vector.h"
#include "calib/result.h"

namespace zenith::firmware::protocol {

// NMEA 0183 limit: at most 82 characters from '$' to the LF inclusive.
inline constexpr std::size_t kMaxSentenceChars = 82;
// A line without its CR LF: '$' ... '*hh'.
inline constexpr std::size_t kMaxLineChars = kMaxSentenceChars - 2;
// Data fields after the address; 82 characters cannot hold more than 40 commas.
inline constexpr std::size_t kMaxFields = 40;

enum class NmeaError : std::uint8_t {
  kNoStart = 1,        // the line does not begin with '$'
  kTooLong,            // more than kMaxSentenceChars characters
  kBadCharacter,       // a byte outside printable ASCII, or a reserved character in a field
  kNoChecksum,         // no '*hh' at the end (checksums are required on input)
  kBadChecksumDigits,  // the two characters after '*' are not hexadecimal
  kChecksumMismatch,   // the XOR of the characters does not match '*hh'
  kBadAddress,         // the address field is empty or not upper-case letters and digits
  kTooManyFields,      // more than kMaxFields fields
  kBadValue,           // a field to write is not finite or has a reserved character
  kBufferTooSmall,     // the output buffer cannot hold the sentence
};

const char* to_string(NmeaError error);

// Sentence types we read or write; the talker ID of standard sentences is ignored.
enum class SentenceType : std::uint8_t {
  kUnknown,
  kZda,    // --ZDA time and date
  kRmc,    // --RMC recommended minimum (time, date, position)
  kGga,    // --GGA fix data (time, position, quality, altitude)
  kPashr,  // $PASHR INS attitude
  kPrdid,  // $PRDID INS attitude
  kPzen,   // $PZEN our proprietary commands and responses
};

// One verified sentence: views into the line it was parsed from (valid while that line is).
struct Sentence {
  std::string_view address;  // "GPZDA", "PASHR", "PZEN"
  SentenceType type = SentenceType::kUnknown;
  FixedVector<std::string_view, kMaxFields> fields;  // the fields after the address
};

// Classifies an address ("GPGGA", "INZDA", "PASHR", ...).
SentenceType sentence_type(std::string_view address);

// XOR of the characters, as NMEA checksums them (between '$' and '*').
std::uint8_t nmea_checksum(std::string_view text);

// Verifies and splits one line ("$...*hh", with or without a trailing CR LF). Returns the
// sentence, or why it was rejected.
Result<Sentence, NmeaError> parse_sentence(std::string_view line);

// Counters of what the line assembler threw away.
struct AssemblerStats {
  std::uint32_t lines = 0;           // complete lines handed out
  std::uint32_t overlong_lines = 0;  // lines longer than kMaxLineChars, dropped
  std::uint32_t binary_lines = 0;    // lines with a byte outside printable ASCII, dropped
  std::uint32_t cut_lines = 0;       // lines cut off by a new '$' before their CR or LF
  std::uint32_t junk_bytes = 0;      // bytes outside any line (not counting CR and LF)
};

// Assembles lines from a byte stream. A line starts at '$' and ends at CR or LF; junk
// between lines is skipped, a '$' inside a line restarts it, overlong or binary lines are
// dropped and counted.
class LineAssembler {
 public:
  // Feeds one byte. Returns a complete line ("$...", without CR LF) when this byte ended one;
  // the view is valid until the next call.
  std::optional<std::string_view> push(std::byte byte);

  const AssemblerStats& stats() const { return stats_; }

 private:
  enum class State : std::uint8_t { kIdle, kInLine, kDiscarding };

  char buffer_[kMaxLineChars] = {};
  std::size_t length_ = 0;
  State state_ = State::kIdle;
  bool binary_ = false;
  AssemblerStats stats_;
};

// Builds one outgoing sentence in a caller's buffer: begin() writes '$' and the address,
// each add_*() a comma and a field, finish() the '*hh' checksum and CR LF. The first error
// sticks; finish() reports it. Sentences over kMaxSentenceChars are refused.
class SentenceWriter {
 public:
  explicit SentenceWriter(std::span<char> out) : out_(out) {}

  void begin(std::string_view address);
  // A text field; refuses NMEA reserved characters ($ * , ! \ ^ ~) and non-printable bytes.
  void add(std::string_view text);
  void add_empty() { add(std::string_view{}); }
  // A number with `decimals` digits after the point; with force_sign a '+' precedes values
  // >= 0. A value that rounds to zero is written without a sign ("0.00", not "-0.00").
  void add_fixed(double value, int decimals, bool force_sign = false);
  // A number in scientific notation with `significant_digits` digits ("1.234500000e-05").
  void add_scientific(double value, int significant_digits);
  void add_unsigned(std::uint64_t value);
  void add_signed(std::int64_t value);
  // A UTC time of day as hhmmss.sss (seconds of the day, 0 <= seconds_of_day < 86400).
  void add_time_of_day(double seconds_of_day);

  // Characters written so far plus what finish() will add.
  std::size_t finished_length() const { return length_ + 5; }
  Result<std::string_view, NmeaError> finish();

 private:
  void append(std::string_view text);

  std::span<char> out_;
  std::size_t length_ = 0;
  std::optional<NmeaError> error_;
};

// Strict field parsers: no spaces, no exponents, no "inf" or "nan". A decimal is
// [+-]digits[.digits] (or [+-].digits); an unsigned is digits only.
std::optional<double> parse_decimal(std::string_view text);
std::optional<std::uint32_t> parse_unsigned(std::string_view text);

}  // namespace zenith::firmware::protocol
