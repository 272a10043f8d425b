// Unit tests of the identification helpers: the sky grid, the pair index, the attitude and
// scale fit, the binomial tail, and the solver's input checks.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <vector>

#include "catalog/identification/attitude_fit.h"
#include "catalog/identification/pair_index.h"
#include "catalog/identification/sky_grid.h"
#include "catalog/identification/star_identifier.h"
#include "tests/catalog/identification_sky.h"

namespace zenith::catalog {
namespace {

using testing::kArcsec;
using testing::kDeg;

std::vector<CatalogCandidate> field(std::uint64_t seed, double radius_rad) {
  return testing::uniform_star_field(seed)(Eigen::Vector3d(0.3, -0.5, 0.8).normalized(),
                                           radius_rad);
}

TEST(IdentificationSkyGrid, NearestAgreesWithBruteForce) {
  const std::vector<CatalogCandidate> stars = field(1, 4.5 * kDeg);
  ASSERT_GT(stars.size(), 500u);
  static SkyGrid grid;
  grid.build(Eigen::Vector3d(0.3, -0.5, 0.8).normalized(), stars);
  std::mt19937_64 rng(2);
  std::normal_distribution<double> jitter(0.0, 0.05 * kDeg);
  int found = 0;
  for (int q = 0; q < 2000; ++q) {
    const Eigen::Vector3d& base = stars[static_cast<std::size_t>(q) % stars.size()].dir_cat;
    const Eigen::Vector3d dir =
        (base + Eigen::Vector3d(jitter(rng), jitter(rng), jitter(rng))).normalized();
    const double tol_rad = 0.03 * kDeg;
    int expected = -1;
    double best = tol_rad;
    for (std::size_t i = 0; i < stars.size(); ++i) {
      const double angle = std::acos(std::min(1.0, stars[i].dir_cat.dot(dir)));
      if (angle <= best) {
        best = angle;
        expected = static_cast<int>(i);
      }
    }
    EXPECT_EQ(grid.nearest(dir, tol_rad), expected) << "query " << q;
    found += expected >= 0 ? 1 : 0;
  }
  EXPECT_GT(found, 100);  // the queries exercise both outcomes
  EXPECT_LT(found, 1900);
}

TEST(IdentificationSkyGrid, CountWithinCountsTheCap) {
  const std::vector<CatalogCandidate> stars = field(3, 4.0 * kDeg);
  static SkyGrid grid;
  const Eigen::Vector3d centre = Eigen::Vector3d(0.3, -0.5, 0.8).normalized();
  grid.build(centre, stars);
  std::size_t expected = 0;
  for (const CatalogCandidate& s : stars) expected += s.dir_cat.dot(centre) >= std::cos(kDeg);
  EXPECT_EQ(grid.count_within(centre, kDeg), expected);
}

TEST(IdentificationPairIndex, RangeHoldsExactlyThePairsOfThatLength) {
  const std::vector<CatalogCandidate> stars = field(4, 3.0 * kDeg);
  std::vector<std::uint16_t> bright;
  for (std::size_t i = 0; i < 200 && i < stars.size(); ++i) {
    bright.push_back(static_cast<std::uint16_t>(i));
  }
  static PairIndex index;
  const double max_chord = 2.0 * std::sin(0.5 * 2.9 * kDeg);
  ASSERT_EQ(index.build(stars, bright, max_chord), bright.size());
  const double lo = 2.0 * std::sin(0.5 * 1.0 * kDeg);
  const double hi = 2.0 * std::sin(0.5 * 1.05 * kDeg);
  std::size_t expected = 0;
  for (std::size_t m = 0; m < bright.size(); ++m) {
    for (std::size_t l = 0; l < m; ++l) {
      const double chord = (stars[bright[m]].dir_cat - stars[bright[l]].dir_cat).norm();
      expected += chord >= lo && chord <= hi;
    }
  }
  std::size_t got = 0;
  for (const PatternPair& p : index.range(lo, hi)) {
    const double chord = static_cast<double>(p.chord);
    EXPECT_NEAR(chord, (stars[p.a].dir_cat - stars[p.b].dir_cat).norm(), 1e-7);
    got += chord >= lo && chord <= hi;
  }
  EXPECT_GT(expected, 10u);
  EXPECT_EQ(got, expected);
}

TEST(IdentificationPairIndex, StopsAtAStarBoundaryWhenFull) {
  // 400 stars within 1 deg: 79,800 pairs, more than the index holds.
  const std::vector<CatalogCandidate> stars =
      testing::uniform_star_field(5, 200.0)(Eigen::Vector3d::UnitZ(), 1.0 * kDeg);
  ASSERT_GT(stars.size(), 400u);
  std::vector<std::uint16_t> all;
  for (std::size_t i = 0; i < 400; ++i) all.push_back(static_cast<std::uint16_t>(i));
  static PairIndex index;
  const std::size_t indexed = index.build(stars, all, 1.0);
  EXPECT_LT(indexed, 400u);
  EXPECT_EQ(index.size(), indexed * (indexed - 1) / 2);
  EXPECT_LE(index.size(), kMaxPatternPairs);
}

TEST(IdentificationFit, RecoversAttitudeAndScaleFromNoiselessStars) {
  const IdentificationCamera camera;
  const Eigen::Matrix3d r_true =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1.0, 2.0, -0.5).normalized()).toRotationMatrix();
  const double scale = 1.015;
  std::vector<CatalogCandidate> stars;
  std::vector<Detection> detections;
  std::vector<StarMatch> matches;
  const double xy[][2] = {{-300, -200}, {310, -250}, {20, 260}, {-150, 90}, {200, 100}};
  for (const auto& p : xy) {
    const Eigen::Vector3d dir_cam =
        Eigen::Vector3d(p[0] / (scale * camera.focal_x_px), p[1] / (scale * camera.focal_y_px), 1)
            .normalized();
    stars.push_back({static_cast<std::uint32_t>(stars.size()), r_true.transpose() * dir_cam, 8.f});
    detections.push_back({p[0], p[1], 1.0});
    const auto k = static_cast<std::uint16_t>(matches.size());
    matches.push_back({k, k, k, 0.0});
  }
  const AttitudeFit fit = fit_attitude_and_scale(matches, detections, stars, camera, 1.0);
  EXPECT_LT(testing::attitude_error_rad(fit.r_cam_from_cat, r_true), 0.01 * kArcsec);
  EXPECT_NEAR(fit.focal_scale, scale, 1e-9);
  EXPECT_LT(fit.residual_rms_px, 1e-6);
}

