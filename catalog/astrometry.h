// Apparent and observed places through ERFA: per frame, an ObservedPlaceContext (eraApco
// once) maps catalog stars to unit vectors in the local-level frame `ned` (x north, y east,
// z down) with az/el, gives apparent places (true equator and equinox of date), GAST and the
// zenith, and maps `ned` directions back to ICRS and apparent RA/Dec for reporting.
// Time is data: TT and UT1 come from the frame's UTC with TAI - UTC and UT1 - UTC, which the
// operator may give (defaults: ERFA's leap-second table, and 0), and what had to be assumed is
// reported as a TimeWarning. Inputs are validated: bad input gives an AstrometryError, never a
// NaN direction.
#pragma once

#include <erfa.h>

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string_view>

#include "calib/result.h"
#include "catalog/catalog.h"

namespace zenith::catalog {

enum class AstrometryError {
  kBadTimeString,     // not ISO 8601 "YYYY-MM-DDThh:mm:ss[.sss]Z"
  kBadDate,           // calendar fields out of range, or before 1960 (no UTC for ERFA)
  kTimeScalesNeeded,  // after kLastDayOfDefaultTimeScales without TAI - UTC and UT1 - UTC
  kBadTaiMinusUtc,    // TAI - UTC outside 0..100 s, not finite, or (from 1972) not whole
  kBadDut1,           // |UT1 - UTC| > 1 s or not finite
  kBadLatitude,       // |latitude| > 90 deg or not finite
  kBadLongitude,      // |longitude| > 360 deg or not finite
  kBadHeight,         // outside -1000 m .. 10000 m
  kBadPolarMotion,    // |xp| or |yp| > 2 arcsec, or not finite
  kBadPressure,       // outside 0 .. 1200 hPa (0 = no refraction)
  kBadTemperature,    // outside -90 .. 60 C
  kBadHumidity,       // outside 0 .. 1
  kBadWavelength,     // outside 0.3 .. 2.0 um
  kBadStar,           // star position or motion not finite
  kBadDirection,      // direction not a unit vector, or below the horizon for the inverse
  kNotInitialised,    // context used before a successful init()
};

std::string_view to_string(AstrometryError error);

// A UTC instant as ERFA's two-part quasi Julian date (jd1 + jd2).
struct UtcInstant {
  double jd1 = 0.0;
  double jd2 = 0.0;
};

// Parses "2011-12-14T11:53:39.343Z" (the trailing Z is required; leap second 60.x allowed).
// Dates past ERFA's leap-second table are accepted here; ObservedPlaceContext::init decides.
Result<UtcInstant, AstrometryError> parse_utc_iso8601(std::string_view text);

// UTC instant from calendar fields, through eraDtf2d.
Result<UtcInstant, AstrometryError> utc_from_calendar(int year, int month, int day, int hour,
                                                      int minute, double second);

// UTC instant of ns since 1970 (a camera's or the system's clock). Unix time does not count
// leap seconds, so a frame inside a leap second is off by that second.
UtcInstant utc_from_unix_ns(std::int64_t utc_unix_ns);

// A UTC calendar day.
struct CalendarDay {
  int year = 0;
  int month = 0;
  int day = 0;
  auto operator<=>(const CalendarDay&) const = default;
};

// The UTC day of an instant; nullopt when ERFA cannot convert it.
std::optional<CalendarDay> calendar_day(const UtcInstant& utc);

// The last UTC day on which the time scales may be left to their defaults (TAI - UTC from
// ERFA's leap-second table, its last value past its end; UT1 - UTC = 0). A DUT1 of 0 is within
// a second of the truth only while UTC keeps |UT1 - UTC| <= 0.9 s, and CGPM 2022 Resolution 4
// has that tolerance relaxed by or before 2035; later frames need both values from the
// operator (IERS Bulletin C for TAI - UTC, Bulletin A for UT1 - UTC).
inline constexpr CalendarDay kLastDayOfDefaultTimeScales{2035, 12, 31};

// The observing site: geodetic (WGS84) latitude, east longitude, height above the ellipsoid.
struct Site {
  double latitude_rad = 0.0;
  double east_longitude_rad = 0.0;
  double height_m = 0.0;
};

// Earth orientation besides UT1: polar motion, default 0.
struct EarthOrientation {
  double xp_arcsec = 0.0;
  double yp_arcsec = 0.0;
};

// Weather for refraction. pressure_hpa == 0 switches refraction off.
struct Weather {
  double pressure_hpa = 0.0;
  double temperature_c = 15.0;
  double relative_humidity = 0.0;  // 0 .. 1
  double wavelength_um = 0.55;
};

// Everything that fixes one frame's observed places. A frame's time is mid-exposure.
struct ObservingConditions {
  UtcInstant utc{};
  // TAI - UTC, s: the leap seconds, from IERS Bulletin C. Empty: ERFA's table for the date
  // (past the table's end its last value, with TimeWarning::kTaiMinusUtcPastTable).
  std::optional<double> tai_minus_utc_s;
  // UT1 - UTC, s, from IERS Bulletin A. Empty: 0.
  std::optional<double> dut1_s;
  Site site{};
  EarthOrientation earth{};
  Weather weather{};
};

// What a frame's time scales rest on besides known values: a warning for the user, never an
// error. The numbers are the time flag of $PZEN,ATT (firmware/PROTOCOL.md).
enum class TimeWarning : std::uint8_t {
  kNone = 0,
  // The date is past the years ERFA trusts its leap-second table for and TAI - UTC was not
  // given: the table's last value is used, so a leap second announced since would be missed.
  kTaiMinusUtcPastTable = 1,
  // The date is after kLastDayOfDefaultTimeScales: TAI - UTC and UT1 - UTC are the operator's
  // values alone (they must be kept current).
  kOperatorTimeScales = 2,
};

std::string_view to_string(TimeWarning warning);

// TT and UT1 of a frame, and the offsets from UTC that gave them.
struct TimeScales {
  double tai_minus_utc_s = 0.0;   // as given, or ERFA's table
  double dut1_s = 0.0;            // as given, or 0
  double tt1 = 0.0, tt2 = 0.0;    // TT, two-part Julian date
  double ut11 = 0.0, ut12 = 0.0;  // UT1, two-part Julian date
  CalendarDay utc_day{};
  TimeWarning warning = TimeWarning::kNone;
};

// The time scales of `conditions` (only its utc, tai_minus_utc_s and dut1_s are read):
// kBadDate, kTimeScalesNeeded, kBadTaiMinusUtc or kBadDut1 when they cannot be had.
Result<TimeScales, AstrometryError> time_scales(const ObservingConditions& conditions);

// Topocentric observed place: unit vector in `ned`, azimuth (from north toward east) and
// elevation, with refraction when the pressure is not 0.
struct ObservedPlace {
  Eigen::Vector3d dir_ned = Eigen::Vector3d::Zero();
  double azimuth_rad = 0.0;
  double elevation_rad = 0.0;
};

// Right ascension and declination in one frame (ICRS or true equator and equinox of date).
struct RaDec {
  double ra_rad = 0.0;  // [0, 2 pi)
  double dec_rad = 0.0;
};

// Per-frame astrometry. Construct once (trivially), init() per frame, then query per star.
// Queries do not allocate and are safe to call from one thread at a time.
class ObservedPlaceContext {
 public:
  ObservedPlaceContext() = default;

