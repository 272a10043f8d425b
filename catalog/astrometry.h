// Apparent and observed places through ERFA: per frame, an ObservedPlaceContext (eraApco13
// once) maps catalog stars to unit vectors in the local-level frame `ned` (x north, y east,
// z down) with az/el, gives apparent places (true equator and equinox of date), GAST and the
// zenith, and maps `ned` directions back to ICRS and apparent RA/Dec for reporting.
// Inputs are validated: bad input gives an AstrometryError, never a NaN direction.
#pragma once

#include <erfa.h>

#include <Eigen/Core>
#include <string_view>

#include "calib/result.h"
#include "catalog/catalog.h"

namespace zenith::catalog {

enum class AstrometryError {
  kBadTimeString,        // not ISO 8601 "YYYY-MM-DDThh:mm:ss[.sss]Z"
  kBadDate,              // calendar fields out of range, or before 1960 (no UTC for ERFA)
  kDubiousYear,          // after ERFA's leap-second table is trusted (ERFA 2.0.0: after 2026)
  kBadLatitude,          // |latitude| > 90 deg or not finite
  kBadLongitude,         // |longitude| > 360 deg or not finite
  kBadHeight,            // outside -1000 m .. 10000 m
  kBadEarthOrientation,  // |dut1| > 1 s, |xp| or |yp| > 2 arcsec, or not finite
  kBadPressure,          // outside 0 .. 1200 hPa (0 = no refraction)
  kBadTemperature,       // outside -90 .. 60 C
  kBadHumidity,          // outside 0 .. 1
  kBadWavelength,        // outside 0.3 .. 2.0 um
  kBadStar,              // star position or motion not finite
  kBadDirection,         // direction not a unit vector, or below the horizon for the inverse
  kNotInitialised,       // context used before a successful init()
};

std::string_view to_string(AstrometryError error);

// A UTC instant as ERFA's two-part quasi Julian date (jd1 + jd2).
struct UtcInstant {
  double jd1 = 0.0;
  double jd2 = 0.0;
};

// Parses "2011-12-14T11:53:39.343Z" (the trailing Z is required; leap second 60.x allowed).
// Years that ERFA flags as dubious are accepted here; ObservedPlaceContext::init decides.
Result<UtcInstant, AstrometryError> parse_utc_iso8601(std::string_view text);

// UTC instant from calendar fields, through eraDtf2d.
Result<UtcInstant, AstrometryError> utc_from_calendar(int year, int month, int day, int hour,
                                                      int minute, double second);

// The observing site: geodetic (WGS84) latitude, east longitude, height above the ellipsoid.
struct Site {
  double latitude_rad = 0.0;
  double east_longitude_rad = 0.0;
  double height_m = 0.0;
};

// Earth orientation: UT1 - UTC and polar motion, default 0.
struct EarthOrientation {
  double dut1_s = 0.0;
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
  Site site{};
  EarthOrientation earth{};
  Weather weather{};
  // ERFA cannot know leap seconds announced after its release and flags later years as
  // dubious; by default that is an error (kDubiousYear). Tests and simulations of future
  // dates set this to accept ERFA's best guess (no further leap seconds).
  bool accept_dubious_year = false;
};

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

  // eraApco13 (observer) and eraApci13 (geocentric, for apparent places) for this frame.
  // Validates every input; on error the context is left uninitialised.
  Status<AstrometryError> init(const ObservingConditions& conditions);
  bool initialised() const { return initialised_; }
  const ObservingConditions& conditions() const { return conditions_; }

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
  eraASTROM astrom_observer_{};
  eraASTROM astrom_geocentric_{};
  double eo_observer_rad_ = 0.0;
  double eo_geocentric_rad_ = 0.0;
  double gast_rad_ = 0.0;
  double tt1_ = 0.0;
  double tt2_ = 0.0;
  double epoch_jyear_tt_ = 0.0;
  bool initialised_ = false;
};

}  // namespace zenith::catalog
