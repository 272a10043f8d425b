#include "firmware/attitude/attitude_estimate.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <numbers>
#include <random>
#include <span>
#include <vector>

namespace zenith::firmware {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kArcsec = kDeg / 3600.0;

// Stars spread over a 2.3 x 1.7 deg field around the base's up direction (-z_base).
std::vector<Eigen::Vector3d> field_directions_base(int count, std::mt19937& rng) {
  std::uniform_real_distribution<double> ux(-1.15 * kDeg, 1.15 * kDeg);
  std::uniform_real_distribution<double> uy(-0.85 * kDeg, 0.85 * kDeg);
  std::vector<Eigen::Vector3d> dirs;
  for (int i = 0; i < count; ++i)
    dirs.push_back(Eigen::Vector3d(ux(rng), uy(rng), -1.0).normalized());
  return dirs;
}

Eigen::Vector3d perturb(const Eigen::Vector3d& dir, double sigma_rad, std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, sigma_rad);
  const Eigen::Vector3d a = dir.unitOrthogonal();
  const Eigen::Vector3d b = dir.cross(a);
  return (dir + n(rng) * a + n(rng) * b).normalized();
}

TEST(AttitudeEstimate, RecoversATiltedBaseWithoutNoise) {
  std::mt19937 rng(1);
  const calib::BaseAttitude truth{37.0 * kDeg, 2.0 * kDeg, -1.5 * kDeg};
  const Eigen::Matrix3d r = calib::r_base_from_ned(truth);
  std::vector<StarPair> pairs;
  for (const auto& b : field_directions_base(20, rng)) {
    pairs.push_back({b, r.transpose() * b, 1.0 * kArcsec});
  }
  const auto est = estimate_attitude(pairs);
  ASSERT_TRUE(est.ok());
  EXPECT_NEAR(est->attitude.heading_rad, truth.heading_rad, 1e-12);
  EXPECT_NEAR(est->attitude.pitch_rad, truth.pitch_rad, 1e-12);
  EXPECT_NEAR(est->attitude.roll_rad, truth.roll_rad, 1e-12);
  EXPECT_LT(est->residual_rms_rad, 1e-12);
  EXPECT_TRUE(est->q_base_from_ned.toRotationMatrix().isApprox(r, 1e-12));
}

// A bright star 13" off (a blend matched to its fainter component, as found on a simulated
// frame) pulls the weighted fit by tens of arcsec in heading; the robust estimate leaves it out
// and agrees with the fit of the good stars alone, and leaves a clean set untouched.
TEST(AttitudeEstimate, RobustEstimateLeavesOutABrightBlend) {
  std::mt19937 rng(11);
  const calib::BaseAttitude truth{157.0 * kDeg, -0.8 * kDeg, -2.4 * kDeg};
  const Eigen::Matrix3d r = calib::r_base_from_ned(truth);
  const double sigma = 0.5 * kArcsec;
  std::vector<StarPair> pairs;
  for (const auto& b : field_directions_base(30, rng)) {
    pairs.push_back({perturb(b, sigma, rng), r.transpose() * b, 2.0 * kArcsec});
  }
  std::vector<StarPair> clean = pairs;
  // The blend: near the field's edge, 13" off, weighted as a bright star (0.1" sigma).
  const Eigen::Vector3d edge = Eigen::Vector3d(1.1 * kDeg, 0.8 * kDeg, -1.0).normalized();
  const Eigen::Vector3d off = perturb(edge, 0.0, rng) + 13.0 * kArcsec * edge.unitOrthogonal();
  pairs.push_back({off.normalized(), r.transpose() * edge, 0.1 * kArcsec});

  const auto plain = estimate_attitude(pairs);
  ASSERT_TRUE(plain.ok());
  std::vector<double> scratch(pairs.size());
  const auto robust =
      estimate_attitude_rejecting_outliers(pairs, 2.7 * kArcsec, std::span<double>(scratch));
  ASSERT_TRUE(robust.ok());
  EXPECT_EQ(robust->rejected_stars, 1u);
  EXPECT_EQ(robust->stars, 30u);
  const auto reference = estimate_attitude(clean);
  ASSERT_TRUE(reference.ok());
  EXPECT_GT(std::abs(plain->attitude.heading_rad - truth.heading_rad), 10.0 * kArcsec);
  EXPECT_NEAR(robust->attitude.heading_rad, reference->attitude.heading_rad, 1e-9);
  EXPECT_NEAR(robust->attitude.pitch_rad, reference->attitude.pitch_rad, 1e-9);

  std::vector<double> clean_scratch(clean.size());
  const auto untouched =
      estimate_attitude_rejecting_outliers(clean, 2.7 * kArcsec, std::span<double>(clean_scratch));
  ASSERT_TRUE(untouched.ok());
  EXPECT_EQ(untouched->rejected_stars, 0u);
  EXPECT_NEAR(untouched->attitude.heading_rad, reference->attitude.heading_rad, 1e-12);
}

