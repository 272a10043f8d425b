#include "catalog/astrometry.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace zenith::catalog {

std::string_view to_string(AstrometryError error) {
  switch (error) {
    case AstrometryError::kBadTimeString:
      return "time is not ISO 8601 UTC (YYYY-MM-DDThh:mm:ss[.sss]Z)";
    case AstrometryError::kBadDate:
      return "date or time of day out of range (or before 1960)";
    case AstrometryError::kTimeScalesNeeded:
      return "date after the last day the default TAI - UTC and UT1 - UTC are trusted for: "
             "both must be given";
    case AstrometryError::kBadTaiMinusUtc:
      return "TAI - UTC outside 0..100 s or (from 1972) not a whole number of seconds";
    case AstrometryError::kBadDut1:
      return "UT1 - UTC outside -1..1 s";
    case AstrometryError::kBadLatitude:
      return "latitude outside -90..90 deg";
    case AstrometryError::kBadLongitude:
      return "longitude outside -360..360 deg";
    case AstrometryError::kBadHeight:
      return "height outside -1000..10000 m";
    case AstrometryError::kBadPolarMotion:
      return "polar motion beyond 2 arcsec";
    case AstrometryError::kBadPressure:
      return "pressure outside 0..1200 hPa";
    case AstrometryError::kBadTemperature:
      return "temperature outside -90..60 C";
    case AstrometryError::kBadHumidity:
      return "relative humidity outside 0..1";
    case AstrometryError::kBadWavelength:
      return "wavelength outside 0.3..2.0 um";
    case AstrometryError::kBadStar:
      return "star position or motion not finite";
    case AstrometryError::kBadDirection:
      return "direction not a unit vector or below the horizon";
    case AstrometryError::kNotInitialised:
      return "observed-place context not initialised";
  }
  return "unknown astrometry error";
}

std::string_view to_string(TimeWarning warning) {
  switch (warning) {
    case TimeWarning::kNone:
      return "time scales known";
    case TimeWarning::kTaiMinusUtcPastTable:
      return "date past ERFA's leap-second table: TAI - UTC is the table's last value, and a "
             "leap second announced since would be missed";
    case TimeWarning::kOperatorTimeScales:
      return "date past the last day of the default time scales: TAI - UTC and UT1 - UTC are "
             "the operator's values";
  }
  return "unknown time warning";
}

namespace {

constexpr double kRadPerArcsec = std::numbers::pi / (180.0 * 3600.0);
constexpr double kRadPerMas = kRadPerArcsec / 1000.0;
constexpr int kFirstUtcYear = 1960;
constexpr double kFirstUtcJd = 2436934.5;   // 1960-01-01T00:00:00
constexpr int kFirstLeapSecondYear = 1972;  // TAI - UTC is whole seconds from 1972 on
constexpr double kMaxTaiMinusUtcS = 100.0;
constexpr double kMaxDut1S = 1.0;
constexpr double kSecondsPerDay = 86400.0;
constexpr double kUnixEpochJd = 2440587.5;
constexpr std::int64_t kNsPerDay = 86'400'000'000'000;

// ERFA's astrometry functions take eraASTROM* but only read it (ERFA 2.0 is not const-correct).
eraASTROM* erfa_arg(const eraASTROM& astrom) { return const_cast<eraASTROM*>(&astrom); }

bool in_range(double value, double lo, double hi) {
  return std::isfinite(value) && value >= lo && value <= hi;
}

// Reads exactly `digits` decimal digits at text[pos].
bool read_digits(std::string_view text, std::size_t pos, std::size_t digits, int& value) {
  if (pos + digits > text.size()) return false;
  value = 0;
  for (std::size_t i = pos; i < pos + digits; ++i) {
    if (text[i] < '0' || text[i] > '9') return false;
    value = value * 10 + (text[i] - '0');
  }
  return true;
}

}  // namespace

Result<UtcInstant, AstrometryError> utc_from_calendar(int year, int month, int day, int hour,
                                                      int minute, double second) {
  // UTC with leap seconds starts in 1960; ERFA only flags earlier years as dubious.
  if (!std::isfinite(second) || year < kFirstUtcYear) return AstrometryError::kBadDate;
  UtcInstant utc;
  const int status = eraDtf2d("UTC", year, month, day, hour, minute, second, &utc.jd1, &utc.jd2);
  // +1 is ERFA's dubious-year warning (time_scales() decides); +2 and +3 mean a
  // second beyond the end of that day; negative values are invalid fields.
  if (status < 0 || status >= 2) return AstrometryError::kBadDate;
  return utc;
}

