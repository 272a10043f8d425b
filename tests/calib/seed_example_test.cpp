// The seed paper's example (docs/calibration-method.md): its time, site and 20 stars, observed
// places computed here with ERFA directly (calib does not depend on catalog), a plausible sensor
// model with 0.1 px centroid noise, the 14-parameter calibration, and the report in the seed's
// Table 1-2 format. Also: what the seed's printed parameters would mean, and the size of the error
// its J2000 shortcut makes.
#include <erfa.h>
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>
#include <random>
#include <vector>

#include "calib/calibration.h"
#include "calib/calibration_params.h"
#include "calib/projection.h"
#include "tests/calib/synthetic_sky.h"

namespace zenith::calib {
namespace {

using testing::kDeg;
constexpr double kArcsec = kDeg / 3600.0;

// Tables 1-2, the reference columns alpha, delta (deg): J2000 ICRS positions
// (docs/calibration-method.md).
constexpr std::array<std::array<double, 2>, 20> kSeedStarsIcrsDeg = {{
    {24.21071, 38.45335}, {24.38359, 38.51619}, {22.54277, 38.58547}, {22.85963, 38.76712},
    {22.65236, 38.77939}, {23.59944, 38.84573}, {21.98137, 39.36429}, {24.58269, 39.35488},
    {22.78832, 39.39026}, {22.76031, 39.49461}, {23.58251, 39.63954}, {21.80973, 39.65436},
    {23.98537, 39.88172}, {22.24635, 38.40342}, {23.17497, 38.45022}, {23.27531, 38.57057},
    {21.97679, 38.68169}, {24.56489, 38.81722}, {23.87319, 38.99310}, {22.18576, 39.46532},
}};
const double kLongitudeRad = (121.0 + 23.0 / 60.0 + 40.0 / 3600.0) * kDeg;
const double kLatitudeRad = (38.0 + 31.0 / 60.0 + 20.0 / 3600.0) * kDeg;

struct Epoch {
  double utc1 = 0.0, utc2 = 0.0;
  double last_rad = 0.0;  // local apparent sidereal time (UT1 = UTC)
};

Epoch seed_epoch() {
  Epoch epoch;
  EXPECT_EQ(eraDtf2d("UTC", 2011, 12, 14, 11, 53, 39.343, &epoch.utc1, &epoch.utc2), 0);
  double tai1, tai2, tt1, tt2;
  EXPECT_EQ(eraUtctai(epoch.utc1, epoch.utc2, &tai1, &tai2), 0);
  EXPECT_EQ(eraTaitt(tai1, tai2, &tt1, &tt2), 0);
  epoch.last_rad = eraAnp(eraGst06a(epoch.utc1, epoch.utc2, tt1, tt2) + kLongitudeRad);
  return epoch;
}

// Observed direction in ned of an ICRS position (no refraction: pressure 0).
Eigen::Vector3d observed_ned(double ra_rad, double dec_rad, const Epoch& epoch) {
  double aob, zob, hob, dob, rob, eo;
  EXPECT_EQ(eraAtco13(ra_rad, dec_rad, 0, 0, 0, 0, epoch.utc1, epoch.utc2, 0.0, kLongitudeRad,
                      kLatitudeRad, 0.0, 0.0, 0.0, 0.0, 15.0, 0.5, 0.55, &aob, &zob, &hob, &dob,
                      &rob, &eo),
            0);
  return {std::cos(aob) * std::sin(zob), std::sin(aob) * std::sin(zob), -std::cos(zob)};
}

// ned -> equatorial of date (true equator and equinox) for the local sidereal time and
// latitude: the frame of the seed's alpha, delta of date.
Eigen::Matrix3d r_eq_from_ned(double last_rad, double phi_rad) {
  Eigen::Matrix3d r_meridian_from_eq;  // x to the meridian's equator point, y east, z pole
  r_meridian_from_eq << std::cos(last_rad), std::sin(last_rad), 0, -std::sin(last_rad),
      std::cos(last_rad), 0, 0, 0, 1;
  Eigen::Matrix3d r_ned_from_meridian;
  r_ned_from_meridian << -std::sin(phi_rad), 0, std::cos(phi_rad), 0, 1, 0, -std::cos(phi_rad), 0,
      -std::sin(phi_rad);
  return (r_ned_from_meridian * r_meridian_from_eq).transpose();
}

Eigen::Vector3d unit_from_radec(double ra_rad, double dec_rad) {
  return {std::cos(dec_rad) * std::cos(ra_rad), std::cos(dec_rad) * std::sin(ra_rad),
          std::sin(dec_rad)};
}

// A plausible sensor: boresight toward the seed's star field, about 0.8 deg from the zenith
// (its stars' mean is 0.78 deg away: the camera was not looking straight up, or the base was
// not level), turned 0.5 deg, focal length +0.3 %, aspect +0.1 %, principal point
// (2, -1.5) px, 0.2 px radial and 0.05 px tangential distortion at the corners.
testing::TruthCamera seed_camera(const Eigen::Vector3d& field_centre_base) {
  testing::TruthCamera camera;
  camera.boresight_rotation_rad = 0.5 * kDeg;
  const Eigen::Vector3d w =
      (Eigen::AngleAxisd(camera.boresight_rotation_rad, Eigen::Vector3d::UnitZ()) *
       (r_cam_from_base_nominal() * field_centre_base))
          .normalized();
  camera.tilt_x_rad = std::asin(w.y());
  camera.tilt_y_rad = std::atan2(-w.x(), w.z());
  camera.focal_scale_x = 1.003;
  camera.focal_scale_y = 1.004;
  camera.principal_point_px = {2.0, -1.5};
  const double corner_r_px = std::hypot(383.5, 287.5);
  camera.radial_k1 = 0.2 / std::pow(corner_r_px, 3);
  camera.tangential_p1 = 0.05 / (3.0 * corner_r_px * corner_r_px);
  return camera;
}

struct SeedSetup {
  Epoch epoch;
  Eigen::Matrix3d r_eq_from_ned_of_date;
  testing::TruthCamera camera;
  std::vector<StarObservation> stars;
  std::vector<FrameObservation> frames;
};

SeedSetup make_seed_setup() {
  SeedSetup setup;
  setup.epoch = seed_epoch();
  setup.r_eq_from_ned_of_date = r_eq_from_ned(setup.epoch.last_rad, kLatitudeRad);
  std::vector<Eigen::Vector3d> dirs_ned;
  for (const auto& star : kSeedStarsIcrsDeg) {
    dirs_ned.push_back(observed_ned(star[0] * kDeg, star[1] * kDeg, setup.epoch));
  }
  // Level base, fiducial to the east (heading 90 deg): then x_cam0 is east and y_cam0 north,
  // the seed's own axes (x' = f mu / p_x, y' = f nu / p_y of its eq. 4), and the field's long
  // side (2.2 deg of RA) lies along the frame's 768 px. The camera looks at the middle of the
  // stars' extent.
  const Eigen::Matrix3d r_base = r_base_from_ned({90.0 * kDeg, 0.0, 0.0});
  Eigen::Vector2d low = Eigen::Vector2d::Constant(1e9), high = -low;
  for (const Eigen::Vector3d& dir : dirs_ned) {
    const Eigen::Vector2d reference = *reference_from_base(r_base * dir, Optics{});
    low = low.cwiseMin(reference);
    high = high.cwiseMax(reference);
  }
  setup.camera = seed_camera(base_from_reference(0.5 * (low + high), Optics{}));
  std::mt19937_64 rng(2011);
  std::normal_distribution<double> noise(0.0, 0.1);
  for (std::size_t i = 0; i < dirs_ned.size(); ++i) {
    StarObservation star;
    star.star_id = static_cast<std::uint32_t>(i + 1);
    star.dir_ned = dirs_ned[i];
    star.measured_px = setup.camera.measured_from_base(r_base * dirs_ned[i]) +
                       Eigen::Vector2d(noise(rng), noise(rng));
    setup.stars.push_back(star);
  }
  FrameObservation frame;
  frame.r_base_from_ned = r_base;
  frame.r_eq_from_ned = setup.r_eq_from_ned_of_date;
  setup.frames.push_back(frame);
  return setup;
}

TEST(SeedExample, ZenithOfDateMatchesThePaper) {
  // The seed prints alpha0 = 22 deg 36' 57.5", delta0 = 38 deg 31' 20.3". Apparent sidereal
  // time with UT1 = UTC gives 13.5" more (7.2" with the IERS UT1 - UTC of -0.42 s; the
  // printed S_G is closest to the mean sidereal time, 1.5" away): the seed's zenith is good
  // to about 15", a pixel and a half.
  const Epoch epoch = seed_epoch();
  const double alpha0_deg = (22.0 + 36.0 / 60.0 + 57.5 / 3600.0);
  EXPECT_NEAR(epoch.last_rad / kDeg, alpha0_deg, 15.0 / 3600.0);
  // The zenith of date this test's sky is built with (straight up in ned through its
  // r_eq_from_ned) against astropy's: RA = local apparent sidereal time (IAU 2006/2000A,
  // UT1 = UTC as here), Dec = latitude. Made by tests/catalog/data/make_zenith_reference.py
  // (astropy 5.2.1); rerun it with /usr/bin/python3 to renew the values.
  constexpr double kAstropyZenithRaUtcDeg = 22.619580257743;  // LAST
  constexpr double kZenithDecDeg = 38.522222222222;
  const auto arcsec = [](double a_deg, double b_deg) {
    return std::remainder(a_deg - b_deg, 360.0) * 3600.0;
  };
  EXPECT_NEAR(arcsec(epoch.last_rad / kDeg, kAstropyZenithRaUtcDeg), 0.0, 1e-3);
  const Eigen::Vector3d zenith_eq =
      make_seed_setup().r_eq_from_ned_of_date * Eigen::Vector3d(0.0, 0.0, -1.0);
  EXPECT_NEAR(arcsec(std::atan2(zenith_eq.y(), zenith_eq.x()) / kDeg, kAstropyZenithRaUtcDeg), 0.0,
              1e-3);
  EXPECT_NEAR(arcsec(std::asin(zenith_eq.z()) / kDeg, kZenithDecDeg), 0.0, 1e-3);
}

TEST(SeedExample, CalibratesTheSeedStarsAndPrintsTheSeedTables) {
  const SeedSetup setup = make_seed_setup();
  for (const StarObservation& star : setup.stars) {
    ASSERT_LT(std::abs(star.measured_px.x()), 383.5) << star.star_id;
    ASSERT_LT(std::abs(star.measured_px.y()), 287.5) << star.star_id;
  }
  auto workspace = std::make_unique<CalibrationWorkspace>();
  auto solution = std::make_unique<CalibrationSolution>();
  SolveOptions options;
  options.model = CalibrationModel::kFourteenParameter;
  const auto status = solve_calibration(setup.stars, setup.frames, options, *workspace, *solution);
  ASSERT_TRUE(status.ok()) << to_string(status.error());
  const CalibrationSolution& s = *solution;

  std::printf(
      "Seed example, 2011-12-14T11:53:39.343Z, 121d23'40\"E 38d31'20\"N, 20 stars, "
      "0.1 px noise, %s model\n",
      std::string(to_string(s.params.model)).c_str());
  std::printf("%3s %10s %10s %8s %10s %10s %8s %8s\n", "i", "alpha^B", "alpha", "d_alpha",
              "delta^B", "delta", "d_delta", "rejected");
  for (const StarResidual& r : s.residuals) {
    std::printf("%3u %10.5f %10.5f %8.1f %10.5f %10.5f %8.1f %8s\n", r.star_id, r.alpha_b_deg,
                r.alpha_deg, r.d_alpha_arcsec, r.delta_b_deg, r.delta_deg, r.d_delta_arcsec,
                r.rejected ? "yes" : "");
  }
  const QualityReport& q = s.quality;
  std::printf("RA error  max %.2f\"  mean |err| %.2f\"  RMS %.2f\"\n", q.d_alpha_arcsec.max_abs,
              q.d_alpha_arcsec.mean_abs, q.d_alpha_arcsec.rms);
  std::printf("Dec error max %.2f\"  mean |err| %.2f\"  RMS %.2f\"\n", q.d_delta_arcsec.max_abs,
              q.d_delta_arcsec.mean_abs, q.d_delta_arcsec.rms);
  std::printf("a=%.9f b=%.9f c=%.6f d=%.9f e=%.9f f=%.6f\n", s.params.a, s.params.b, s.params.c,
              s.params.d, s.params.e, s.params.f);
  std::printf("k14=%.6e k15=%.6e k16=%.6e k17=%.6e k24=%.6e k25=%.6e k26=%.6e k27=%.6e\n",
              s.params.k14, s.params.k15, s.params.k16, s.params.k17, s.params.k24, s.params.k25,
              s.params.k26, s.params.k27);
  std::printf(
      "theta1=%.4f deg theta2=%.4f deg m=%.6f n=%.6f; rms %.3f px, corner sigma %.3f "
      "px, valid %s (reasons 0x%x)\n",
      s.axes.theta1_rad / kDeg, s.axes.theta2_rad / kDeg, s.axes.m, s.axes.n, q.rms_px,
      q.max_corner_sigma_px, q.valid() ? "yes" : "no", q.invalid_reasons);

  EXPECT_TRUE(q.equatorial);
  EXPECT_EQ(q.stars_used, 20u);
  // 0.1 px is 1.09" per axis; 20 stars less 7 unknowns leave sqrt(13/20) of it in residuals,
  // 0.88" in Dec and 0.88" / cos(39 deg) = 1.13" in plain RA differences. Bounds: the 2-sigma
  // range of an RMS of 20 values.
  EXPECT_GT(q.d_delta_arcsec.rms, 0.55);
  EXPECT_LT(q.d_delta_arcsec.rms, 1.25);
  EXPECT_GT(q.d_alpha_arcsec.rms, 0.7);
  EXPECT_LT(q.d_alpha_arcsec.rms, 1.6);
  // The calibration recovers the camera: the directions of the frame centre and corners agree
  // with the truth within 3 predicted sigma (plus the model's bias, below 0.01 px here),
  // and the calibration maps them back to the observed stars.
  const CalibrationParams params = CalibrationParams::from_solution(s, options.optics);
  for (const Eigen::Vector2d& m :
       {Eigen::Vector2d(0.0, 0.0), Eigen::Vector2d(383.5, 287.5), Eigen::Vector2d(-383.5, 0.0)}) {
    const double error_px =
        std::acos(
            std::min(1.0, params.base_from_measured(m).dot(setup.camera.base_from_measured(m)))) /
        (kArcsec * 10.86);
    EXPECT_LT(error_px, 3.0 * s.predicted_sigma_px(m).norm() + 0.01) << m.transpose();
  }
}

TEST(SeedExample, TheJ2000ShortcutIsASilentNineArcminuteError) {
  // Calibrating against the J2000 catalog positions as if they were places of date (what the
  // seed's tables suggest it did) gives residuals as good as the correct calibration, because
  // the affine terms absorb the offset, but the absolute orientation is wrong by it: 12 years
  // of precession (plus nutation and aberration) at this field, about 9.4' on the sky (10.5'
  // in plain RA, the "about 11'" of docs/calibration-method.md).
  const SeedSetup setup = make_seed_setup();
  std::vector<StarObservation> shortcut = setup.stars;
  for (std::size_t i = 0; i < shortcut.size(); ++i) {
    shortcut[i].dir_ned =
        setup.r_eq_from_ned_of_date.transpose() *
        unit_from_radec(kSeedStarsIcrsDeg[i][0] * kDeg, kSeedStarsIcrsDeg[i][1] * kDeg);
  }
  auto workspace = std::make_unique<CalibrationWorkspace>();
  auto right = std::make_unique<CalibrationSolution>();
  auto wrong = std::make_unique<CalibrationSolution>();
  SolveOptions options;
  ASSERT_TRUE(solve_calibration(setup.stars, setup.frames, options, *workspace, *right).ok());
  ASSERT_TRUE(solve_calibration(shortcut, setup.frames, options, *workspace, *wrong).ok());
  const CalibrationParams p_right = CalibrationParams::from_solution(*right, options.optics);
  const CalibrationParams p_wrong = CalibrationParams::from_solution(*wrong, options.optics);
  const double error_arcsec =
      std::acos(
          p_right.base_from_measured({0.0, 0.0}).dot(p_wrong.base_from_measured({0.0, 0.0}))) /
      kArcsec;
  std::printf(
      "J2000 shortcut: orientation error at the frame centre %.1f\" (%.2f'), residual "
      "RMS %.3f px vs %.3f px with observed places\n",
      error_arcsec, error_arcsec / 60.0, wrong->quality.rms_px, right->quality.rms_px);
  EXPECT_GT(error_arcsec, 8.0 * 60.0);
  EXPECT_LT(error_arcsec, 11.0 * 60.0);
  EXPECT_LT(wrong->quality.rms_px, 1.5 * right->quality.rms_px);  // silent
}

TEST(SeedExample, ThePrintedParametersCannotBeSmallCorrections) {
  // Eq. 7 makes a, b, d, e dimensionless corrections (a = m cos(theta1) - 1). The printed
  // a = 145.39, b = 209.87 would make the x axis 146 times too long and turn the y axis by
  // -89.7 deg with a scale of 210: a star 100 px right of centre would be put 14,638 px away,
  // 77 frame widths off the chip. The printed k17 = 5.99e-7 would add 53 px of "distortion"
  // at the corner of a 160 mm lens. Our verdict refuses such a solution (scale and rotation).
  ModelParams printed;
  printed.model = CalibrationModel::kFourteenParameter;
  printed.a = 145.393138860119170, printed.b = 209.870119791020730;
  printed.c = -1.993554530115139, printed.d = 0.056470972606988;
  printed.e = 0.056707150294171, printed.f = -0.000751652930937;
  printed.k14 = 1.13653207e-7, printed.k15 = 3.8131996e-8, printed.k16 = -1.84298046e-6;
  printed.k17 = 5.98992783e-7, printed.k24 = 2.268707459e-6, printed.k25 = -6.7048319e-8;
  printed.k26 = -1.579357e-9, printed.k27 = 9.175466e-9;
  const AxisDecomposition axes = decompose(printed);
  EXPECT_NEAR(axes.m, 146.39, 0.01);
  EXPECT_NEAR(axes.n, 209.87, 0.01);
  EXPECT_NEAR(axes.theta2_rad / kDeg, -89.71, 0.01);
  EXPECT_NEAR(reference_from_measured(printed, {100.0, 0.0}).x(), 14638.0, 1.0);
  EXPECT_NEAR(printed.k17 * 383.5 * (383.5 * 383.5 + 287.5 * 287.5), 53.0, 1.0);

  // What they likely are: hypot(145.39, 209.87) = 255.3 px = 0.770 deg, the distance of the
  // zenith of date from the seed's star field (0.78 deg, docs/calibration-method.md): pixel offsets
  // of the zenith from the frame centre, printed where a and b belong.
  const Epoch epoch = seed_epoch();
  Eigen::Vector3d field = Eigen::Vector3d::Zero();
  for (const auto& star : kSeedStarsIcrsDeg) {
    field += observed_ned(star[0] * kDeg, star[1] * kDeg, epoch);
  }
  const double field_to_zenith_deg =
      std::acos(field.normalized().dot(Eigen::Vector3d(0.0, 0.0, -1.0))) / kDeg;
  const Optics optics;
  const double printed_offset_deg = std::atan(std::hypot(printed.a / optics.focal_length_x_px(),
                                                         printed.b / optics.focal_length_y_px())) /
                                    kDeg;
  std::printf("hypot(a, b) as a zenith offset: %.3f deg; star field to zenith: %.3f deg\n",
              printed_offset_deg, field_to_zenith_deg);
  EXPECT_NEAR(printed_offset_deg, field_to_zenith_deg, 0.1);
}

}  // namespace
}  // namespace zenith::calib
