#include "calib/calibration.h"

#include <gtest/gtest.h>

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <random>
#include <vector>

#include "calib/frames.h"
#include "tests/calib/synthetic_sky.h"

namespace zenith::calib {
namespace {

using testing::kDeg;
using testing::make_stars;
using testing::mapping_rms_error_px;
using testing::random_truth_camera;
using testing::TruthCamera;

// The workspace and solution hold a few hundred kB: keep them off the stack.
struct Solver {
  std::unique_ptr<CalibrationWorkspace> workspace = std::make_unique<CalibrationWorkspace>();
  std::unique_ptr<CalibrationSolution> solution = std::make_unique<CalibrationSolution>();

  Status<CalibError> solve(const std::vector<StarObservation>& stars,
                           const std::vector<FrameObservation>& frames,
                           const SolveOptions& options) {
    return solve_calibration(stars, frames, options, *workspace, *solution);
  }
};

// "ok" or the error, for assertion messages.
std::string_view describe(const Status<CalibError>& status) {
  return status.ok() ? std::string_view("ok") : to_string(status.error());
}

SolveOptions options_for(CalibrationModel model) {
  SolveOptions options;
  options.model = model;
  return options;
}

const std::vector<FrameObservation> kLevelFrame(1);

// Expected radial RMS of least-squares residuals under noise alone: each axis keeps n - p
// of n degrees of freedom, so E[sum r^2] = 2 sigma^2 (n - p).
double noise_only_rms_px(double sigma_px, int stars, int unknowns_per_axis) {
  return sigma_px * std::sqrt(2.0 * (stars - unknowns_per_axis) / stars);
}

TEST(Calibration, NoiseFreeFourteenParameterFitAndItsRepresentationLimit) {
  // Without rotation about the boresight, every error of the truth camera (tilt, focal
  // length, aspect, principal point, radial and tangential distortion) lies in the span of
  // eq. 8 up to the tilt's third-order projective terms: below 1e-4 px over the frame.
  std::mt19937_64 rng(1);
  TruthCamera camera = random_truth_camera(rng);
  camera.boresight_rotation_rad = 0.0;
  camera.radial_k1 = 0.5 / std::pow(std::hypot(383.5, 287.5), 3);
  const auto stars = make_stars(camera, 200, 0, Eigen::Matrix3d::Identity(), 0.0, rng);
  Solver solver;
  const SolveOptions options = options_for(CalibrationModel::kFourteenParameter);
  ASSERT_TRUE(solver.solve(stars, kLevelFrame, options).ok());
  EXPECT_LT(mapping_rms_error_px(solver.solution->params, camera), 1e-4);

  // Turned 10 deg about the boresight, the radial term x r^2 of the camera appears in x' as
  // cos(10) x r^2 + sin(10) y r^2, and eq. 8 has no y r^2 term in x' (nor x r^2 in y'): the
  // seed's model cannot represent it. With 0.5 px of radial distortion at the corners the
  // part left over is about 0.013 px RMS over the frame, a limit of the seed's model (a
  // bias the tests below allow for explicitly).
  camera.boresight_rotation_rad = 10.0 * kDeg;
  const auto turned = make_stars(camera, 200, 0, Eigen::Matrix3d::Identity(), 0.0, rng);
  ASSERT_TRUE(solver.solve(turned, kLevelFrame, options).ok());
  const double bias_px = mapping_rms_error_px(solver.solution->params, camera);
  std::printf("14-parameter representation bias, 10 deg turn, 0.5 px radial: %.4f px RMS\n",
              bias_px);
  EXPECT_GT(bias_px, 5e-3);
  EXPECT_LT(bias_px, 0.5 * std::sin(10.0 * kDeg));
}

TEST(Calibration, FourteenParameterRecoversTheTruthWithinThreeTimesItsPredictedSigma) {
  // 30 random truth cameras, 20 stars, sigma 0.05 px, a 9 x 7 grid over the frame. At each
  // point the fitted mapping's error against the truth camera is compared with 3 times the
  // solver's own predicted sigma, allowing the camera's representation bias (the same stars
  // fitted without noise, see the test above). Gaussian errors exceed 3 sigma at 0.27 % of
  // points, with a sigma estimated from 13 degrees of freedom (Student's t) at 1.0 %; the
  // outlier rejection, which in a 20-star fit now and then removes a good star, adds about
  // 1 % (measured: 2.3 %; 3.6 % with a 3-sigma instead of 4-sigma rejection): at most 3 % may.
  // The normalised error RMS shows that the predicted sigma is honest.
  std::mt19937_64 rng(2);
  Solver solver, noise_free;
  const SolveOptions options = options_for(CalibrationModel::kFourteenParameter);
  int points = 0, beyond = 0;
  double z_sum = 0.0, worst_bias = 0.0;
  for (int trial = 0; trial < 30; ++trial) {
    const TruthCamera camera = random_truth_camera(rng);
    std::mt19937_64 stars_rng(1000 + trial), same_rng(1000 + trial);
    const auto stars = make_stars(camera, 20, 0, Eigen::Matrix3d::Identity(), 0.05, stars_rng);
    auto exact = make_stars(camera, 20, 0, Eigen::Matrix3d::Identity(), 0.0, same_rng);
    ASSERT_TRUE(solver.solve(stars, kLevelFrame, options).ok()) << trial;
    SolveOptions keep_all = options;
    keep_all.max_rejection_passes = 0;
    ASSERT_TRUE(noise_free.solve(exact, kLevelFrame, keep_all).ok()) << trial;
    for (int i = 0; i <= 8; ++i) {
      for (int j = 0; j <= 6; ++j) {
        const Eigen::Vector2d m(-383.5 + 767.0 * i / 8, -287.5 + 575.0 * j / 6);
        const Eigen::Vector2d truth = camera.reference_from_measured(m);
        const Eigen::Vector2d error = reference_from_measured(solver.solution->params, m) - truth;
        const Eigen::Vector2d bias =
            reference_from_measured(noise_free.solution->params, m) - truth;
        const Eigen::Vector2d sigma = solver.solution->predicted_sigma_px(m);
        for (int axis = 0; axis < 2; ++axis) {
          ++points;
          beyond += std::abs(error(axis)) > 3.0 * sigma(axis) + std::abs(bias(axis)) ? 1 : 0;
          z_sum += std::pow((error(axis) - bias(axis)) / sigma(axis), 2);
          worst_bias = std::max(worst_bias, std::abs(bias(axis)));
        }
      }
    }
  }
  const double fraction = static_cast<double>(beyond) / points;
  const double z_rms = std::sqrt(z_sum / points);
  std::printf(
      "beyond 3 predicted sigma (+ bias): %d of %d points (%.2f %%); RMS of error / "
      "predicted sigma %.2f; worst representation bias %.4f px\n",
      beyond, points, 100.0 * fraction, z_rms, worst_bias);
  EXPECT_LE(fraction, 0.03);
  // Student's t with 13 degrees of freedom has an RMS of 1.09 (measured 1.26 with rejection,
  // 1.14 without).
  EXPECT_GT(z_rms, 0.8);
  EXPECT_LT(z_rms, 1.35);
}

TEST(Calibration, ResidualRmsMatchesTheNoiseOnlyExpectation) {
  // sigma 0.05 px, 20 stars, 50 random truth cameras: the pooled residual RMS of the
  // 14-parameter model is within 20 % of sigma sqrt(2 (n - 7) / n) (its own trial-to-trial
  // scatter is 2 %). The 6-parameter model on the same data leaves the distortion in its
  // residuals; on distortion-free cameras it too matches its own expectation.
  constexpr double kSigmaPx = 0.05;
  constexpr int kStars = 20;
  std::mt19937_64 rng(3);
  Solver solver;
  double sum14 = 0.0, sum6 = 0.0, sum6_clean = 0.0;
  constexpr int kTrials = 50;
  for (int trial = 0; trial < kTrials; ++trial) {
    TruthCamera camera = random_truth_camera(rng);
    // At least 0.3 px of radial distortion at the corners, so that every trial has some.
    const double corner_r_px = std::hypot(383.5, 287.5);
    camera.radial_k1 = std::copysign(
        std::max(std::abs(camera.radial_k1), 0.3 / std::pow(corner_r_px, 3)), camera.radial_k1);
    const auto stars = make_stars(camera, kStars, 0, Eigen::Matrix3d::Identity(), kSigmaPx, rng);
    SolveOptions options = options_for(CalibrationModel::kFourteenParameter);
    options.max_rejection_passes = 0;
    ASSERT_TRUE(solver.solve(stars, kLevelFrame, options).ok());
    sum14 += std::pow(solver.solution->quality.rms_px, 2);
    options.model = CalibrationModel::kSixParameter;
    ASSERT_TRUE(solver.solve(stars, kLevelFrame, options).ok());
    sum6 += std::pow(solver.solution->quality.rms_px, 2);

    TruthCamera clean = camera;
    clean.radial_k1 = clean.tangential_p1 = clean.tangential_p2 = 0.0;
    clean.tilt_x_rad = clean.tilt_y_rad = 0.0;  // the tilt's quadratic terms too
    const auto clean_stars =
        make_stars(clean, kStars, 0, Eigen::Matrix3d::Identity(), kSigmaPx, rng);
    ASSERT_TRUE(solver.solve(clean_stars, kLevelFrame, options).ok());
    sum6_clean += std::pow(solver.solution->quality.rms_px, 2);
  }
  const double rms14 = std::sqrt(sum14 / kTrials);
  const double rms6 = std::sqrt(sum6 / kTrials);
  const double rms6_clean = std::sqrt(sum6_clean / kTrials);
  const double expected14 = noise_only_rms_px(kSigmaPx, kStars, 7);
  const double expected6 = noise_only_rms_px(kSigmaPx, kStars, 3);
  std::printf(
      "residual RMS, sigma 0.05 px, 20 stars: 14-param %.4f px (expected %.4f); 6-param %.4f "
      "px on distorted cameras, %.4f px on distortion-free ones (expected %.4f)\n",
      rms14, expected14, rms6, rms6_clean, expected6);
  EXPECT_NEAR(rms14, expected14, 0.2 * expected14);
  EXPECT_NEAR(rms6_clean, expected6, 0.2 * expected6);
  EXPECT_GT(rms6, 1.3 * expected6);  // the pooled RMS scatters by about 3 %
}

TEST(Calibration, SixParameterResidualsFollowTheRadialDistortion) {
  // Pure radial distortion of 0.5 px at the corners, no noise: the 6-parameter residuals are
  // the distortion less its best affine part, so they point along the radius; the
  // 14-parameter residuals vanish and k17 = k27 = k1.
  TruthCamera camera;
  camera.radial_k1 = 0.5 / std::pow(std::hypot(383.5, 287.5), 3);
  std::mt19937_64 rng(4);
  const auto stars = make_stars(camera, 80, 0, Eigen::Matrix3d::Identity(), 0.0, rng);
  Solver solver;
  ASSERT_TRUE(solver.solve(stars, kLevelFrame, options_for(CalibrationModel::kSixParameter)).ok());
  double radial = 0.0, tangential = 0.0;
  for (const StarResidual& r : solver.solution->residuals) {
    const Eigen::Vector2d out = r.measured_px.normalized();
    radial += std::abs(out.dot(r.residual_px));
    tangential += std::abs(out.x() * r.residual_px.y() - out.y() * r.residual_px.x());
  }
  EXPECT_GT(radial, 3.0 * tangential);  // about 1 for residuals of random direction
  EXPECT_GT(solver.solution->quality.rms_px, 0.05);
  ASSERT_TRUE(
      solver.solve(stars, kLevelFrame, options_for(CalibrationModel::kFourteenParameter)).ok());
  EXPECT_LT(solver.solution->quality.rms_px, 1e-6);
  EXPECT_NEAR(solver.solution->params.k17, camera.radial_k1, 1e-3 * camera.radial_k1);
  EXPECT_NEAR(solver.solution->params.k27, camera.radial_k1, 1e-3 * camera.radial_k1);
}

TEST(Calibration, DecompositionAndParametersOfAKnownCamera) {
  // Rotation 4 deg about the boresight, focal length +0.6 %. The camera turned +4 deg sees
  // the sky turned -4 deg, and the nominal pixels are not square (F_y / F_x = 1.0041), so in
  // reference pixels theta1 = atan(-tan(4 deg) F_y / F_x), theta2 = atan(-tan(4 deg) F_x / F_y)
  // and m, n = hypot(cos 4, sin 4 F_y/F_x or F_x/F_y) / 1.006.
  TruthCamera camera;
  camera.boresight_rotation_rad = 4.0 * kDeg;
  camera.focal_scale_x = camera.focal_scale_y = 1.006;
  std::mt19937_64 rng(5);
  const auto stars = make_stars(camera, 40, 0, Eigen::Matrix3d::Identity(), 0.0, rng);
  Solver solver;
  ASSERT_TRUE(solver.solve(stars, kLevelFrame, options_for(CalibrationModel::kSixParameter)).ok());
  const AxisDecomposition& axes = solver.solution->axes;
  const double ratio = camera.optics.focal_length_y_px() / camera.optics.focal_length_x_px();
  const double c = std::cos(4.0 * kDeg), s = std::sin(4.0 * kDeg);
  EXPECT_NEAR(axes.theta1_rad, std::atan(-s / c * ratio), 1e-9);
  EXPECT_NEAR(axes.theta2_rad, std::atan(-s / c / ratio), 1e-9);
  EXPECT_NEAR(axes.m, std::hypot(c, s * ratio) / 1.006, 1e-9);
  EXPECT_NEAR(axes.n, std::hypot(c, s / ratio) / 1.006, 1e-9);
  EXPECT_TRUE(solver.solution->quality.valid()) << solver.solution->quality.invalid_reasons;
}

TEST(Calibration, MultiFrameHalvesTheMappingError) {
  // Same camera and noise (0.05 px): 4 frames of 20 stars, each frame with its own slightly
  // different base attitude, against 1 frame of 20. Mapping error RMS over the whole frame,
  // pooled over 40 trials; theory for the 14-parameter model gives a ratio near
  // sqrt((80 - 8) / (20 - 8)) = 2.45.
  std::mt19937_64 rng(6);
  Solver solver;
  double sum1 = 0.0, sum4 = 0.0;
  for (int trial = 0; trial < 40; ++trial) {
    const TruthCamera camera = random_truth_camera(rng);
    std::vector<StarObservation> all;
    std::vector<FrameObservation> frames;
    for (int f = 0; f < 4; ++f) {
      FrameObservation frame;
      frame.r_base_from_ned = r_base_from_ned({0.3 * f * kDeg, 0.02 * f * kDeg, -0.01 * f * kDeg});
      frames.push_back(frame);
      const auto stars = make_stars(camera, 20, static_cast<std::uint32_t>(f),
                                    frame.r_base_from_ned, 0.05, rng, 100 * f + 1);
      all.insert(all.end(), stars.begin(), stars.end());
    }
    const std::vector<StarObservation> first(all.begin(), all.begin() + 20);
    const std::vector<FrameObservation> first_frame(frames.begin(), frames.begin() + 1);
    const SolveOptions options = options_for(CalibrationModel::kFourteenParameter);
    const auto one = solver.solve(first, first_frame, options);
    ASSERT_TRUE(one.ok()) << describe(one);
    sum1 += std::pow(mapping_rms_error_px(solver.solution->params, camera), 2);
    const auto four = solver.solve(all, frames, options);
    ASSERT_TRUE(four.ok()) << describe(four);
    EXPECT_EQ(solver.solution->quality.frames, 4u);
    sum4 += std::pow(mapping_rms_error_px(solver.solution->params, camera), 2);
  }
  const double rms1 = std::sqrt(sum1 / 40), rms4 = std::sqrt(sum4 / 40);
  std::printf(
      "mapping error RMS over the frame: 1 x 20 stars %.4f px, 4 x 20 stars %.4f px, "
      "ratio %.2f\n",
      rms1, rms4, rms1 / rms4);
  EXPECT_GT(rms1 / rms4, 2.0);
}

TEST(Calibration, TiltedBaseCalibratesToTheLevelParameters) {
  // The same camera on a base at heading 37, pitch 2, roll -1.5 deg with its attitude given:
  // with the same stars and noise the parameters equal the level case's to rounding; with
  // independent stars and noise they agree within 3 combined predicted sigma over the frame.
  std::mt19937_64 rng(7);
  const TruthCamera camera = random_truth_camera(rng);
  const Eigen::Matrix3d r_tilted = r_base_from_ned({37.0 * kDeg, 2.0 * kDeg, -1.5 * kDeg});
  const SolveOptions options = options_for(CalibrationModel::kFourteenParameter);
  std::mt19937_64 same_a(70), same_b(70);
  const auto level_stars = make_stars(camera, 40, 0, Eigen::Matrix3d::Identity(), 0.05, same_a);
  const auto tilted_stars = make_stars(camera, 40, 0, r_tilted, 0.05, same_b);
  FrameObservation tilted_frame;
  tilted_frame.r_base_from_ned = r_tilted;
  const std::vector<FrameObservation> tilted_frames{tilted_frame};

  Solver level, tilted;
  ASSERT_TRUE(level.solve(level_stars, kLevelFrame, options).ok());
  ASSERT_TRUE(tilted.solve(tilted_stars, tilted_frames, options).ok());
  // The level-base assumption would be off by the 2.5 deg tilt: the zenith is 830 px away.
  EXPECT_GT((tilted_stars[0].dir_ned - level_stars[0].dir_ned).norm(), 0.03);
  for (const Eigen::Vector2d& m : {Eigen::Vector2d(-383.5, -287.5), Eigen::Vector2d(0.0, 0.0),
                                   Eigen::Vector2d(383.5, 287.5)}) {
    EXPECT_NEAR((reference_from_measured(level.solution->params, m) -
                 reference_from_measured(tilted.solution->params, m))
                    .norm(),
                0.0, 1e-8);
  }

  // Independent stars and noise: the difference over a 5 x 5 grid, normalised by the two
  // solutions' combined predicted sigma, has an RMS near 1 and stays below 4.
  const auto independent = make_stars(camera, 40, 0, r_tilted, 0.05, rng);
  ASSERT_TRUE(tilted.solve(independent, tilted_frames, options).ok());
  double z_sum = 0.0, z_max = 0.0;
  for (int i = 0; i <= 4; ++i) {
    for (int j = 0; j <= 4; ++j) {
      const Eigen::Vector2d m(-383.5 + 767.0 * i / 4, -287.5 + 575.0 * j / 4);
      const Eigen::Vector2d diff = reference_from_measured(level.solution->params, m) -
                                   reference_from_measured(tilted.solution->params, m);
      const Eigen::Vector2d sigma = (level.solution->predicted_sigma_px(m).array().square() +
                                     tilted.solution->predicted_sigma_px(m).array().square())
                                        .sqrt();
      const Eigen::Vector2d z = diff.cwiseQuotient(sigma);
      z_sum += z.squaredNorm();
      z_max = std::max(z_max, z.cwiseAbs().maxCoeff());
    }
  }
  const double z_rms = std::sqrt(z_sum / 50.0);
  std::printf(
      "tilted vs level base, independent noise: normalised difference RMS %.2f, max "
      "%.2f\n",
      z_rms, z_max);
  EXPECT_LT(z_rms, 2.0);
  EXPECT_LT(z_max, 4.0);
}

TEST(Calibration, OutliersAreRejectedAndReported) {
  std::mt19937_64 rng(8);
  const TruthCamera camera = random_truth_camera(rng);
  auto stars = make_stars(camera, 40, 0, Eigen::Matrix3d::Identity(), 0.05, rng);
  stars[5].measured_px.x() += 3.0;  // a misidentified or blended star
  stars[17].measured_px.y() -= 1.5;
  Solver solver;
  ASSERT_TRUE(
      solver.solve(stars, kLevelFrame, options_for(CalibrationModel::kFourteenParameter)).ok());
  const CalibrationSolution& s = *solver.solution;
  EXPECT_EQ(s.quality.stars_total, 40u);
  EXPECT_GE(s.quality.stars_rejected, 2u);
  EXPECT_LE(s.quality.stars_rejected, 4u);
  EXPECT_TRUE(s.residuals[5].rejected);
  EXPECT_TRUE(s.residuals[17].rejected);
  EXPECT_EQ(s.residuals[5].star_id, stars[5].star_id);
  EXPECT_LT(s.quality.rms_px, 0.1);
  const double error_kept_px = mapping_rms_error_px(s.params, camera);
  EXPECT_LT(error_kept_px, 3.0 * s.quality.max_corner_sigma_px);

  SolveOptions no_rejection = options_for(CalibrationModel::kFourteenParameter);
  no_rejection.max_rejection_passes = 0;
  ASSERT_TRUE(solver.solve(stars, kLevelFrame, no_rejection).ok());
  EXPECT_EQ(solver.solution->quality.stars_rejected, 0u);
  EXPECT_GT(solver.solution->quality.rms_px, 0.3);
  EXPECT_TRUE(solver.solution->quality.has(InvalidReason::kRmsTooHigh));
  EXPECT_GT(mapping_rms_error_px(solver.solution->params, camera), 3.0 * error_kept_px);
}

TEST(Calibration, ReportHasCovarianceCornerSigmaAndVerdict) {
  std::mt19937_64 rng(9);
  const TruthCamera camera = random_truth_camera(rng);
  const auto stars = make_stars(camera, 100, 0, Eigen::Matrix3d::Identity(), 0.05, rng);
  Solver solver;
  ASSERT_TRUE(
      solver.solve(stars, kLevelFrame, options_for(CalibrationModel::kFourteenParameter)).ok());
  const QualityReport& q = solver.solution->quality;
  EXPECT_NEAR(q.sigma_x_px, 0.05, 0.015);
  EXPECT_NEAR(q.sigma_y_px, 0.05, 0.015);
  EXPECT_TRUE(q.covariance.isApprox(q.covariance.transpose()));
  // The x-axis block is sigma_x^2 (A^T A)^-1 of the design in seed units (pixels), computed
  // here independently from the kept stars.
  Eigen::MatrixXd design(static_cast<Eigen::Index>(q.stars_used), 7);
  Eigen::Index row = 0;
  for (const StarResidual& r : solver.solution->residuals) {
    if (r.rejected) continue;
    const double x = r.measured_px.x(), y = r.measured_px.y();
    design.row(row++) << x, y, 1.0, x * x, x * y, y * y, x * (x * x + y * y);
  }
  const Eigen::MatrixXd want =
      q.sigma_x_px * q.sigma_x_px * (design.transpose() * design).inverse();
  EXPECT_LE((q.covariance.topLeftCorner(7, 7) - want)
                .cwiseQuotient(want.cwiseAbs())
                .cwiseAbs()
                .maxCoeff(),
            1e-6);
  EXPECT_GT(q.max_corner_sigma_px, 0.0);
  EXPECT_LT(q.max_corner_sigma_px, 0.1);
  for (const Eigen::Vector2d& s : q.corner_sigma_px) EXPECT_GT(s.minCoeff(), 0.0);
  EXPECT_TRUE(q.valid()) << q.invalid_reasons;
  EXPECT_FALSE(q.equatorial);
  // Without r_eq_from_ned the angles are east/north about the base normal: one pixel near the
  // centre is about 10.86 arcsec.
  for (const StarResidual& r : solver.solution->residuals) {
    EXPECT_NEAR(std::hypot(r.d_alpha_arcsec, r.d_delta_arcsec), 10.86 * r.residual_px.norm(),
                0.05 * 10.86 * r.residual_px.norm() + 1e-6);
  }
}

TEST(Calibration, VerdictFlagsUnphysicalParameters) {
  TruthCamera camera;
  camera.boresight_rotation_rad = 12.0 * kDeg;  // beyond the 10 deg limit
  camera.focal_scale_x = camera.focal_scale_y = 1.07;
  std::mt19937_64 rng(10);
  const auto stars = make_stars(camera, 16, 0, Eigen::Matrix3d::Identity(), 0.05, rng);
  Solver solver;
  ASSERT_TRUE(
      solver.solve(stars, kLevelFrame, options_for(CalibrationModel::kFourteenParameter)).ok());
  const QualityReport& q = solver.solution->quality;
  EXPECT_FALSE(q.valid());
  EXPECT_TRUE(q.has(InvalidReason::kRotationTooLarge));
  EXPECT_TRUE(q.has(InvalidReason::kScaleOff));
  EXPECT_TRUE(q.has(InvalidReason::kTooFewStars));  // 16 < 20 for the 14-parameter model
  EXPECT_FALSE(q.has(InvalidReason::kRmsTooHigh));
}

// Degenerate inputs.

class Degenerate : public ::testing::Test {
 protected:
  void SetUp() override {
    std::mt19937_64 rng(11);
    camera_ = random_truth_camera(rng);
    stars_ = make_stars(camera_, 30, 0, Eigen::Matrix3d::Identity(), 0.05, rng);
  }
  CalibError error_of(const std::vector<StarObservation>& stars,
                      CalibrationModel model = CalibrationModel::kFourteenParameter,
                      const std::vector<FrameObservation>& frames = kLevelFrame) {
    const auto status = solver_.solve(stars, frames, options_for(model));
    EXPECT_FALSE(status.ok());
    return status.ok() ? CalibError::kInvalidInput : status.error();
  }
  TruthCamera camera_;
  std::vector<StarObservation> stars_;
  Solver solver_;
};

TEST_F(Degenerate, TooFewStars) {
  for (const std::size_t n : {0u, 3u, 13u}) {
    const std::vector<StarObservation> few(stars_.begin(), stars_.begin() + n);
    EXPECT_EQ(error_of(few), CalibError::kTooFewStars) << n;
  }
  const std::vector<StarObservation> three(stars_.begin(), stars_.begin() + 3);
  EXPECT_EQ(error_of(three, CalibrationModel::kSixParameter), CalibError::kTooFewStars);
  const std::vector<StarObservation> fourteen(stars_.begin(), stars_.begin() + 14);
  EXPECT_TRUE(
      solver_.solve(fourteen, kLevelFrame, options_for(CalibrationModel::kFourteenParameter)).ok());
  EXPECT_EQ(std::string_view(to_string(CalibError::kTooFewStars)), "too few stars for the model");
}

TEST_F(Degenerate, CollinearStars) {
  std::vector<StarObservation> line = stars_;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const double t = -1.0 + 2.0 * static_cast<double>(i) / static_cast<double>(line.size() - 1);
    const Eigen::Vector2d m(350.0 * t, 200.0 * t + 3.0);
    line[i].measured_px = m;
    line[i].dir_ned = camera_.base_from_measured(m);
  }
  EXPECT_EQ(error_of(line), CalibError::kRankDeficient);
  EXPECT_EQ(error_of(line, CalibrationModel::kSixParameter), CalibError::kRankDeficient);
}

TEST_F(Degenerate, AllInOneCorner) {
  std::vector<StarObservation> corner = stars_;
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> patch(0.0, 60.0);
  for (StarObservation& star : corner) {
    const Eigen::Vector2d m(380.0 - patch(rng), 285.0 - patch(rng));
    star.measured_px = m;
    star.dir_ned = camera_.base_from_measured(m);
  }
  EXPECT_EQ(error_of(corner), CalibError::kIllConditioned);
  EXPECT_EQ(error_of(corner, CalibrationModel::kSixParameter), CalibError::kIllConditioned);
}

TEST_F(Degenerate, NonFiniteInputs) {
  for (const double bad :
       {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    std::vector<StarObservation> stars = stars_;
    stars[4].measured_px.y() = bad;
    EXPECT_EQ(error_of(stars), CalibError::kNonFiniteInput);
    stars = stars_;
    stars[7].dir_ned.x() = bad;
    EXPECT_EQ(error_of(stars), CalibError::kNonFiniteInput);
    stars = stars_;
    stars[9].weight = bad;
    EXPECT_EQ(error_of(stars), CalibError::kNonFiniteInput);
    std::vector<FrameObservation> frames(1);
    frames[0].r_base_from_ned(1, 2) = bad;
    EXPECT_EQ(error_of(stars_, CalibrationModel::kFourteenParameter, frames),
              CalibError::kNonFiniteInput);
  }
}

TEST_F(Degenerate, DuplicateStars) {
  std::vector<StarObservation> same_id = stars_;
  same_id[12].star_id = same_id[3].star_id;
  EXPECT_EQ(error_of(same_id), CalibError::kDuplicateStar);
  std::vector<StarObservation> same_centroid = stars_;
  same_centroid[20].measured_px = same_centroid[2].measured_px;
  EXPECT_EQ(error_of(same_centroid), CalibError::kDuplicateStar);
  // The same id in another frame is the same star seen again, not a duplicate.
  std::vector<StarObservation> two_frames = stars_;
  std::vector<FrameObservation> frames(2);
  for (std::size_t i = 15; i < two_frames.size(); ++i) {
    two_frames[i].frame_index = 1;
    two_frames[i].star_id = two_frames[i - 15].star_id;
  }
  EXPECT_TRUE(
      solver_.solve(two_frames, frames, options_for(CalibrationModel::kFourteenParameter)).ok());
}

TEST_F(Degenerate, InvalidWeightsFramesAndDirections) {
  std::vector<StarObservation> stars = stars_;
  stars[1].weight = 0.0;
  EXPECT_EQ(error_of(stars), CalibError::kInvalidInput);
  stars = stars_;
  stars[2].frame_index = 3;
  EXPECT_EQ(error_of(stars), CalibError::kInvalidInput);
  stars = stars_;
  stars[3].dir_ned = Eigen::Vector3d(0.0, 0.0, 1.0);  // the nadir
  EXPECT_EQ(error_of(stars), CalibError::kBelowHorizon);
  EXPECT_EQ(error_of(stars_, CalibrationModel::kFourteenParameter, {}), CalibError::kInvalidInput);
}

}  // namespace
}  // namespace zenith::calib