// The reported sigmas must match the scatter of the estimates over many noisy trials: the
// narrow field makes heading (rotation about the near-vertical boresight) much weaker than
// pitch and roll, and the estimate must say so.
TEST(AttitudeEstimate, SigmaMatchesMonteCarloScatter) {
  std::mt19937 rng(7);
  const calib::BaseAttitude truth{120.0 * kDeg, -0.5 * kDeg, 0.8 * kDeg};
  const Eigen::Matrix3d r = calib::r_base_from_ned(truth);
  const auto dirs = field_directions_base(25, rng);
  const double sigma = 1.5 * kArcsec;
  constexpr int kTrials = 400;
  Eigen::Vector3d sum_sq = Eigen::Vector3d::Zero();
  Eigen::Vector3d reported = Eigen::Vector3d::Zero();
  for (int t = 0; t < kTrials; ++t) {
    std::vector<StarPair> pairs;
    for (const auto& b : dirs) pairs.push_back({perturb(b, sigma, rng), r.transpose() * b, sigma});
    const auto est = estimate_attitude(pairs, false);
    ASSERT_TRUE(est.ok());
    const Eigen::Vector3d err(
        std::remainder(est->attitude.heading_rad - truth.heading_rad, 2 * std::numbers::pi),
        est->attitude.pitch_rad - truth.pitch_rad, est->attitude.roll_rad - truth.roll_rad);
    sum_sq += err.cwiseProduct(err);
    reported = est->sigma_hpr_rad;
  }
  const Eigen::Vector3d scatter = (sum_sq / kTrials).cwiseSqrt();
  // 400 trials: the sample standard deviation is within about 3.5 * 1/sqrt(2*400) = 12% of
  // the true one with high probability.
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(scatter(k) / reported(k), 1.0, 0.15) << "axis " << k;
  }
  EXPECT_GT(reported(0), 10.0 * reported(1));  // heading is the weak axis
}

TEST(AttitudeEstimate, RejectsBadInput) {
  const Eigen::Vector3d up(0, 0, -1);
  EXPECT_EQ(estimate_attitude(std::span<const StarPair>{}).error(), AttitudeError::kTooFewStars);
  const std::array<StarPair, 2> parallel{StarPair{up, up, kArcsec}, StarPair{up, up, kArcsec}};
  EXPECT_EQ(estimate_attitude(parallel).error(), AttitudeError::kDegenerateGeometry);
  std::array<StarPair, 2> nan_pair{StarPair{up, up, kArcsec},
                                   StarPair{Eigen::Vector3d(NAN, 0, -1), up, kArcsec}};
  EXPECT_EQ(estimate_attitude(nan_pair).error(), AttitudeError::kNonFiniteInput);
  nan_pair[1] = StarPair{Eigen::Vector3d(0.01, 0, -1).normalized(), up, 0.0};
  EXPECT_EQ(estimate_attitude(nan_pair).error(), AttitudeError::kNonFiniteInput);
}

}  // namespace
}  // namespace zenith::firmware