UtcInstant utc_from_unix_ns(std::int64_t utc_unix_ns) {
  const std::int64_t days = utc_unix_ns / kNsPerDay;
  const std::int64_t rest_ns = utc_unix_ns % kNsPerDay;
  return {kUnixEpochJd + static_cast<double>(days),
          static_cast<double>(rest_ns) / static_cast<double>(kNsPerDay)};
}

std::optional<CalendarDay> calendar_day(const UtcInstant& utc) {
  CalendarDay day;
  double fraction = 0.0;
  if (!std::isfinite(utc.jd1) || !std::isfinite(utc.jd2) ||
      eraJd2cal(utc.jd1, utc.jd2, &day.year, &day.month, &day.day, &fraction) != 0) {
    return std::nullopt;
  }
  return day;
}

Result<TimeScales, AstrometryError> time_scales(const ObservingConditions& conditions) {
  const UtcInstant utc = conditions.utc;
  if (!std::isfinite(utc.jd1) || !std::isfinite(utc.jd2) || utc.jd1 + utc.jd2 < kFirstUtcJd) {
    return AstrometryError::kBadDate;
  }
  TimeScales t;
  double fraction = 0.0;
  if (eraJd2cal(utc.jd1, utc.jd2, &t.utc_day.year, &t.utc_day.month, &t.utc_day.day, &fraction) !=
      0) {
    return AstrometryError::kBadDate;
  }
  // eraDat: +1 past the years ERFA trusts its table for (it then gives the last value).
  double table_s = 0.0;
  const int table_status =
      eraDat(t.utc_day.year, t.utc_day.month, t.utc_day.day, fraction, &table_s);
  if (table_status < 0) return AstrometryError::kBadDate;
  const std::optional<double>& tai_minus_utc = conditions.tai_minus_utc_s;
  const std::optional<double>& dut1 = conditions.dut1_s;
  const bool past_defaults = t.utc_day > kLastDayOfDefaultTimeScales;
  if (past_defaults && !(tai_minus_utc && dut1)) return AstrometryError::kTimeScalesNeeded;
  if (tai_minus_utc &&
      (!in_range(*tai_minus_utc, 0.0, kMaxTaiMinusUtcS) ||
       (t.utc_day.year >= kFirstLeapSecondYear && *tai_minus_utc != std::round(*tai_minus_utc)))) {
    return AstrometryError::kBadTaiMinusUtc;
  }
  if (dut1 && !in_range(*dut1, -kMaxDut1S, kMaxDut1S)) return AstrometryError::kBadDut1;

  double tai1 = 0.0, tai2 = 0.0;
  if (eraUtctai(utc.jd1, utc.jd2, &tai1, &tai2) < 0) return AstrometryError::kBadDate;
  t.tai_minus_utc_s = tai_minus_utc.value_or(table_s);
  t.dut1_s = dut1.value_or(0.0);
  // The operator's TAI - UTC replaces the table's; ERFA's conversion keeps its handling of the
  // table's leap-second days.
  tai2 += (t.tai_minus_utc_s - table_s) / kSecondsPerDay;
  eraTaitt(tai1, tai2, &t.tt1, &t.tt2);
  if (eraTaiut1(tai1, tai2, t.dut1_s - t.tai_minus_utc_s, &t.ut11, &t.ut12) != 0) {
    return AstrometryError::kBadDate;
  }
  if (past_defaults) {
    t.warning = TimeWarning::kOperatorTimeScales;
  } else if (table_status == 1 && !tai_minus_utc) {
    t.warning = TimeWarning::kTaiMinusUtcPastTable;
  }
  return t;
}

Result<UtcInstant, AstrometryError> parse_utc_iso8601(std::string_view text) {
  int year = 0, month = 0, day = 0, hour = 0, minute = 0, whole_second = 0;
  if (!read_digits(text, 0, 4, year) || text.size() < 20 || text[4] != '-' ||
      !read_digits(text, 5, 2, month) || text[7] != '-' || !read_digits(text, 8, 2, day) ||
      text[10] != 'T' || !read_digits(text, 11, 2, hour) || text[13] != ':' ||
      !read_digits(text, 14, 2, minute) || text[16] != ':' ||
      !read_digits(text, 17, 2, whole_second)) {
    return AstrometryError::kBadTimeString;
  }
  std::size_t pos = 19;
  double fraction = 0.0;
  if (text[pos] == '.') {
    double scale = 0.1;
    ++pos;
    const std::size_t first_digit = pos;
    while (pos < text.size() && text[pos] >= '0' && text[pos] <= '9') {
      fraction += (text[pos] - '0') * scale;
      scale *= 0.1;
      ++pos;
    }
    if (pos == first_digit) return AstrometryError::kBadTimeString;
  }
  if (pos + 1 != text.size() || text[pos] != 'Z') return AstrometryError::kBadTimeString;
  return utc_from_calendar(year, month, day, hour, minute, whole_second + fraction);
}

