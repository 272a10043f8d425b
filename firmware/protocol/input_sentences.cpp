#include "firmware/protocol/input_sentences.h"

#include <cmath>

namespace zenith::firmware::protocol {
namespace {

bool all_digits(std::string_view text) {
  if (text.empty()) return false;
  for (char c : text) {
    if (c < '0' || c > '9') return false;
  }
  return true;
}

int two_digits(std::string_view text, std::size_t at) {
  return (text[at] - '0') * 10 + (text[at + 1] - '0');
}

bool is_leap_year(int year) { return (year % 4 == 0 && year % 100 != 0) || year % 400 == 0; }

int days_in_month(int year, int month) {
  constexpr int kDays[] = {31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  return month == 2 && is_leap_year(year) ? 29 : kDays[month - 1];
}

Result<UtcDate, SentenceError> make_date(int year, int month, int day) {
  if (month < 1 || month > 12) return SentenceError::kOutOfRange;
  if (day < 1 || day > days_in_month(year, month)) return SentenceError::kOutOfRange;
  return UtcDate{static_cast<std::uint16_t>(year), static_cast<std::uint8_t>(month),
                 static_cast<std::uint8_t>(day)};
}

// ddmmyy as RMC sends it; two-digit years 80..99 are 1980..1999, 00..79 are 2000..2079.
Result<UtcDate, SentenceError> parse_ddmmyy(std::string_view text) {
  if (text.empty()) return SentenceError::kMissingField;
  if (text.size() != 6 || !all_digits(text)) return SentenceError::kBadFormat;
  const int yy = two_digits(text, 4);
  return make_date(yy >= 80 ? 1900 + yy : 2000 + yy, two_digits(text, 2), two_digits(text, 0));
}

// ddmm.mmm (latitude, degree_digits 2) or dddmm.mmm (longitude, degree_digits 3).
Result<double, SentenceError> parse_degrees_minutes(std::string_view text,
                                                    std::size_t degree_digits) {
  if (text.empty()) return SentenceError::kMissingField;
  const std::size_t point = text.find('.');
  const std::size_t whole = point == std::string_view::npos ? text.size() : point;
  if (whole != degree_digits + 2 || !all_digits(text.substr(0, whole))) {
    return SentenceError::kBadFormat;
  }
  const auto minutes = parse_decimal(text.substr(degree_digits));
  if (!minutes || *minutes >= 60.0) return SentenceError::kBadFormat;
  int degrees = 0;
  for (std::size_t i = 0; i < degree_digits; ++i) degrees = degrees * 10 + (text[i] - '0');
  return degrees + *minutes / 60.0;
}

Result<GeodeticPosition, SentenceError> parse_position(const Sentence& s, std::size_t first) {
  const auto latitude = parse_degrees_minutes(s.fields[first], 2);
  if (!latitude) return latitude.error();
  const auto longitude = parse_degrees_minutes(s.fields[first + 2], 3);
  if (!longitude) return longitude.error();
  const std::string_view north_south = s.fields[first + 1];
  const std::string_view east_west = s.fields[first + 3];
  if (north_south != "N" && north_south != "S") return SentenceError::kBadFlag;
  if (east_west != "E" && east_west != "W") return SentenceError::kBadFlag;
  GeodeticPosition position{north_south == "S" ? -*latitude : *latitude,
                            east_west == "W" ? -*longitude : *longitude};
  if (std::fabs(position.latitude_deg) > 90.0 || std::fabs(position.longitude_deg) > 180.0) {
    return SentenceError::kOutOfRange;
  }
  return position;
}

bool position_fields_empty(const Sentence& s, std::size_t first) {
  for (std::size_t i = first; i < first + 4; ++i) {
    if (!s.fields[i].empty()) return false;
  }
  return true;
}

// An optional number: empty is "not given"; otherwise it must parse and lie in range.
Result<std::optional<double>, SentenceError> parse_optional(std::string_view text, double min_value,
                                                            double max_value) {
  if (text.empty()) return std::optional<double>{};
  const auto value = parse_in_range(text, min_value, max_value);
  if (!value) return value.error();
  return std::optional<double>{*value};
}

Result<std::optional<std::uint8_t>, SentenceError> parse_optional_code(std::string_view text,
                                                                       std::uint32_t max_value) {
  if (text.empty()) return std::optional<std::uint8_t>{};
  const auto value = parse_unsigned(text);
  if (!value) return SentenceError::kBadFormat;
  if (*value > max_value) return SentenceError::kOutOfRange;
  return std::optional<std::uint8_t>{static_cast<std::uint8_t>(*value)};
}

// Largest physically sensible magnitudes for values without a natural bound.
constexpr double kMaxAccuracyDeg = 180.0;
constexpr double kMaxHeaveM = 100.0;
constexpr double kMinAltitudeM = -1000.0;
constexpr double kMaxAltitudeM = 100000.0;
constexpr double kMaxGeoidSeparationM = 200.0;

}  // namespace

const char* to_string(SentenceError error) {
  switch (error) {
    case SentenceError::kWrongType:
      return "wrong sentence type";
    case SentenceError::kWrongFieldCount:
      return "wrong field count";
    case SentenceError::kMissingField:
      return "missing field";
    case SentenceError::kBadFormat:
      return "bad field format";
    case SentenceError::kOutOfRange:
      return "value out of range";
    case SentenceError::kBadFlag:
      return "bad flag";
  }
  return "unknown sentence error";
}

Result<UtcTimeOfDay, SentenceError> parse_utc_time(std::string_view text) {
  if (text.empty()) return SentenceError::kMissingField;
  if (text.size() < 6 || !all_digits(text.substr(0, 6))) return SentenceError::kBadFormat;
  if (text.size() > 6 && (text[6] != '.' || !all_digits(text.substr(7)))) {
    return SentenceError::kBadFormat;
  }
  const auto second = parse_decimal(text.substr(4));
  if (!second) return SentenceError::kBadFormat;
  const int hour = two_digits(text, 0);
  const int minute = two_digits(text, 2);
  if (hour > 23 || minute > 59 || *second >= 61.0) return SentenceError::kOutOfRange;
  return UtcTimeOfDay{static_cast<std::uint8_t>(hour), static_cast<std::uint8_t>(minute), *second};
}

Result<double, SentenceError> parse_in_range(std::string_view text, double min_value,
                                             double max_value) {
  if (text.empty()) return SentenceError::kMissingField;
  const auto value = parse_decimal(text);
  if (!value) return SentenceError::kBadFormat;
  if (!(*value >= min_value && *value <= max_value)) return SentenceError::kOutOfRange;
  return *value;
}

Result<double, SentenceError> parse_heading_deg(std::string_view text) {
  const auto heading = parse_in_range(text, 0.0, 360.0);
  if (!heading) return heading.error();
  return *heading == 360.0 ? 0.0 : *heading;
}

Result<ZdaSentence, SentenceError> parse_zda(const Sentence& s) {
  if (s.type != SentenceType::kZda) return SentenceError::kWrongType;
  if (s.fields.size() != 6) return SentenceError::kWrongFieldCount;
  const auto time = parse_utc_time(s.fields[0]);
  if (!time) return time.error();
  for (std::size_t i = 1; i <= 3; ++i) {
    if (s.fields[i].empty()) return SentenceError::kMissingField;
  }
  if (s.fields[1].size() != 2 || !all_digits(s.fields[1]) || s.fields[2].size() != 2 ||
      !all_digits(s.fields[2]) || s.fields[3].size() != 4 || !all_digits(s.fields[3])) {
    return SentenceError::kBadFormat;
  }
  const int year = static_cast<int>(*parse_unsigned(s.fields[3]));
  const auto date = make_date(year, two_digits(s.fields[2], 0), two_digits(s.fields[1], 0));
  if (!date) return date.error();
  return ZdaSentence{*time, *date};
}

Result<RmcSentence, SentenceError> parse_rmc(const Sentence& s) {
  if (s.type != SentenceType::kRmc) return SentenceError::kWrongType;
  // 11 fields (NMEA 2.0), 12 with the mode indicator (2.3), 13 with the navigational status.
  if (s.fields.size() < 11 || s.fields.size() > 13) return SentenceError::kWrongFieldCount;
  RmcSentence rmc;
  const auto time = parse_utc_time(s.fields[0]);
  if (!time) return time.error();
  rmc.utc_time = *time;
  if (s.fields[1] != "A" && s.fields[1] != "V") return SentenceError::kBadFlag;
  rmc.valid = s.fields[1] == "A";
  if (!position_fields_empty(s, 2)) {
    const auto position = parse_position(s, 2);
    if (!position) return position.error();
    rmc.position = *position;
  } else if (rmc.valid) {
    return SentenceError::kMissingField;
  }
  const auto date = parse_ddmmyy(s.fields[8]);
  if (!date) return date.error();
  rmc.utc_date = *date;
  return rmc;
}

Result<GgaSentence, SentenceError> parse_gga(const Sentence& s) {
  if (s.type != SentenceType::kGga) return SentenceError::kWrongType;
  if (s.fields.size() != 14) return SentenceError::kWrongFieldCount;
  GgaSentence gga;
  const auto time = parse_utc_time(s.fields[0]);
  if (!time) return time.error();
  gga.utc_time = *time;
  if (s.fields[5].empty()) return SentenceError::kMissingField;
  const auto quality = parse_unsigned(s.fields[5]);
  if (!quality) return SentenceError::kBadFormat;
  if (*quality > 8) return SentenceError::kOutOfRange;
  gga.fix_quality = static_cast<std::uint8_t>(*quality);
  if (!s.fields[6].empty()) {
    const auto satellites = parse_unsigned(s.fields[6]);
    if (!satellites) return SentenceError::kBadFormat;
    if (*satellites > 99) return SentenceError::kOutOfRange;
    gga.satellites = static_cast<std::uint8_t>(*satellites);
  }
  if (gga.fix_quality == 0) return gga;  // no fix: position and height are not used
  const auto position = parse_position(s, 1);
  if (!position) return position.error();
  gga.position = *position;
  const auto altitude = parse_in_range(s.fields[8], kMinAltitudeM, kMaxAltitudeM);
  if (!altitude) return altitude.error();
  if (s.fields[9] != "M") return SentenceError::kBadFlag;
  gga.altitude_msl_m = *altitude;
  const auto separation = parse_optional(s.fields[10], -kMaxGeoidSeparationM, kMaxGeoidSeparationM);
  if (!separation) return separation.error();
  if (*separation && s.fields[11] != "M") return SentenceError::kBadFlag;
  gga.geoid_separation_m = *separation;
  return gga;
}

Result<PashrSentence, SentenceError> parse_pashr(const Sentence& s) {
  if (s.type != SentenceType::kPashr) return SentenceError::kWrongType;
  // 10 fields in older receivers, 11 with the INS status flag.
  if (s.fields.size() != 10 && s.fields.size() != 11) return SentenceError::kWrongFieldCount;
  PashrSentence pashr;
  const auto time = parse_utc_time(s.fields[0]);
  if (!time) return time.error();
  pashr.utc_time = *time;
  const auto heading = parse_heading_deg(s.fields[1]);
  if (!heading) return heading.error();
  pashr.heading_deg = *heading;
  if (s.fields[2] != "T") return SentenceError::kBadFlag;
  const auto roll = parse_in_range(s.fields[3], -180.0, 180.0);
  if (!roll) return roll.error();
  pashr.roll_deg = *roll;
  const auto pitch = parse_in_range(s.fields[4], -90.0, 90.0);
  if (!pitch) return pitch.error();
  pashr.pitch_deg = *pitch;
  const auto heave = parse_optional(s.fields[5], -kMaxHeaveM, kMaxHeaveM);
  if (!heave) return heave.error();
  pashr.heave_m = *heave;
  const auto sigma_roll = parse_optional(s.fields[6], 0.0, kMaxAccuracyDeg);
  if (!sigma_roll) return sigma_roll.error();
  pashr.sigma_roll_deg = *sigma_roll;
  const auto sigma_pitch = parse_optional(s.fields[7], 0.0, kMaxAccuracyDeg);
  if (!sigma_pitch) return sigma_pitch.error();
  pashr.sigma_pitch_deg = *sigma_pitch;
  const auto sigma_heading = parse_optional(s.fields[8], 0.0, kMaxAccuracyDeg);
  if (!sigma_heading) return sigma_heading.error();
  pashr.sigma_heading_deg = *sigma_heading;
  const auto gnss = parse_optional_code(s.fields[9], 6);
  if (!gnss) return gnss.error();
  pashr.gnss_quality = *gnss;
  if (s.fields.size() == 11) {
    const auto ins = parse_optional_code(s.fields[10], 4);
    if (!ins) return ins.error();
    pashr.ins_status = *ins;
  }
  return pashr;
}

Result<PrdidSentence, SentenceError> parse_prdid(const Sentence& s) {
  if (s.type != SentenceType::kPrdid) return SentenceError::kWrongType;
  if (s.fields.size() != 3) return SentenceError::kWrongFieldCount;
  const auto pitch = parse_in_range(s.fields[0], -90.0, 90.0);
  if (!pitch) return pitch.error();
  const auto roll = parse_in_range(s.fields[1], -180.0, 180.0);
  if (!roll) return roll.error();
  const auto heading = parse_heading_deg(s.fields[2]);
  if (!heading) return heading.error();
  return PrdidSentence{*pitch, *roll, *heading};
}

}  // namespace zenith::firmware::protocol
