// ISO 8601 UTC instants <-> ns since 1970, for frame-file time keywords.
#include <cstdio>

#include "hal/frame_file/frame_file.h"

namespace zenith::hal {
namespace {

constexpr std::int64_t kNsPerSecond = 1'000'000'000;
constexpr std::int64_t kSecondsPerDay = 86'400;

constexpr bool is_leap_year(std::int64_t year) {
  return (year % 4 == 0 && year % 100 != 0) || year % 400 == 0;
}

constexpr int days_in_month(std::int64_t year, int month) {
  constexpr int kDays[12] = {31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  return month == 2 && is_leap_year(year) ? 29 : kDays[month - 1];
}

// Leap days in the years [1, year), counted in the proleptic Gregorian calendar.
constexpr std::int64_t leap_days_before(std::int64_t year) {
  const std::int64_t y = year - 1;
  return y / 4 - y / 100 + y / 400;
}

constexpr std::int64_t days_since_1970(std::int64_t year, int month, int day) {
  std::int64_t days = 365 * (year - 1970) + leap_days_before(year) - leap_days_before(1970);
  for (int m = 1; m < month; ++m) days += days_in_month(year, m);
  return days + day - 1;
}
static_assert(days_since_1970(2000, 3, 1) == 11017);

// Reads exactly `count` decimal digits starting at `pos`.
bool read_digits(std::string_view text, std::size_t pos, std::size_t count, int& value) {
  if (pos + count > text.size()) return false;
  value = 0;
  for (std::size_t i = 0; i < count; ++i) {
    const char c = text[pos + i];
    if (c < '0' || c > '9') return false;
    value = value * 10 + (c - '0');
  }
  return true;
}

}  // namespace

HalError parse_iso_utc(std::string_view text, std::int64_t& unix_ns) {
  int year = 0;
  int month = 0;
  int day = 0;
  if (!read_digits(text, 0, 4, year) || text.size() < 10 || text[4] != '-' ||
      !read_digits(text, 5, 2, month) || text[7] != '-' || !read_digits(text, 8, 2, day)) {
    return HalError::kInvalidArgument;
  }
  if (month < 1 || month > 12 || day < 1 || day > days_in_month(year, month)) {
    return HalError::kInvalidArgument;
  }
  int hour = 0;
  int minute = 0;
  int second = 0;
  std::int64_t fraction_ns = 0;
  std::size_t pos = 10;
  if (pos < text.size() && text[pos] == 'T') {
    if (!read_digits(text, 11, 2, hour) || text.size() < 19 || text[13] != ':' ||
        !read_digits(text, 14, 2, minute) || text[16] != ':' || !read_digits(text, 17, 2, second)) {
      return HalError::kInvalidArgument;
    }
    if (hour > 23 || minute > 59 || second > 60) return HalError::kInvalidArgument;
    pos = 19;
    if (pos < text.size() && text[pos] == '.') {
      ++pos;
      std::int64_t scale = kNsPerSecond / 10;
      const std::size_t first_digit = pos;
      while (pos < text.size() && text[pos] >= '0' && text[pos] <= '9') {
        fraction_ns += (text[pos] - '0') * scale;
        scale /= 10;
        ++pos;
      }
      if (pos == first_digit) return HalError::kInvalidArgument;
    }
  }
  if (pos < text.size() && text[pos] == 'Z') ++pos;
  if (pos != text.size()) return HalError::kInvalidArgument;

  const std::int64_t seconds = days_since_1970(year, month, day) * kSecondsPerDay +
                               std::int64_t{hour} * 3600 + std::int64_t{minute} * 60 + second;
  // Nanoseconds since 1970 in 64 bits reach only the years 1677..2262.
  std::int64_t ns = 0;
  if (__builtin_mul_overflow(seconds, kNsPerSecond, &ns) ||
      __builtin_add_overflow(ns, fraction_ns, &ns)) {
    return HalError::kInvalidArgument;
  }
  unix_ns = ns;
  return HalError::kNone;
}

HalError format_iso_utc(std::int64_t unix_ns, std::span<char> out) {
  if (out.size() < kIsoUtcCapacity) return HalError::kInvalidArgument;
  // Floor division so that instants before 1970 still format correctly.
  std::int64_t seconds = unix_ns / kNsPerSecond;
  std::int64_t sub_ns = unix_ns % kNsPerSecond;
  if (sub_ns < 0) {
    sub_ns += kNsPerSecond;
    --seconds;
  }
  std::int64_t days = seconds / kSecondsPerDay;
  std::int64_t second_of_day = seconds % kSecondsPerDay;
  if (second_of_day < 0) {
    second_of_day += kSecondsPerDay;
    --days;
  }
  std::int64_t year = 1970;
  while (days < 0) {
    --year;
    days += is_leap_year(year) ? 366 : 365;
  }
  while (days >= (is_leap_year(year) ? 366 : 365)) {
    days -= is_leap_year(year) ? 366 : 365;
    ++year;
  }
  int month = 1;
  while (days >= days_in_month(year, month)) {
    days -= days_in_month(year, month);
    ++month;
  }
  if (year < 0 || year > 9999) return HalError::kInvalidArgument;
  std::snprintf(out.data(), out.size(), "%04d-%02d-%02dT%02d:%02d:%02d.%06dZ",
                static_cast<int>(year), month, static_cast<int>(days) + 1,
                static_cast<int>(second_of_day / 3600), static_cast<int>(second_of_day / 60 % 60),
                static_cast<int>(second_of_day % 60), static_cast<int>(sub_ns / 1000));
  return HalError::kNone;
}

}  // namespace zenith::hal