Status<AstrometryError> ObservedPlaceContext::init(const ObservingConditions& conditions) {
  initialised_ = false;
  const Site& site = conditions.site;
  const EarthOrientation& earth = conditions.earth;
  const Weather& weather = conditions.weather;
  if (!in_range(site.latitude_rad, -std::numbers::pi / 2, std::numbers::pi / 2)) {
    return AstrometryError::kBadLatitude;
  }
  if (!in_range(site.east_longitude_rad, -2 * std::numbers::pi, 2 * std::numbers::pi)) {
    return AstrometryError::kBadLongitude;
  }
  if (!in_range(site.height_m, -1000.0, 10000.0)) return AstrometryError::kBadHeight;
  if (!in_range(earth.xp_arcsec, -2.0, 2.0) || !in_range(earth.yp_arcsec, -2.0, 2.0)) {
    return AstrometryError::kBadPolarMotion;
  }
  if (!in_range(weather.pressure_hpa, 0.0, 1200.0)) return AstrometryError::kBadPressure;
  if (!in_range(weather.temperature_c, -90.0, 60.0)) return AstrometryError::kBadTemperature;
  if (!in_range(weather.relative_humidity, 0.0, 1.0)) return AstrometryError::kBadHumidity;
  if (!in_range(weather.wavelength_um, 0.3, 2.0)) return AstrometryError::kBadWavelength;
  const auto time = time_scales(conditions);
  if (!time) return time.error();
  const TimeScales& t = *time;

  // eraApco13's steps with our TT and UT1 (it would take TAI - UTC from ERFA's table).
  double ehpv[2][3], ebpv[2][3], npb[3][3];
  eraEpv00(t.tt1, t.tt2, ehpv, ebpv);
  eraPnm06a(t.tt1, t.tt2, npb);
  double cip_x = 0.0, cip_y = 0.0;
  eraBpn2xy(npb, &cip_x, &cip_y);
  const double cio_s = eraS06(t.tt1, t.tt2, cip_x, cip_y);
  const double era = eraEra00(t.ut11, t.ut12);
  const double tio_sp = eraSp00(t.tt1, t.tt2);
  double refa = 0.0, refb = 0.0;
  eraRefco(weather.pressure_hpa, weather.temperature_c, weather.relative_humidity,
           weather.wavelength_um, &refa, &refb);
  eraApco(t.tt1, t.tt2, ebpv, ehpv[0], cip_x, cip_y, cio_s, era, site.east_longitude_rad,
          site.latitude_rad, site.height_m, earth.xp_arcsec * kRadPerArcsec,
          earth.yp_arcsec * kRadPerArcsec, tio_sp, refa, refb, &astrom_observer_);
  eo_observer_rad_ = eraEors(npb, cio_s);

  eraApci13(t.tt1, t.tt2, &astrom_geocentric_, &eo_geocentric_rad_);
  gast_rad_ = eraGst06a(t.ut11, t.ut12, t.tt1, t.tt2);
  epoch_jyear_tt_ = eraEpj(t.tt1, t.tt2);
  time_ = t;
  conditions_ = conditions;
  initialised_ = true;
  return Status<AstrometryError>::success();
}

Result<RaDec, AstrometryError> ObservedPlaceContext::cirs_of(const CatalogStar& star,
                                                             const eraASTROM& astrom) const {
  if (!initialised_) return AstrometryError::kNotInitialised;
  if (!std::isfinite(star.ra_rad) || !std::isfinite(star.dec_rad) ||
      !std::isfinite(star.pm_ra_cosdec_mas_per_yr) || !std::isfinite(star.pm_dec_mas_per_yr) ||
      !std::isfinite(star.parallax_mas) || !std::isfinite(star.epoch_jyear)) {
    return AstrometryError::kBadStar;
  }
  double ra = star.ra_rad;
  double dec = star.dec_rad;
  double parallax_arcsec = 0.0;
  const double parallax_mas = std::max(star.parallax_mas, 0.0);
  if (star.has_proper_motion || parallax_mas > 0.0) {
    // Space motion from the catalog epoch to the frame's date (TDB taken as TT: < 2 ms).
    const double cos_dec = std::cos(dec);
    const double pm_ra_rad =
        cos_dec > 1e-9 ? star.pm_ra_cosdec_mas_per_yr * kRadPerMas / cos_dec : 0.0;
    const double pm_dec_rad = star.pm_dec_mas_per_yr * kRadPerMas;
    double ep1 = 0.0, ep2 = 0.0;
    eraEpj2jd(star.epoch_jyear, &ep1, &ep2);
    double pm_ra_out = 0.0, pm_dec_out = 0.0, rv_out = 0.0;
    const int status =
        eraPmsafe(ra, dec, pm_ra_rad, pm_dec_rad, parallax_mas / 1000.0, 0.0, ep1, ep2, time_.tt1,
                  time_.tt2, &ra, &dec, &pm_ra_out, &pm_dec_out, &parallax_arcsec, &rv_out);
    if (status < 0 || !std::isfinite(ra) || !std::isfinite(dec)) return AstrometryError::kBadStar;
    if (parallax_mas == 0.0) parallax_arcsec = 0.0;
  }
  RaDec cirs;
  eraAtciq(ra, dec, 0.0, 0.0, parallax_arcsec, 0.0, erfa_arg(astrom), &cirs.ra_rad, &cirs.dec_rad);
  return cirs;
}

