#include "firmware/attitude/consistency_gate.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

namespace zenith::firmware {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kArcsec = kDeg / 3600.0;

// Independent values of the chi-square upper quantile, from SciPy 1.10.1 (python3-scipy):
//   import scipy.stats as s
//   for k in [1,2,3,4,5,9,15,21,40,99,199,509]:
//       print(k, s.chi2.isf(1e-6, k), s.chi2.isf(1e-5, k))
struct QuantileCase {
  int dof;
  double at_1e6;
  double at_1e5;
};
constexpr QuantileCase kScipyQuantiles[] = {
    {1, 23.92812698, 19.51142096},   {2, 27.63102112, 23.02585093},
    {3, 30.66484971, 25.90174975},   {4, 33.37684158, 28.47325542},
    {5, 35.88818688, 30.85618994},   {9, 44.81093787, 39.34065373},
    {15, 56.4934425, 50.49300558},   {21, 67.14650873, 60.70033312},
    {40, 97.65295742, 90.07909063},  {99, 180.7920153, 170.7980141},
    {199, 308.6009668, 295.7837819}, {509, 675.3024948, 656.6914743},
};

TEST(ConsistencyGate, QuantileAgreesWithScipy) {
  for (const QuantileCase& c : kScipyQuantiles) {
    // The table has 10 significant digits.
    EXPECT_NEAR(chi_square_upper_quantile(c.dof, 1e-6), c.at_1e6, 1e-8 * c.at_1e6) << c.dof;
    EXPECT_NEAR(chi_square_upper_quantile(c.dof, 1e-5), c.at_1e5, 1e-8 * c.at_1e5) << c.dof;
  }
}

TEST(ConsistencyGate, SurvivalAgreesWithScipy) {
  // s.chi2.sf(30.0, 7), s.chi2.sf(12.5, 8), s.chi2.sf(400, 300)
  EXPECT_NEAR(chi_square_survival(7, 30.0), 9.495972508134177e-05, 1e-12);
  EXPECT_NEAR(chi_square_survival(8, 12.5), 0.1302503547279264, 1e-12);
  EXPECT_NEAR(chi_square_survival(300, 400.0), 9.678621994933555e-05, 1e-11);
  EXPECT_DOUBLE_EQ(chi_square_survival(3, 0.0), 1.0);
}

Eigen::Vector3d perturb(const Eigen::Vector3d& dir, double sigma_rad, std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, sigma_rad);
  const Eigen::Vector3d a = dir.unitOrthogonal();
  const Eigen::Vector3d b = dir.cross(a);
  return (dir + n(rng) * a + n(rng) * b).normalized();
}

// `count` stars over the field, measured with `noise_rad` per axis, each claiming `sigma_rad`.
std::vector<StarPair> frame(int count, double noise_rad, double sigma_rad, std::mt19937& rng) {
  const Eigen::Matrix3d r = calib::r_base_from_ned({270.0 * kDeg, 0.3 * kDeg, -0.2 * kDeg});
  std::uniform_real_distribution<double> ux(-1.15 * kDeg, 1.15 * kDeg);
  std::uniform_real_distribution<double> uy(-0.85 * kDeg, 0.85 * kDeg);
  std::vector<StarPair> pairs;
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector3d b = Eigen::Vector3d(ux(rng), uy(rng), -1.0).normalized();
    pairs.push_back({perturb(b, noise_rad, rng), r.transpose() * b, sigma_rad});
  }
  return pairs;
}

// Refusals of frames whose noise is what the model says, at a false-alarm rate of 1 %: the
// dof (2 n - 3) and the quantile make the rate come out as stated.
TEST(ConsistencyGate, FalseAlarmRateIsAsStated) {
  std::mt19937 rng(13);
  constexpr int kTrials = 4000;
  int refused = 0;
  for (int t = 0; t < kTrials; ++t) {
    const auto pairs = frame(8, 1.0 * kArcsec, 1.0 * kArcsec, rng);
    const auto fit = estimate_attitude(pairs);
    ASSERT_TRUE(fit.ok());
    const auto gate = test_consistency(pairs, fit->r_base_from_ned, 0.0, 0.01);
    ASSERT_TRUE(gate.ok());
    EXPECT_EQ(gate->dof, 13);
    refused += !gate->consistent();
  }
  // Binomial(4000, 0.01): mean 40, sd 6.3; +-4 sd.
  EXPECT_GT(refused, 15);
  EXPECT_LT(refused, 65);
}

TEST(ConsistencyGate, RefusesResidualsFarAboveTheModelAndSaysBy) {
  std::mt19937 rng(5);
  // 54" of scatter against 1.2" claimed: false9's wrong identification.
  const auto pairs = frame(9, 54.0 / std::numbers::sqrt2 * kArcsec, 1.2 * kArcsec, rng);
  const auto fit = estimate_attitude(pairs);
  ASSERT_TRUE(fit.ok());
  const auto gate = test_consistency(pairs, fit->r_base_from_ned, 0.0);
  ASSERT_TRUE(gate.ok());
  EXPECT_FALSE(gate->consistent());
  EXPECT_GT(gate->residual_rms_rad, 30.0 * kArcsec);
  EXPECT_NEAR(gate->expected_rms_rad / kArcsec, 1.2 * std::sqrt(15.0 / 9.0), 1e-9);
}

// The model's own scale (a calibration's residuals) widens what passes: 3" of noise on stars
// claiming 1" passes with a 3" model term, fails without it.
TEST(ConsistencyGate, ModelSigmaAddsInQuadrature) {
  std::mt19937 rng(21);
  const auto pairs = frame(20, 3.0 * kArcsec, 1.0 * kArcsec, rng);
  const auto fit = estimate_attitude(pairs);
  ASSERT_TRUE(fit.ok());
  EXPECT_FALSE(test_consistency(pairs, fit->r_base_from_ned, 0.0)->consistent());
  EXPECT_TRUE(test_consistency(pairs, fit->r_base_from_ned, 3.0 * kArcsec)->consistent());
}

TEST(ConsistencyGate, RefusesBadInput) {
  std::mt19937 rng(2);
  auto pairs = frame(5, kArcsec, kArcsec, rng);
  const Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  EXPECT_EQ(test_consistency(std::span(pairs).first(1), r, 0.0).error(),
            AttitudeError::kTooFewStars);
  EXPECT_EQ(test_consistency(pairs, r, -1.0).error(), AttitudeError::kNonFiniteInput);
  pairs[2].sigma_rad = 0.0;
  EXPECT_EQ(test_consistency(pairs, r, 0.0).error(), AttitudeError::kNonFiniteInput);
}

}  // namespace
}  // namespace zenith::firmware