TEST(IdentificationFit, TwoStarAttitudeMapsBothStars) {
  const Eigen::Vector3d v1 = Eigen::Vector3d(0.01, 0.02, 1.0).normalized();
  const Eigen::Vector3d v2 = Eigen::Vector3d(-0.015, 0.005, 1.0).normalized();
  const Eigen::Matrix3d r_true =
      Eigen::AngleAxisd(2.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Matrix3d r = r_cam_from_cat_two_stars(r_true * v1, r_true * v2, v1, v2);
  EXPECT_LT(testing::attitude_error_rad(r, r_true), 1e-12);
}

TEST(IdentificationFalseMatch, BinomialTailMatchesDirectSum) {
  const double p = 0.01;
  const std::size_t n = 20;
  for (std::size_t k = 0; k <= n; ++k) {
    double direct = 0.0;
    for (std::size_t x = k; x <= n; ++x) {
      direct += std::tgamma(n + 1.0) / (std::tgamma(x + 1.0) * std::tgamma(n - x + 1.0)) *
                std::pow(p, static_cast<double>(x)) * std::pow(1 - p, static_cast<double>(n - x));
    }
    EXPECT_NEAR(log10_binomial_tail(k, n, p), std::log10(direct), 1e-9) << k;
  }
  EXPECT_EQ(log10_binomial_tail(21, 20, p), -std::numeric_limits<double>::infinity());
}

TEST(IdentificationInput, RefusesBadInputAndTooFewStars) {
  static StarIdentifier identifier;
  static Identification out;
  const IdentificationCamera camera;
  const std::vector<CatalogCandidate> stars = field(6, 4.5 * kDeg);
  IdentificationPrior prior;
  prior.boresight_cat = Eigen::Vector3d(0.3, -0.5, 0.8).normalized();
  std::vector<Detection> five(5, Detection{10.0, 20.0, 1.0});
  for (std::size_t i = 0; i < five.size(); ++i) five[i].x_px += 50.0 * static_cast<double>(i);
  auto status = identifier.identify(stars, five, camera, prior, out);
  ASSERT_FALSE(status.ok());
  EXPECT_EQ(status.error(), IdentificationError::kTooFewDetections);

  IdentificationPrior not_unit = prior;
  not_unit.boresight_cat *= 2.0;
  status = identifier.identify(stars, five, camera, not_unit, out);
  ASSERT_FALSE(status.ok());
  EXPECT_EQ(status.error(), IdentificationError::kBadInput);

  IdentificationCamera no_focal;
  no_focal.focal_x_px = 0.0;
  status = identifier.identify(stars, five, no_focal, prior, out);
  ASSERT_FALSE(status.ok());
  EXPECT_EQ(status.error(), IdentificationError::kBadInput);

  std::vector<CatalogCandidate> too_many(kMaxCandidates + 1);
  status = identifier.identify(too_many, five, camera, prior, out);
  ASSERT_FALSE(status.ok());
  EXPECT_EQ(status.error(), IdentificationError::kTooManyCandidates);

  EXPECT_FALSE(to_string(IdentificationError::kInsufficientEvidence).empty());
}

}  // namespace
}  // namespace zenith::catalog