Result<ObservedPlace, AstrometryError> ObservedPlaceContext::observed(
    const CatalogStar& star) const {
  auto cirs = cirs_of(star, astrom_observer_);
  if (!cirs) return cirs.error();
  double azimuth = 0.0, zenith_distance = 0.0, hour_angle = 0.0, dec = 0.0, ra = 0.0;
  eraAtioq(cirs->ra_rad, cirs->dec_rad, erfa_arg(astrom_observer_), &azimuth, &zenith_distance,
           &hour_angle, &dec, &ra);
  ObservedPlace place;
  place.azimuth_rad = azimuth;
  place.elevation_rad = std::numbers::pi / 2 - zenith_distance;
  const double cos_el = std::cos(place.elevation_rad);
  place.dir_ned = {cos_el * std::cos(azimuth), cos_el * std::sin(azimuth),
                   -std::sin(place.elevation_rad)};
  return place;
}

Result<RaDec, AstrometryError> ObservedPlaceContext::apparent(const CatalogStar& star) const {
  auto cirs = cirs_of(star, astrom_geocentric_);
  if (!cirs) return cirs.error();
  return RaDec{eraAnp(cirs->ra_rad - eo_geocentric_rad_), cirs->dec_rad};
}

Result<RaDec, AstrometryError> ObservedPlaceContext::icrs_from_ned(
    const Eigen::Vector3d& dir_ned) const {
  if (!initialised_) return AstrometryError::kNotInitialised;
  const double norm = dir_ned.norm();
  if (!std::isfinite(norm) || std::abs(norm - 1.0) > 1e-6 || dir_ned.z() > 0.0) {
    return AstrometryError::kBadDirection;
  }
  const Eigen::Vector3d dir = dir_ned / norm;
  const double azimuth = std::atan2(dir.y(), dir.x());
  const double zenith_distance = std::acos(std::clamp(-dir.z(), -1.0, 1.0));
  double ri = 0.0, di = 0.0, rc = 0.0, dc = 0.0;
  eraAtoiq("A", azimuth, zenith_distance, erfa_arg(astrom_observer_), &ri, &di);
  eraAticq(ri, di, erfa_arg(astrom_observer_), &rc, &dc);
  return RaDec{eraAnp(rc), dc};
}

Result<RaDec, AstrometryError> ObservedPlaceContext::apparent_from_ned(
    const Eigen::Vector3d& dir_ned) const {
  auto icrs = icrs_from_ned(dir_ned);
  if (!icrs) return icrs.error();
  double ri = 0.0, di = 0.0;
  eraAtciq(icrs->ra_rad, icrs->dec_rad, 0.0, 0.0, 0.0, 0.0, erfa_arg(astrom_geocentric_), &ri, &di);
  return RaDec{eraAnp(ri - eo_geocentric_rad_), di};
}

RaDec ObservedPlaceContext::zenith_apparent() const {
  return {eraAnp(gast_rad_ + conditions_.site.east_longitude_rad), conditions_.site.latitude_rad};
}

Eigen::Matrix3d ObservedPlaceContext::r_ned_from_apparent() const {
  // Equator of date -> hour-angle frame (x to the local meridian, y east) by the local
  // sidereal time, then -> ned by the latitude.
  const double lst = gast_rad_ + conditions_.site.east_longitude_rad;
  const double phi = conditions_.site.latitude_rad;
  Eigen::Matrix3d r_hour_from_app;
  r_hour_from_app << std::cos(lst), std::sin(lst), 0.0, -std::sin(lst), std::cos(lst), 0.0, 0.0,
      0.0, 1.0;
  Eigen::Matrix3d r_ned_from_hour;
  r_ned_from_hour << -std::sin(phi), 0.0, std::cos(phi), 0.0, 1.0, 0.0, -std::cos(phi), 0.0,
      -std::sin(phi);
  return r_ned_from_hour * r_hour_from_app;
}

}  // namespace zenith::catalog
