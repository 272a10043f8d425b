// Time as data: TT and UT1 from the frame's UTC with TAI - UTC and UT1 - UTC given or defaulted
// (catalog/astrometry.h). Dates past ERFA's leap-second table are accepted with a warning up to
// kLastDayOfDefaultTimeScales, later ones only with both values given; a leap second the
// operator sets moves the zenith by the Earth's rotation in one second.
#include <gtest/gtest.h>

#include "catalog/astrometry.h"
#include "catalog_test_support.h"

namespace zenith::catalog::test {
namespace {

constexpr double kRadPerArcsec = kRadPerDeg / 3600.0;
constexpr double kSecondsPerDay = 86400.0;

UtcInstant utc(const char* iso) {
  auto t = parse_utc_iso8601(iso);
  EXPECT_TRUE(t.ok()) << iso;
  return t.ok() ? *t : UtcInstant{};
}

// The seed's site, at a given time.
ObservingConditions at(const char* iso) {
  ObservingConditions c;
  c.utc = utc(iso);
  c.site.latitude_rad = (38.0 + 31.0 / 60 + 20.0 / 3600) * kRadPerDeg;
  c.site.east_longitude_rad = (121.0 + 23.0 / 60 + 40.0 / 3600) * kRadPerDeg;
  return c;
}

// TT - UTC in seconds of a time_scales() result.
double tt_minus_utc_s(const TimeScales& t, const UtcInstant& u) {
  return ((t.tt1 - u.jd1) + (t.tt2 - u.jd2)) * kSecondsPerDay;
}

TEST(TimeScales, InsideErfasTableTheDefaultsAreTheTableAndZero) {
  const ObservingConditions c = at("2011-12-14T11:53:39.343Z");
  const auto t = time_scales(c);
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(t->tai_minus_utc_s, 34.0);  // 2009-01-01 .. 2012-06-30
  EXPECT_EQ(t->dut1_s, 0.0);
  EXPECT_EQ(t->warning, TimeWarning::kNone);
  EXPECT_NEAR(tt_minus_utc_s(*t, c.utc), 34.0 + 32.184, 1e-5);
  EXPECT_EQ(t->utc_day, (CalendarDay{2011, 12, 14}));
}

// 2027 and 2035: past ERFA 2.0.0's table (trusted to 2026), before the limit: the table's last
// value (37 s since 2017-01-01) with a warning, and the same places as ERFA's own best guess
// (eraAtco13, which gives status +1 there but computes).
TEST(TimeScales, Dates2027And2035AreAcceptedWithTheTablesLastValueAndAWarning) {
  for (const char* iso :
       {"2027-03-01T12:00:00Z", "2035-06-01T03:00:00Z", "2035-12-31T23:59:59.9Z"}) {
    const ObservingConditions c = at(iso);
    ObservedPlaceContext context;
    ASSERT_TRUE(context.init(c).ok()) << iso;
    EXPECT_EQ(context.time().warning, TimeWarning::kTaiMinusUtcPastTable) << iso;
    EXPECT_EQ(context.time().tai_minus_utc_s, 37.0) << iso;
    EXPECT_NEAR(tt_minus_utc_s(context.time(), c.utc), 37.0 + 32.184, 1e-5) << iso;

    const auto zenith = context.icrs_from_ned({0.0, 0.0, -1.0});
    ASSERT_TRUE(zenith.ok());
    double aob, zob, hob, dob, rob, eo;
    EXPECT_EQ(eraAtco13(zenith->ra_rad, zenith->dec_rad, 0, 0, 0, 0, c.utc.jd1, c.utc.jd2, 0.0,
                        c.site.east_longitude_rad, c.site.latitude_rad, 0.0, 0, 0, 0, 15, 0, 0.55,
                        &aob, &zob, &hob, &dob, &rob, &eo),
              1)
        << iso << ": ERFA calls the year dubious";
    EXPECT_LE(zob / kRadPerArcsec, 1e-3) << iso << ": our zenith is ERFA's";

    // The operator's TAI - UTC settles it: no warning.
    ObservingConditions given = c;
    given.tai_minus_utc_s = 37.0;
    const auto t = time_scales(given);
    ASSERT_TRUE(t.ok());
    EXPECT_EQ(t->warning, TimeWarning::kNone) << iso;
  }
}

TEST(TimeScales, After2035BothValuesAreNeededAndThenAcceptedWithAWarning) {
  EXPECT_EQ(kLastDayOfDefaultTimeScales, (CalendarDay{2035, 12, 31}));
  for (const char* iso : {"2036-01-01T00:00:00Z", "2040-01-01T00:00:00Z"}) {
    ObservingConditions c = at(iso);
    EXPECT_EQ(time_scales(c).error(), AstrometryError::kTimeScalesNeeded) << iso;
    ObservedPlaceContext context;
    EXPECT_EQ(context.init(c).error(), AstrometryError::kTimeScalesNeeded) << iso;
    EXPECT_FALSE(context.initialised());
    c.tai_minus_utc_s = 37.0;
    EXPECT_EQ(time_scales(c).error(), AstrometryError::kTimeScalesNeeded) << iso << ": TAI only";
    c.tai_minus_utc_s.reset();
    c.dut1_s = 0.0;
    EXPECT_EQ(time_scales(c).error(), AstrometryError::kTimeScalesNeeded) << iso << ": DUT1 only";
    c.tai_minus_utc_s = 37.0;
    ASSERT_TRUE(context.init(c).ok()) << iso;
    EXPECT_EQ(context.time().warning, TimeWarning::kOperatorTimeScales) << iso;
    EXPECT_NEAR(tt_minus_utc_s(context.time(), c.utc), 37.0 + 32.184, 1e-5) << iso;
    // The given values are still checked.
    c.tai_minus_utc_s = 37.5;
    EXPECT_EQ(time_scales(c).error(), AstrometryError::kBadTaiMinusUtc) << iso;
    c.tai_minus_utc_s = 37.0;
    c.dut1_s = -1.2;
    EXPECT_EQ(time_scales(c).error(), AstrometryError::kBadDut1) << iso;
  }
}

// A leap second the operator sets at the end of 2029 (TAI - UTC 38 s instead of ERFA's 37 s)
// puts UTC one second behind TAI and UT1: for the same UTC label, TT and UT1 are one second
// later, so UT1 - UTC is one second more (+1 s here, from 0). In one second of UT1 the Earth
// turns by 2 pi x 1.00273781191135448 / 86400 rad = 15.0410686" (the rate of the Earth
// rotation angle, IAU 2000), so the sidereal time and the zenith's right ascension grow by that.
// The zenith lies at declination = latitude phi, so on the sky it moves along its parallel by
// 15.0410686" x cos(phi) = 11.772" at the seed's 38.52 deg. One second more of TT changes
// precession-nutation and aberration by microarcseconds only.
TEST(TimeScales, AnOperatorLeapSecondMovesTheZenithBy15ArcsecTimesCosLatitude) {
  const ObservingConditions before = at("2030-06-01T12:00:00Z");
  ObservingConditions after = before;
  after.tai_minus_utc_s = 38.0;
  after.dut1_s = 1.0;
  ObservedPlaceContext a, b;
  ASSERT_TRUE(a.init(before).ok());
  ASSERT_TRUE(b.init(after).ok());
  EXPECT_EQ(a.time().warning, TimeWarning::kTaiMinusUtcPastTable);
  EXPECT_EQ(b.time().warning, TimeWarning::kNone);
  EXPECT_NEAR(tt_minus_utc_s(b.time(), after.utc) - tt_minus_utc_s(a.time(), before.utc), 1.0,
              1e-5);

  const double rotation_arcsec =
      2.0 * std::numbers::pi * 1.00273781191135448 / kSecondsPerDay / kRadPerArcsec;
  const double phi = before.site.latitude_rad;
  const double expected_arcsec = rotation_arcsec * std::cos(phi);
  const RaDec za = a.zenith_apparent();
  const RaDec zb = b.zenith_apparent();
  const double d_ra_arcsec =
      std::remainder(zb.ra_rad - za.ra_rad, 2 * std::numbers::pi) / kRadPerArcsec;
  EXPECT_NEAR(d_ra_arcsec, rotation_arcsec, 1e-3);
  const double moved_arcsec =
      angle_rad(unit_from_ra_dec(za.ra_rad, za.dec_rad), unit_from_ra_dec(zb.ra_rad, zb.dec_rad)) /
      kRadPerArcsec;
  EXPECT_NEAR(moved_arcsec, expected_arcsec, 1e-3);

  // The star in the zenith before the leap second is that far from it after.
  const auto zenith_star = a.icrs_from_ned({0.0, 0.0, -1.0});
  ASSERT_TRUE(zenith_star.ok());
  CatalogStar star;
  star.ra_rad = zenith_star->ra_rad;
  star.dec_rad = zenith_star->dec_rad;
  const auto seen = b.observed(star);
  ASSERT_TRUE(seen.ok());
  const double star_arcsec = angle_rad(seen->dir_ned, {0.0, 0.0, -1.0}) / kRadPerArcsec;
  EXPECT_NEAR(star_arcsec, expected_arcsec, 2e-3);
  std::printf(
      "leap second: zenith moved %.4f\" (expected %.4f\" = %.4f\" x cos %.2f deg), "
      "RA %+.4f\", zenith star %.4f\"\n",
      moved_arcsec, expected_arcsec, rotation_arcsec, phi / kRadPerDeg, d_ra_arcsec, star_arcsec);
}

TEST(TimeScales, UnixNanosecondsAreTheIsoInstant) {
  const UtcInstant epoch = utc_from_unix_ns(0);
  EXPECT_EQ(epoch.jd1 + epoch.jd2, 2440587.5);
  // 2040-01-01T00:00:00Z = 2208988800 s after 1970 (no leap seconds in Unix time).
  const UtcInstant t = utc_from_unix_ns(2'208'988'800'000'000'000);
  const UtcInstant iso = utc("2040-01-01T00:00:00Z");
  EXPECT_NEAR((t.jd1 - iso.jd1) + (t.jd2 - iso.jd2), 0.0, 1e-9 / kSecondsPerDay);
  EXPECT_EQ(calendar_day(t), (CalendarDay{2040, 1, 1}));
}

}  // namespace
}  // namespace zenith::catalog::test
