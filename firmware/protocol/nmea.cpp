#include "firmware/protocol/nmea.h"

#include <charconv>
#include <cmath>

namespace zenith::firmware::protocol {
namespace {

bool is_printable(char c) { return c >= 0x20 && c <= 0x7E; }

// Characters NMEA 0183 reserves for framing, tag blocks and escapes; never inside a field.
bool is_reserved(char c) {
  return c == '$' || c == '*' || c == ',' || c == '!' || c == '\\' || c == '^' || c == '~';
}

std::optional<std::uint8_t> hex_value(char c) {
  if (c >= '0' && c <= '9') return static_cast<std::uint8_t>(c - '0');
  if (c >= 'A' && c <= 'F') return static_cast<std::uint8_t>(c - 'A' + 10);
  if (c >= 'a' && c <= 'f') return static_cast<std::uint8_t>(c - 'a' + 10);
  return std::nullopt;
}

constexpr char kHexDigits[] = "0123456789ABCDEF";

bool is_digit(char c) { return c >= '0' && c <= '9'; }

}  // namespace

const char* to_string(NmeaError error) {
  switch (error) {
    case NmeaError::kNoStart:
      return "no '$' at the start";
    case NmeaError::kTooLong:
      return "sentence longer than 82 characters";
    case NmeaError::kBadCharacter:
      return "bad character";
    case NmeaError::kNoChecksum:
      return "no checksum";
    case NmeaError::kBadChecksumDigits:
      return "bad checksum digits";
    case NmeaError::kChecksumMismatch:
      return "checksum mismatch";
    case NmeaError::kBadAddress:
      return "bad address field";
    case NmeaError::kTooManyFields:
      return "too many fields";
    case NmeaError::kBadValue:
      return "value cannot be written";
    case NmeaError::kBufferTooSmall:
      return "output buffer too small";
  }
  return "unknown NMEA error";
}

SentenceType sentence_type(std::string_view address) {
  if (address == "PASHR") return SentenceType::kPashr;
  if (address == "PRDID") return SentenceType::kPrdid;
  if (address == "PZEN") return SentenceType::kPzen;
  // Standard sentences: a two-letter talker ID ('P' starts proprietary ones) and the type.
  if (address.size() != 5 || address[0] == 'P') return SentenceType::kUnknown;
  const std::string_view formatter = address.substr(2);
  if (formatter == "ZDA") return SentenceType::kZda;
  if (formatter == "RMC") return SentenceType::kRmc;
  if (formatter == "GGA") return SentenceType::kGga;
  return SentenceType::kUnknown;
}

std::uint8_t nmea_checksum(std::string_view text) {
  std::uint8_t sum = 0;
  for (char c : text) sum ^= static_cast<std::uint8_t>(c);
  return sum;
}

Result<Sentence, NmeaError> parse_sentence(std::string_view line) {
  if (line.size() >= 2 && line.substr(line.size() - 2) == "\r\n") {
    line.remove_suffix(2);
  }
  if (line.size() > kMaxLineChars) return NmeaError::kTooLong;
  if (line.empty() || line[0] != '$') return NmeaError::kNoStart;
  for (char c : line) {
    if (!is_printable(c)) return NmeaError::kBadCharacter;
  }
  // "$" + content + "*hh"
  if (line.size() < 4 || line[line.size() - 3] != '*') return NmeaError::kNoChecksum;
  const auto high = hex_value(line[line.size() - 2]);
  const auto low = hex_value(line[line.size() - 1]);
  if (!high || !low) return NmeaError::kBadChecksumDigits;
  const std::string_view content = line.substr(1, line.size() - 4);
  for (char c : content) {
    if (is_reserved(c) && c != ',') return NmeaError::kBadCharacter;
  }
  if (nmea_checksum(content) != static_cast<std::uint8_t>((*high << 4) | *low)) {
    return NmeaError::kChecksumMismatch;
  }

  Sentence sentence;
  std::size_t start = 0;
  bool first = true;
  while (true) {
    const std::size_t comma = content.find(',', start);
    const std::string_view field = content.substr(
        start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
    if (first) {
      sentence.address = field;
      first = false;
    } else if (!sentence.fields.push_back(field)) {
      return NmeaError::kTooManyFields;
    }
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  if (sentence.address.empty()) return NmeaError::kBadAddress;
  for (char c : sentence.address) {
    if (!((c >= 'A' && c <= 'Z') || is_digit(c))) return NmeaError::kBadAddress;
  }
  sentence.type = sentence_type(sentence.address);
  return sentence;
}

std::optional<std::string_view> LineAssembler::push(std::byte byte) {
  const char c = static_cast<char>(byte);
  if (c == '$') {
    if (state_ == State::kInLine) ++stats_.cut_lines;
    buffer_[0] = c;
    length_ = 1;
    binary_ = false;
    state_ = State::kInLine;
    return std::nullopt;
  }
  const bool end_of_line = c == '\r' || c == '\n';
  switch (state_) {
    case State::kIdle:
      if (!end_of_line) ++stats_.junk_bytes;
      return std::nullopt;
    case State::kDiscarding:
      if (end_of_line) state_ = State::kIdle;
      return std::nullopt;
    case State::kInLine:
      break;
  }
  if (end_of_line) {
    state_ = State::kIdle;
    if (binary_) {
      ++stats_.binary_lines;
      return std::nullopt;
    }
    ++stats_.lines;
    return std::string_view(buffer_, length_);
  }
  if (length_ == kMaxLineChars) {
    ++stats_.overlong_lines;
    state_ = State::kDiscarding;
    return std::nullopt;
  }
  if (!is_printable(c)) binary_ = true;
  buffer_[length_++] = c;
  return std::nullopt;
}

void SentenceWriter::append(std::string_view text) {
  if (error_) return;
  if (length_ + text.size() > kMaxSentenceChars) {
    error_ = NmeaError::kTooLong;
    return;
  }
  if (length_ + text.size() > out_.size()) {
    error_ = NmeaError::kBufferTooSmall;
    return;
  }
  for (char c : text) out_[length_++] = c;
}

void SentenceWriter::begin(std::string_view address) {
  length_ = 0;
  error_.reset();
  append("$");
  for (char c : address) {
    if (!((c >= 'A' && c <= 'Z') || is_digit(c))) error_ = NmeaError::kBadAddress;
  }
  append(address);
}

void SentenceWriter::add(std::string_view text) {
  for (char c : text) {
    if (!is_printable(c) || is_reserved(c)) {
      if (!error_) error_ = NmeaError::kBadValue;
      return;
    }
  }
  append(",");
  append(text);
}

void SentenceWriter::add_fixed(double value, int decimals, bool force_sign) {
  if (!std::isfinite(value) || decimals < 0 || decimals > 9) {
    if (!error_) error_ = NmeaError::kBadValue;
    return;
  }
  char text[40];
  const auto [end, ec] =
      std::to_chars(text + 1, text + sizeof(text), value, std::chars_format::fixed, decimals);
  if (ec != std::errc{}) {
    if (!error_) error_ = NmeaError::kBadValue;
    return;
  }
  char* begin = text + 1;
  bool all_zero = true;
  for (const char* p = begin; p != end; ++p) {
    if (is_digit(*p) && *p != '0') all_zero = false;
  }
  if (*begin == '-' && all_zero) ++begin;
  if (force_sign && *begin != '-') *--begin = '+';
  add(std::string_view(begin, static_cast<std::size_t>(end - begin)));
}

void SentenceWriter::add_scientific(double value, int significant_digits) {
  if (!std::isfinite(value) || significant_digits < 1 || significant_digits > 17) {
    if (!error_) error_ = NmeaError::kBadValue;
    return;
  }
  char text[40];
  const auto [end, ec] = std::to_chars(text, text + sizeof(text), value,
                                       std::chars_format::scientific, significant_digits - 1);
  if (ec != std::errc{}) {
    if (!error_) error_ = NmeaError::kBadValue;
    return;
  }
  add(std::string_view(text, static_cast<std::size_t>(end - text)));
}

void SentenceWriter::add_unsigned(std::uint64_t value) {
  char text[24];
  const auto result = std::to_chars(text, text + sizeof(text), value);
  add(std::string_view(text, static_cast<std::size_t>(result.ptr - text)));
}

void SentenceWriter::add_signed(std::int64_t value) {
  char text[24];
  const auto result = std::to_chars(text, text + sizeof(text), value);
  add(std::string_view(text, static_cast<std::size_t>(result.ptr - text)));
}

void SentenceWriter::add_time_of_day(double seconds_of_day) {
  if (!std::isfinite(seconds_of_day) || seconds_of_day < 0.0 || seconds_of_day >= 86400.0) {
    if (!error_) error_ = NmeaError::kBadValue;
    return;
  }
  constexpr std::int64_t kLastMillisecond = 86'400'000 - 1;
  std::int64_t ms = std::llround(seconds_of_day * 1000.0);
  if (ms > kLastMillisecond) ms = kLastMillisecond;
  const auto hours = ms / 3'600'000;
  const auto minutes = ms / 60'000 % 60;
  const auto seconds = ms / 1000 % 60;
  const auto millis = ms % 1000;
  const char text[] = {static_cast<char>('0' + hours / 10),
                       static_cast<char>('0' + hours % 10),
                       static_cast<char>('0' + minutes / 10),
                       static_cast<char>('0' + minutes % 10),
                       static_cast<char>('0' + seconds / 10),
                       static_cast<char>('0' + seconds % 10),
                       '.',
                       static_cast<char>('0' + millis / 100),
                       static_cast<char>('0' + millis / 10 % 10),
                       static_cast<char>('0' + millis % 10)};
  add(std::string_view(text, sizeof(text)));
}

Result<std::string_view, NmeaError> SentenceWriter::finish() {
  if (!error_ && length_ < 1) error_ = NmeaError::kBadAddress;
  if (error_) return *error_;
  const std::uint8_t sum = nmea_checksum(std::string_view(out_.data() + 1, length_ - 1));
  const char tail[] = {'*', kHexDigits[sum >> 4], kHexDigits[sum & 0x0F], '\r', '\n'};
  append(std::string_view(tail, sizeof(tail)));
  if (error_) return *error_;
  return std::string_view(out_.data(), length_);
}

std::optional<double> parse_decimal(std::string_view text) {
  std::size_t i = 0;
  bool negative = false;
  if (i < text.size() && (text[i] == '+' || text[i] == '-')) {
    negative = text[i] == '-';
    ++i;
  }
  const std::size_t digits_start = i;
  std::size_t digits = 0;
  bool point = false;
  for (; i < text.size(); ++i) {
    if (is_digit(text[i])) {
      ++digits;
    } else if (text[i] == '.' && !point) {
      point = true;
    } else {
      return std::nullopt;
    }
  }
  if (digits == 0) return std::nullopt;
  double value = 0.0;
  const char* first = text.data() + digits_start;
  const char* last = text.data() + text.size();
  const auto [end, ec] = std::from_chars(first, last, value, std::chars_format::fixed);
  if (ec != std::errc{} || end != last) return std::nullopt;
  return negative ? -value : value;
}

std::optional<std::uint32_t> parse_unsigned(std::string_view text) {
  if (text.empty()) return std::nullopt;
  for (char c : text) {
    if (!is_digit(c)) return std::nullopt;
  }
  std::uint32_t value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc{} || end != text.data() + text.size()) return std::nullopt;
  return value;
}

}  // namespace zenith::firmware::protocol
