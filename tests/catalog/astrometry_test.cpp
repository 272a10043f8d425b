// Observed and apparent places against references that are not our code: eraAtco13 called
// directly, and astropy's values stored in data/astropy_reference.csv (made by
// data/make_astropy_reference.py); the seed's sidereal time and zenith (against astropy's and
// ERFA's values made by data/make_zenith_reference.py); what the seed's J2000 shortcut costs;
// the inverse mappings; and bad input refused with clear errors.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "catalog/astrometry.h"
#include "catalog_test_support.h"

namespace zenith::catalog::test {
namespace {

constexpr double kRadPerArcsec = kRadPerDeg / 3600.0;

Eigen::Vector3d ned_from_az_el(double az_rad, double el_rad) {
  return {std::cos(el_rad) * std::cos(az_rad), std::cos(el_rad) * std::sin(az_rad),
          -std::sin(el_rad)};
}

UtcInstant utc(const char* iso) {
  auto t = parse_utc_iso8601(iso);
  EXPECT_TRUE(t.ok()) << iso;
  return t.ok() ? *t : UtcInstant{};
}

// The seed: 2011-12-14 19:53:39.343 UTC+8, 121 deg 23' 40" E, 38 deg 31' 20" N.
ObservingConditions seed_conditions() {
  ObservingConditions c;
  c.utc = utc("2011-12-14T11:53:39.343Z");
  c.site.latitude_rad = (38.0 + 31.0 / 60 + 20.0 / 3600) * kRadPerDeg;
  c.site.east_longitude_rad = (121.0 + 23.0 / 60 + 40.0 / 3600) * kRadPerDeg;
  return c;
}

std::string dms(double rad) {
  const double deg = rad / kRadPerDeg;
  const int d = static_cast<int>(deg);
  const int m = static_cast<int>((deg - d) * 60.0);
  const double s = (deg - d - m / 60.0) * 3600.0;
  char text[48];
  std::snprintf(text, sizeof text, "%d deg %02d' %06.3f\"", d, m, s);
  return text;
}

// eraAtco13 is ERFA's one-call ICRS -> observed; our per-frame context must agree with it.
TEST(ObservedPlaces, AgreeWithEraAtco13CalledDirectly) {
  const Site sites[] = {{38.5222 * kRadPerDeg, 121.3944 * kRadPerDeg, 50.0},
                        {-45.0 * kRadPerDeg, -70.0 * kRadPerDeg, 2500.0},
                        {80.0 * kRadPerDeg, -40.0 * kRadPerDeg, 0.0},
                        {-70.0 * kRadPerDeg, 100.0 * kRadPerDeg, 3000.0}};
  const char* times[] = {"2011-12-14T11:53:39.343Z", "2018-03-20T16:15:00Z",
                         "2025-01-01T00:00:00.5Z", "2030-06-30T12:00:00Z"};
  const Weather weathers[] = {{0.0, 15.0, 0.0, 0.55}, {1010.0, -5.0, 0.8, 0.7}};
  double worst_mas = 0.0;
  int compared = 0;
  for (const Site& site : sites) {
    for (const char* time : times) {
      for (const Weather& weather : weathers) {
        ObservingConditions c;
        c.utc = utc(time);
        c.site = site;
        c.dut1_s = -0.25;
        c.earth = {0.12, 0.33};
        c.weather = weather;
        ObservedPlaceContext context;
        ASSERT_TRUE(context.init(c).ok());
        for (double el_deg : {89.9, 75.0, 50.0, 25.0}) {
          for (double az_deg : {10.0, 130.0, 250.0}) {
            auto icrs =
                context.icrs_from_ned(ned_from_az_el(az_deg * kRadPerDeg, el_deg * kRadPerDeg));
            ASSERT_TRUE(icrs.ok());
            CatalogStar star;
            star.ra_rad = icrs->ra_rad;
            star.dec_rad = icrs->dec_rad;
            star.has_proper_motion = true;
            star.pm_ra_cosdec_mas_per_yr = 150.0 - az_deg;
            star.pm_dec_mas_per_yr = el_deg * 4.0 - 200.0;
            star.parallax_mas = el_deg / 2.0;
            auto ours = context.observed(star);
            ASSERT_TRUE(ours.ok());
            double aob, zob, hob, dob, rob, eo;
            const int status = eraAtco13(
                star.ra_rad, star.dec_rad,
                star.pm_ra_cosdec_mas_per_yr / 1000.0 * kRadPerArcsec / std::cos(star.dec_rad),
                star.pm_dec_mas_per_yr / 1000.0 * kRadPerArcsec, star.parallax_mas / 1000.0, 0.0,
                c.utc.jd1, c.utc.jd2, *c.dut1_s, site.east_longitude_rad, site.latitude_rad,
                site.height_m, c.earth.xp_arcsec * kRadPerArcsec, c.earth.yp_arcsec * kRadPerArcsec,
                weather.pressure_hpa, weather.temperature_c, weather.relative_humidity,
                weather.wavelength_um, &aob, &zob, &hob, &dob, &rob, &eo);
            ASSERT_GE(status, 0);
            const double error_mas =
                angle_rad(ours->dir_ned, ned_from_az_el(aob, std::numbers::pi / 2 - zob)) *
                kMasPerRad;
            worst_mas = std::max(worst_mas, error_mas);
            EXPECT_LE(error_mas, 1.0) << time << " el " << el_deg << " az " << az_deg;
            ++compared;
          }
        }
      }
    }
  }
  std::printf("%d observed places vs eraAtco13: worst %.4f mas\n", compared, worst_mas);
}

struct ReferenceRow {
  std::string utc;
  double lat, lon, height, dut1, xp, yp, pressure, temperature, humidity, wavelength;
  double ra, dec, pm_ra, pm_dec, parallax, az, el, ra_app, dec_app, gast;
};

std::vector<ReferenceRow> read_reference() {
  std::ifstream in(std::string(ZENITH_CATALOG_TEST_DATA) + "/astropy_reference.csv");
  EXPECT_TRUE(in.good());
  std::vector<ReferenceRow> rows;
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream f(line);
    ReferenceRow r;
    f >> r.utc >> r.lat >> r.lon >> r.height >> r.dut1 >> r.xp >> r.yp >> r.pressure >>
        r.temperature >> r.humidity >> r.wavelength >> r.ra >> r.dec >> r.pm_ra >> r.pm_dec >>
        r.parallax >> r.az >> r.el >> r.ra_app >> r.dec_app >> r.gast;
    EXPECT_FALSE(f.fail()) << line;
    rows.push_back(r);
  }
  return rows;
}

TEST(ObservedPlaces, AgreeWithAstropyWithinOneMas) {
  const std::vector<ReferenceRow> rows = read_reference();
  ASSERT_EQ(rows.size(), 160u);
  double worst_observed = 0.0, worst_apparent = 0.0, worst_gast = 0.0;
  for (const ReferenceRow& r : rows) {
    ObservingConditions c;
    c.utc = utc(r.utc.c_str());
    c.site = {r.lat * kRadPerDeg, r.lon * kRadPerDeg, r.height};
    c.dut1_s = r.dut1;
    c.earth = {r.xp, r.yp};
    c.weather = {r.pressure, r.temperature, r.humidity, r.wavelength};
    ObservedPlaceContext context;
    ASSERT_TRUE(context.init(c).ok()) << r.utc;
    CatalogStar star;
    star.ra_rad = r.ra * kRadPerDeg;
    star.dec_rad = r.dec * kRadPerDeg;
    star.has_proper_motion = r.pm_ra != 0.0 || r.pm_dec != 0.0;
    star.pm_ra_cosdec_mas_per_yr = r.pm_ra;
    star.pm_dec_mas_per_yr = r.pm_dec;
    star.parallax_mas = r.parallax;
    auto observed = context.observed(star);
    auto apparent = context.apparent(star);
    ASSERT_TRUE(observed.ok() && apparent.ok());
    const double observed_mas =
        angle_rad(observed->dir_ned, ned_from_az_el(r.az * kRadPerDeg, r.el * kRadPerDeg)) *
        kMasPerRad;
    const double apparent_mas =
        angle_rad(unit_from_ra_dec(apparent->ra_rad, apparent->dec_rad),
                  unit_from_ra_dec(r.ra_app * kRadPerDeg, r.dec_app * kRadPerDeg)) *
        kMasPerRad;
    const double gast_mas =
        std::abs(std::remainder(context.gast_rad() - r.gast * kRadPerDeg, 2 * std::numbers::pi)) *
        kMasPerRad;
    EXPECT_LE(observed_mas, 1.0) << r.utc << " lat " << r.lat << " el " << r.el << " p "
                                 << r.pressure;
    EXPECT_LE(apparent_mas, 1.0) << r.utc << " lat " << r.lat;
    EXPECT_LE(gast_mas, 1.0) << r.utc;
    worst_observed = std::max(worst_observed, observed_mas);
    worst_apparent = std::max(worst_apparent, apparent_mas);
    worst_gast = std::max(worst_gast, gast_mas);
  }
  std::printf("vs astropy (%zu rows): worst observed %.4f mas, apparent %.4f mas, GAST %.4f mas\n",
              rows.size(), worst_observed, worst_apparent, worst_gast);
}

// The paper prints S_G = 261 deg 13' 17" and the zenith alpha0 = 22 deg 36' 57.5",
// delta0 = 38 deg 31' 20.3". Computed here (IAU 2006/2000A):
//   GAST from UT1 (IERS B: UT1 - UTC = -0.3976 s that day) = 261 deg 13' 24.5" (+7.5"),
//   GAST taking UTC for UT1                                 = 261 deg 13' 30.5" (+13.5"),
//   GMST taking UTC for UT1                                 = 261 deg 13' 15.5" (-1.5").
// UT1 - UTC moves sidereal time by 15.04"/s * dUT1 = -6.0"; the equation of the equinoxes
// that day is +15.0". So the paper's S_G is a mean sidereal time computed from UTC (within
// 1.5"), not the apparent one from UT1 that the method calls for; its zenith is 7.5" east of
// the true one in RA (about 5.9" on the sky at 38.5 deg). An apparent sidereal time from UT1
// does not agree with S_G to about 1", as working notes on the paper once said.
TEST(SeedEpoch, SiderealTimeAndZenithNextToThePaper) {
  const double paper_sg = (261.0 + 13.0 / 60 + 17.0 / 3600) * kRadPerDeg;
  const double paper_alpha0 = (22.0 + 36.0 / 60 + 57.5 / 3600) * kRadPerDeg;
  const double paper_delta0 = (38.0 + 31.0 / 60 + 20.3 / 3600) * kRadPerDeg;
  ObservingConditions c = seed_conditions();
  c.dut1_s = -0.3976;
  ObservedPlaceContext with_ut1;
  ASSERT_TRUE(with_ut1.init(c).ok());
  c.dut1_s = 0.0;
  ObservedPlaceContext with_utc;
  ASSERT_TRUE(with_utc.init(c).ok());
  const auto arcsec = [](double a, double b) {
    return std::remainder(a - b, 2 * std::numbers::pi) / kRadPerArcsec;
  };
  const RaDec zenith = with_ut1.zenith_apparent();
  std::printf("S_G    paper %s | ours GAST(UT1) %s (%+.1f\") | GAST(UTC) %s (%+.1f\")\n",
              dms(paper_sg).c_str(), dms(with_ut1.gast_rad()).c_str(),
              arcsec(with_ut1.gast_rad(), paper_sg), dms(with_utc.gast_rad()).c_str(),
              arcsec(with_utc.gast_rad(), paper_sg));
  std::printf("alpha0 paper %s | ours %s (%+.1f\")\n", dms(paper_alpha0).c_str(),
              dms(zenith.ra_rad).c_str(), arcsec(zenith.ra_rad, paper_alpha0));
  std::printf("delta0 paper %s | ours %s (%+.1f\")\n", dms(paper_delta0).c_str(),
              dms(zenith.dec_rad).c_str(), arcsec(zenith.dec_rad, paper_delta0));
  EXPECT_NEAR(arcsec(with_ut1.gast_rad(), paper_sg), 7.5, 0.5);
  EXPECT_NEAR(arcsec(with_ut1.gast_rad(), with_utc.gast_rad()), -0.3976 * 15.04107, 0.05);
  EXPECT_NEAR(arcsec(zenith.dec_rad, paper_delta0), 0.0, 0.5);

  // Independent values, made by data/make_zenith_reference.py (astropy 5.2.1, pyerfa 2.0.0.1;
  // rerun it with /usr/bin/python3 to renew them): astropy's apparent sidereal times (IAU
  // 2006/2000A) and the zenith of date (RA = LAST, Dec = geodetic latitude), and the zenith's
  // ICRS place from eraAtoc13 called from Python (no refraction, no polar motion). Both sides
  // evaluate the same IAU models, so they agree to rounding (1 mas allowed).
  constexpr double kAstropyGastUtcDeg = 261.225135814883;
  constexpr double kAstropyGastUt1Deg = 261.223474612575;
  constexpr double kAstropyZenithRaUt1Deg = 22.617919055435;  // LAST, dUT1 = -0.3976 s
  constexpr double kZenithDecDeg = 38.522222222222;
  constexpr double kErfaZenithIcrsRaUt1Deg = 22.435465635525;
  constexpr double kErfaZenithIcrsDecUt1Deg = 38.456060178401;
  constexpr double kMasPerDeg = 3.6e6;
  EXPECT_NEAR(arcsec(with_utc.gast_rad(), kAstropyGastUtcDeg * kRadPerDeg), 0.0, 1e-3);
  EXPECT_NEAR(arcsec(with_ut1.gast_rad(), kAstropyGastUt1Deg * kRadPerDeg), 0.0, 1e-3);
  EXPECT_NEAR(arcsec(zenith.ra_rad, kAstropyZenithRaUt1Deg * kRadPerDeg), 0.0, 1e-3);
  EXPECT_NEAR(arcsec(zenith.dec_rad, kZenithDecDeg * kRadPerDeg), 0.0, 1e-3);

  // docs/calibration-method.md: the zenith of date expressed in ICRS is (22.434, 38.456) deg
  // (its dUT1 and rounding unknown; ours is 22.4355, 5" east, about what dUT1 = -0.4 s moves it).
  auto zenith_icrs = with_ut1.icrs_from_ned(Eigen::Vector3d(0, 0, -1));
  ASSERT_TRUE(zenith_icrs.ok());
  std::printf("zenith in ICRS: (%.4f, %.4f) deg\n", zenith_icrs->ra_rad / kRadPerDeg,
              zenith_icrs->dec_rad / kRadPerDeg);
  EXPECT_NEAR(zenith_icrs->ra_rad / kRadPerDeg, 22.434, 0.002);
  EXPECT_NEAR(zenith_icrs->dec_rad / kRadPerDeg, 38.456, 0.001);
  EXPECT_NEAR(std::remainder(zenith_icrs->ra_rad / kRadPerDeg - kErfaZenithIcrsRaUt1Deg, 360.0) *
                  std::cos(zenith_icrs->dec_rad) * kMasPerDeg,
              0.0, 1.0);
  EXPECT_NEAR((zenith_icrs->dec_rad / kRadPerDeg - kErfaZenithIcrsDecUt1Deg) * kMasPerDeg, 0.0,
              1.0);
}

// The paper's reference places are J2000 catalog positions used as if they were of date: the
// shortcut direction is the J2000 (alpha, delta) put through the date's sidereal rotation.
// Against the true observed places the 20 stars are off by 9.4' to 10' ("about 11'" in plain
// RA, docs/calibration-method.md): 12 years of general precession (50.3"/yr along the ecliptic)
// plus nutation and annual aberration (up to 20.5").
TEST(SeedEpoch, TheJ2000ShortcutCostsAboutElevenArcminutes) {
  const double table[20][2] = {
      {24.21071, 38.45335}, {24.38359, 38.51619}, {22.54277, 38.58547}, {22.85963, 38.76712},
      {22.65236, 38.77939}, {23.59944, 38.84573}, {21.98137, 39.36429}, {24.58269, 39.35488},
      {22.78832, 39.39026}, {22.76031, 39.49461}, {23.58251, 39.63954}, {21.80973, 39.65436},
      {23.98537, 39.88172}, {22.24635, 38.40342}, {23.17497, 38.45022}, {23.27531, 38.57057},
      {21.97679, 38.68169}, {24.56489, 38.81722}, {23.87319, 38.99310}, {22.18576, 39.46532}};
  const CatalogView view = default_catalog();
  ObservingConditions c = seed_conditions();
  c.dut1_s = -0.3976;
  ObservedPlaceContext context;
  ASSERT_TRUE(context.init(c).ok());
  const Eigen::Matrix3d r_ned_from_app = context.r_ned_from_apparent();
  std::vector<CatalogStar> found(4);
  double sum_arcmin = 0.0;
  for (const auto& row : table) {
    auto result = view.cone_search(unit_from_ra_dec(row[0] * kRadPerDeg, row[1] * kRadPerDeg),
                                   0.1 * kRadPerArcsec, found);
    ASSERT_TRUE(result.ok());
    ASSERT_EQ(result->count, 1u);
    auto observed = context.observed(found[0]);
    ASSERT_TRUE(observed.ok());
    const Eigen::Vector3d shortcut = r_ned_from_app * dir_icrs(found[0]);
    const double arcmin = angle_rad(observed->dir_ned, shortcut) / kRadPerDeg * 60.0;
    EXPECT_GT(arcmin, 9.0);
    EXPECT_LT(arcmin, 11.5);
    sum_arcmin += arcmin;
  }
  std::printf("J2000 shortcut vs observed place, seed's 20 stars: mean %.2f'\n", sum_arcmin / 20);
}

TEST(ObservedPlaces, InverseMappingsAndFrameRotationAreConsistent) {
  ObservingConditions c = seed_conditions();
  c.weather = {1013.25, 5.0, 0.6, 0.55};
  ObservedPlaceContext context;
  ASSERT_TRUE(context.init(c).ok());
  ObservingConditions dry = c;
  dry.weather.pressure_hpa = 0.0;
  ObservedPlaceContext no_refraction;
  ASSERT_TRUE(no_refraction.init(dry).ok());
  for (double el_deg : {88.0, 60.0, 30.0}) {
    for (double az_deg : {0.0, 90.0, 225.0}) {
      auto icrs = context.icrs_from_ned(ned_from_az_el(az_deg * kRadPerDeg, el_deg * kRadPerDeg));
      ASSERT_TRUE(icrs.ok());
      CatalogStar star;  // no proper motion or parallax: the ICRS place is the same at any date
      star.ra_rad = icrs->ra_rad;
      star.dec_rad = icrs->dec_rad;
      auto observed = context.observed(star);
      ASSERT_TRUE(observed.ok());
      EXPECT_NEAR(observed->elevation_rad / kRadPerDeg, el_deg, 1e-6);
      auto back = context.icrs_from_ned(observed->dir_ned);
      ASSERT_TRUE(back.ok());
      EXPECT_LE(
          angle_rad(unit_from_ra_dec(back->ra_rad, back->dec_rad), dir_icrs(star)) * kMasPerRad,
          1.0);
      auto apparent = context.apparent(star);
      auto apparent_back = context.apparent_from_ned(observed->dir_ned);
      ASSERT_TRUE(apparent.ok() && apparent_back.ok());
      EXPECT_LE(angle_rad(unit_from_ra_dec(apparent->ra_rad, apparent->dec_rad),
                          unit_from_ra_dec(apparent_back->ra_rad, apparent_back->dec_rad)) *
                    kMasPerRad,
                1.0);
      // The geometric rotation leaves out diurnal aberration (<= 0.32") and, with no polar
      // motion given, nothing else: without refraction it matches to well under 1".
      auto dry_observed = no_refraction.observed(star);
      ASSERT_TRUE(dry_observed.ok());
      const Eigen::Vector3d rotated = no_refraction.r_ned_from_apparent() *
                                      unit_from_ra_dec(apparent->ra_rad, apparent->dec_rad);
      EXPECT_LE(angle_rad(rotated, dry_observed->dir_ned) / kRadPerArcsec, 0.5);
    }
  }
  const RaDec zenith = context.zenith_apparent();
  const Eigen::Vector3d down =
      context.r_ned_from_apparent() * unit_from_ra_dec(zenith.ra_rad, zenith.dec_rad);
  EXPECT_LE(angle_rad(down, Eigen::Vector3d(0, 0, -1)), 1e-12);
  EXPECT_TRUE(context.r_ned_from_apparent().isUnitary(1e-12));
  EXPECT_NEAR(context.r_ned_from_apparent().determinant(), 1.0, 1e-12);
}

TEST(ObservedPlaces, BadInputGivesClearErrorsNotNaN) {
  const ObservingConditions good = seed_conditions();
  const double nan = std::nan("");
  auto init_error = [](const ObservingConditions& c) {
    ObservedPlaceContext context;
    auto status = context.init(c);
    EXPECT_FALSE(context.initialised() && !status.ok());
    return status.ok() ? std::optional<AstrometryError>() : std::optional(status.error());
  };
  EXPECT_EQ(init_error(good), std::nullopt);
  auto with = [&](auto change) {
    ObservingConditions c = good;
    change(c);
    return init_error(c);
  };
  using E = AstrometryError;
  EXPECT_EQ(with([](auto& c) { c.site.latitude_rad = 90.01 * kRadPerDeg; }), E::kBadLatitude);
  EXPECT_EQ(with([&](auto& c) { c.site.latitude_rad = nan; }), E::kBadLatitude);
  EXPECT_EQ(with([](auto& c) { c.site.east_longitude_rad = 7.0; }), E::kBadLongitude);
  EXPECT_EQ(with([](auto& c) { c.site.height_m = 20000.0; }), E::kBadHeight);
  EXPECT_EQ(with([](auto& c) { c.dut1_s = 1.5; }), E::kBadDut1);
  EXPECT_EQ(with([&](auto& c) { c.dut1_s = nan; }), E::kBadDut1);
  EXPECT_EQ(with([](auto& c) { c.tai_minus_utc_s = 34.5; }), E::kBadTaiMinusUtc);
  EXPECT_EQ(with([](auto& c) { c.tai_minus_utc_s = -1.0; }), E::kBadTaiMinusUtc);
  EXPECT_EQ(with([](auto& c) { c.tai_minus_utc_s = 101.0; }), E::kBadTaiMinusUtc);
  EXPECT_EQ(with([&](auto& c) { c.tai_minus_utc_s = nan; }), E::kBadTaiMinusUtc);
  EXPECT_EQ(with([](auto& c) { c.earth.xp_arcsec = 5.0; }), E::kBadPolarMotion);
  EXPECT_EQ(with([](auto& c) { c.weather.pressure_hpa = -1.0; }), E::kBadPressure);
  EXPECT_EQ(with([](auto& c) { c.weather.pressure_hpa = 5000.0; }), E::kBadPressure);
  EXPECT_EQ(with([](auto& c) { c.weather.temperature_c = 150.0; }), E::kBadTemperature);
  EXPECT_EQ(with([](auto& c) { c.weather.relative_humidity = 1.5; }), E::kBadHumidity);
  EXPECT_EQ(with([](auto& c) { c.weather.wavelength_um = 0.0; }), E::kBadWavelength);
  EXPECT_EQ(with([&](auto& c) { c.utc.jd2 = nan; }), E::kBadDate);
  EXPECT_EQ(with([](auto& c) { c.utc = {2436934.5, -1.0}; }), E::kBadDate);  // 1959
  // Past ERFA's table (2.0.0: after 2026) the defaults serve until kLastDayOfDefaultTimeScales
  // (time_scales_test.cpp); after it both values are needed.
  EXPECT_EQ(with([](auto& c) { c.utc = utc("2030-01-01T00:00:00Z"); }), std::nullopt);
  EXPECT_EQ(with([](auto& c) { c.utc = utc("2036-01-01T00:00:00Z"); }), E::kTimeScalesNeeded);

  EXPECT_EQ(parse_utc_iso8601("1950-01-01T00:00:00Z").error(), E::kBadDate);
  EXPECT_EQ(parse_utc_iso8601("2011-13-01T00:00:00Z").error(), E::kBadDate);
  EXPECT_EQ(parse_utc_iso8601("2011-02-30T00:00:00Z").error(), E::kBadDate);
  EXPECT_EQ(parse_utc_iso8601("2015-12-31T23:59:60Z").error(), E::kBadDate);  // no leap second
  EXPECT_TRUE(parse_utc_iso8601("2016-12-31T23:59:60.5Z").ok());              // leap second
  EXPECT_EQ(parse_utc_iso8601("2011-12-14 11:53:39Z").error(), E::kBadTimeString);
  EXPECT_EQ(parse_utc_iso8601("2011-12-14T11:53:39").error(), E::kBadTimeString);
  EXPECT_EQ(parse_utc_iso8601("2011-12-14T11:53:39.Z").error(), E::kBadTimeString);
  EXPECT_EQ(parse_utc_iso8601("2011-12-14T11:53:39.343Zx").error(), E::kBadTimeString);
  EXPECT_EQ(parse_utc_iso8601("").error(), E::kBadTimeString);
  auto seed = parse_utc_iso8601("2011-12-14T11:53:39.343Z");
  ASSERT_TRUE(seed.ok());
  double jd1 = 0.0, jd2 = 0.0;
  ASSERT_EQ(eraDtf2d("UTC", 2011, 12, 14, 11, 53, 39.343, &jd1, &jd2), 0);
  EXPECT_EQ(seed->jd1 + seed->jd2, jd1 + jd2);

  ObservedPlaceContext unset;
  CatalogStar star;
  EXPECT_EQ(unset.observed(star).error(), E::kNotInitialised);
  EXPECT_EQ(unset.icrs_from_ned(Eigen::Vector3d(0, 0, -1)).error(), E::kNotInitialised);
  ObservedPlaceContext context;
  ASSERT_TRUE(context.init(good).ok());
  star.dec_rad = nan;
  EXPECT_EQ(context.observed(star).error(), E::kBadStar);
  EXPECT_EQ(context.apparent(star).error(), E::kBadStar);
  EXPECT_EQ(context.icrs_from_ned(Eigen::Vector3d(0, 0, 1)).error(), E::kBadDirection);
  EXPECT_EQ(context.icrs_from_ned(Eigen::Vector3d(0, 0, -2)).error(), E::kBadDirection);
  EXPECT_EQ(context.icrs_from_ned(Eigen::Vector3d(nan, 0, -1)).error(), E::kBadDirection);
  star.dec_rad = 0.5;
  auto place = context.observed(star);
  ASSERT_TRUE(place.ok());
  EXPECT_TRUE(place->dir_ned.allFinite());
  EXPECT_NEAR(place->dir_ned.norm(), 1.0, 1e-12);
}

}  // namespace
}  // namespace zenith::catalog::test