  // The frame's time_scales(), then eraApco (observer) and eraApci13 (geocentric, for
  // apparent places) for this frame. Validates every input; on error the context is left
  // uninitialised.
  Status<AstrometryError> init(const ObservingConditions& conditions);
  bool initialised() const { return initialised_; }
  const ObservingConditions& conditions() const { return conditions_; }
  // The time scales init() used, with their warning.
  const TimeScales& time() const { return time_; }

  // Observed place of a catalog star: proper motion and parallax from the catalog epoch to the
  // frame's date (eraPmsafe), then eraAtciq + eraAtioq.
  Result<ObservedPlace, AstrometryError> observed(const CatalogStar& star) const;

  // Geocentric apparent place of a catalog star (true equator and equinox of date).
  Result<RaDec, AstrometryError> apparent(const CatalogStar& star) const;

  // Inverse of observed(): the ICRS astrometric place (at the frame's date, eraAtoiq +
  // eraAticq) of an observed unit vector in `ned`; kBadDirection below the horizon.
  Result<RaDec, AstrometryError> icrs_from_ned(const Eigen::Vector3d& dir_ned) const;
  // The same direction as a geocentric apparent place of date.
  Result<RaDec, AstrometryError> apparent_from_ned(const Eigen::Vector3d& dir_ned) const;

  // Greenwich apparent sidereal time (IAU 2006/2000A, from UT1 = UTC + dut1), [0, 2 pi).
  double gast_rad() const { return gast_rad_; }
  // The seed's zenith: alpha0 = GAST + east longitude, delta0 = geodetic latitude, in the
  // true equator and equinox of date (polar motion and deflection of the vertical ignored).
  RaDec zenith_apparent() const;
  // v_ned = R * v_app for unit vectors in the true equator and equinox of date (geometric:
  // no refraction, aberration or polar motion), for turning residuals into dRA, dDec.
  Eigen::Matrix3d r_ned_from_apparent() const;

  // Equation of the origins (ERA - GST), radians.
  double equation_of_origins_rad() const { return eo_observer_rad_; }
  // TT of the frame as a Julian epoch.
  double epoch_jyear_tt() const { return epoch_jyear_tt_; }

 private:
  Result<RaDec, AstrometryError> cirs_of(const CatalogStar& star, const eraASTROM& astrom) const;

  ObservingConditions conditions_{};
  TimeScales time_{};
  eraASTROM astrom_observer_{};
  eraASTROM astrom_geocentric_{};
  double eo_observer_rad_ = 0.0;
  double eo_geocentric_rad_ = 0.0;
  double gast_rad_ = 0.0;
  double epoch_jyear_tt_ = 0.0;
  bool initialised_ = false;
};

}  // namespace zenith::catalog
