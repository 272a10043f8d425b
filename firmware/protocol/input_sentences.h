// Typed input sentences from the ship's GNSS and INS: --ZDA, --RMC, --GGA (time, date,
// position, fix quality, height) and the carrier attitude $PASHR / $PRDID. Each parser takes
// a verified Sentence (nmea.h), checks the field count, formats and ranges, and returns the
// values with their units in the names. Signs and the mapping to our heading, pitch, roll are
// in firmware/PROTOCOL.md.
#pragma once

#include <cstdint>
#include <optional>

#include "calib/result.h"
#include "firmware/protocol/nmea.h"

namespace zenith::firmware::protocol {

enum class SentenceError : std::uint8_t {
  kWrongType = 1,    // the sentence is not of the type asked for
  kWrongFieldCount,  // too few or too many fields
  kMissingField,     // a required field is empty
  kBadFormat,        // a field is not a number or not in its layout (hhmmss, ddmm.mm)
  kOutOfRange,       // a value outside its physical range
  kBadFlag,          // a status, hemisphere or unit letter is not one of the allowed ones
};

const char* to_string(SentenceError error);

struct UtcTimeOfDay {
  std::uint8_t hour = 0;    // 0..23
  std::uint8_t minute = 0;  // 0..59
  double second = 0.0;      // 0 <= second < 61 (leap second)
  double seconds_of_day() const { return hour * 3600.0 + minute * 60.0 + second; }
};

struct UtcDate {
  std::uint16_t year = 0;  // four digits
  std::uint8_t month = 0;  // 1..12
  std::uint8_t day = 0;    // 1..31, checked against the month
};

// $--ZDA,hhmmss.ss,dd,mm,yyyy,zh,zm: time and date (the local zone fields are ignored).
struct ZdaSentence {
  UtcTimeOfDay utc_time;
  UtcDate utc_date;
};

// Geodetic position; latitude north positive, longitude east positive.
struct GeodeticPosition {
  double latitude_deg = 0.0;   // -90..90
  double longitude_deg = 0.0;  // -180..180
};

// $--RMC: time, date, status and position (speed and course are not used).
struct RmcSentence {
  UtcTimeOfDay utc_time;
  UtcDate utc_date;
  bool valid = false;                        // status 'A'; 'V' means a warning (no fix)
  std::optional<GeodeticPosition> position;  // empty when the receiver sent no position
};

// $--GGA: time, position, fix quality and height.
struct GgaSentence {
  UtcTimeOfDay utc_time;
  std::uint8_t fix_quality = 0;  // 0 no fix, 1 GPS, 2 DGPS, ... 8 simulation
  std::uint8_t satellites = 0;
  std::optional<GeodeticPosition> position;  // required when fix_quality > 0
  double altitude_msl_m = 0.0;               // antenna altitude above mean sea level (geoid)
  std::optional<double> geoid_separation_m;  // geoid above the WGS-84 ellipsoid
  // Height above the WGS-84 ellipsoid = altitude_msl_m + geoid_separation_m (the altitude
  // alone when the receiver gives no separation). This is the site height the observed
  // places use.
  double ellipsoidal_height_m() const { return altitude_msl_m + geoid_separation_m.value_or(0.0); }
};

// $PASHR,hhmmss.sss,heading,T,roll,pitch,heave,roll_acc,pitch_acc,heading_acc,gnss,ins: the
// INS attitude; with the INS set to Tait-Bryan angles its heading, pitch (bow up positive)
// and roll (starboard down positive) are ours (frames.md) without sign changes.
struct PashrSentence {
  UtcTimeOfDay utc_time;
  double heading_deg = 0.0;  // true heading, 0 <= h < 360
  double roll_deg = 0.0;     // -180..180, starboard down positive
  double pitch_deg = 0.0;    // -90..90, bow up positive
  std::optional<double> heave_m;
  std::optional<double> sigma_roll_deg;
  std::optional<double> sigma_pitch_deg;
  std::optional<double> sigma_heading_deg;
  std::optional<std::uint8_t> gnss_quality;  // 0..6 (the sender's code, reported as is)
  std::optional<std::uint8_t> ins_status;    // 0..4 (the sender's code, reported as is)
};

// $PRDID,pitch,roll,heading: the INS attitude without time (taken at reception).
struct PrdidSentence {
  double pitch_deg = 0.0;    // -90..90, bow up positive
  double roll_deg = 0.0;     // -180..180, starboard down positive
  double heading_deg = 0.0;  // 0 <= h < 360
};

Result<ZdaSentence, SentenceError> parse_zda(const Sentence& sentence);
Result<RmcSentence, SentenceError> parse_rmc(const Sentence& sentence);
Result<GgaSentence, SentenceError> parse_gga(const Sentence& sentence);
Result<PashrSentence, SentenceError> parse_pashr(const Sentence& sentence);
Result<PrdidSentence, SentenceError> parse_prdid(const Sentence& sentence);

// Field parsers shared by the sentences: hhmmss[.s...] and the angle ranges.
Result<UtcTimeOfDay, SentenceError> parse_utc_time(std::string_view text);
// A number in [min_value, max_value] (an empty field is kMissingField).
Result<double, SentenceError> parse_in_range(std::string_view text, double min_value,
                                             double max_value);
// A true heading in degrees, 0 <= h < 360 (360 itself is accepted and wrapped to 0).
Result<double, SentenceError> parse_heading_deg(std::string_view text);

}  // namespace zenith::firmware::protocol
