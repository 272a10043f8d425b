// Lost-in-space identification on the real catalog and the default pattern database: frames of
// the identification test sky (real catalog positions through a truth camera with random roll,
// +-1% focal length, radial distortion, principal-point offset, centroid noise, missing and
// spurious stars) at uniformly random pointings and at the galactic poles (fewest stars), must
// be identified with no false identification; random star sets that are no sky must be refused;
// bad optics, a mismatched database and a passed deadline give their errors.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "catalog/lost_in_space/lost_in_space.h"
#include "tests/catalog/catalog_test_support.h"
#include "tests/catalog/identification_sky.h"
#include "tests/support/heap_counter.h"

namespace zenith::catalog {
namespace {

using testing::kDeg;

// An accepted solution that maps the sky into the frame further than this from the truth
// camera (anywhere in the frame) is a false identification (as in identification_frames_test).
constexpr double kFalseMappingPx = 3.0;

// The pattern database the build made (ZENITH_PATTERN_FILE overrides), held for the binary.
const std::vector<std::byte>& default_database_image() {
  static const std::vector<std::byte> image = [] {
    const char* env = std::getenv("ZENITH_PATTERN_FILE");
    return test::read_file(env != nullptr ? env : ZENITH_DEFAULT_PATTERNS);
  }();
  return image;
}

// Frames per Monte Carlo run: ZENITH_LIS_FRAMES, else `fallback`.
int frame_count(int fallback) {
  const char* env = std::getenv("ZENITH_LIS_FRAMES");
  return env != nullptr ? std::max(1, std::atoi(env)) : fallback;
}

// The catalog sky turned so that the stars around `target_icrs` appear around whatever centre
// the frame generator asks for: frames of a chosen region at random roll. `q_sim_from_icrs`
// receives the rotation of the last query.
testing::ConeSource pointed_sky(const CatalogView& view, const Eigen::Vector3d& target_icrs,
                                Eigen::Matrix3d& q_sim_from_icrs) {
  return [&view, target_icrs, &q_sim_from_icrs](const Eigen::Vector3d& centre, double radius_rad) {
    q_sim_from_icrs = Eigen::Quaterniond::FromTwoVectors(target_icrs, centre).toRotationMatrix();
    std::vector<CatalogCandidate> stars =
        testing::catalog_star_field(view)(target_icrs, radius_rad);
    for (CatalogCandidate& s : stars) s.dir_cat = q_sim_from_icrs * s.dir_cat;
    return stars;
  };
}

// The sky without the stars fainter than `vmag_limit` (a shorter exposure, a brighter sky).
testing::ConeSource fainter_stars_undetected(testing::ConeSource sky, double vmag_limit) {
  return [sky = std::move(sky), vmag_limit](const Eigen::Vector3d& centre, double radius_rad) {
    std::vector<CatalogCandidate> stars = sky(centre, radius_rad);
    std::erase_if(
        stars, [&](const CatalogCandidate& s) { return static_cast<double>(s.vmag) > vmag_limit; });
    return stars;
  };
}

bool steady_clock_passed(const void* context) {
  return std::chrono::steady_clock::now() >
         *static_cast<const std::chrono::steady_clock::time_point*>(context);
}

struct LisStats {
  int frames = 0;
  int identified = 0;
  int false_identifications = 0;
  int refused = 0;
  std::size_t detections = 0;
  std::vector<double> solve_ms;
  std::size_t hypotheses = 0;
  std::size_t patterns = 0;
  double worst_log10_pfalse = -1e300;

  double percentile_ms(double q) const {
    if (solve_ms.empty()) return 0.0;
    std::vector<double> t = solve_ms;
    std::sort(t.begin(), t.end());
    return t[std::min(t.size() - 1, static_cast<std::size_t>(q * static_cast<double>(t.size())))];
  }
};

class LostInSpace : public ::testing::Test {
 protected:
  void SetUp() override {
    auto db = PatternDatabaseView::open(default_database_image());
    ASSERT_TRUE(db.ok()) << to_string(db.error());
    database = *db;
    solver = std::make_unique<LostInSpaceSolver>(catalog, database, config);
  }

  // `frames` frames at random pointings (target = nullptr) or around `target` (within
  // `scatter_rad`), from the real catalog.
  LisStats run(int frames, std::uint64_t seed, const Eigen::Vector3d* target, double scatter_rad,
               const char* label, double detection_vmag_limit = 99.0);

  const CatalogView catalog = test::default_catalog();
  PatternDatabaseView database;
  const LostInSpaceConfig config{};
  const IdentificationCamera camera{};
  std::unique_ptr<LostInSpaceSolver> solver;
  const std::unique_ptr<LostInSpaceResult> out = std::make_unique<LostInSpaceResult>();
};

testing::FrameSpec lost_in_space_spec() {
  testing::FrameSpec spec;
  spec.mounting_error_max_rad = 0.0;  // no prior: the pointing itself is random
  spec.focal_error_max = 0.01;
  return spec;
}

LisStats LostInSpace::run(int frames, std::uint64_t seed, const Eigen::Vector3d* target,
                          double scatter_rad, const char* label, double detection_vmag_limit) {
  std::mt19937_64 rng(seed);
  LisStats stats;
  const testing::FrameSpec spec = lost_in_space_spec();
  const IdentifierConfig sky_config;
  Eigen::Matrix3d q_sim_from_icrs = Eigen::Matrix3d::Identity();
  for (int f = 0; f < frames; ++f) {
    testing::ConeSource sky = testing::catalog_star_field(catalog);
    if (target != nullptr) {
      const double offset = scatter_rad * std::sqrt(std::uniform_real_distribution<>(0, 1)(rng));
      const Eigen::Vector3d pointing =
          Eigen::AngleAxisd(offset, testing::random_perpendicular(*target, rng)) * *target;
      sky = pointed_sky(catalog, pointing, q_sim_from_icrs);
    }
    sky = fainter_stars_undetected(sky, detection_vmag_limit);
    const testing::SyntheticFrame frame = testing::make_frame(sky, spec, camera, sky_config, rng);
    ++stats.frames;
    stats.detections += frame.detections.size();
    const auto start = std::chrono::steady_clock::now();
    const auto deadline_at = start + std::chrono::seconds(5);
    const SolveDeadline deadline{steady_clock_passed, &deadline_at};
    const auto status = solver->solve(frame.detections, camera, deadline, *out);
    stats.solve_ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
            .count());
    if (!status) {
      ++stats.refused;
      std::printf(
          "%s frame %d refused: %s; %zu detections (%zu real), %zu patterns, %zu hypotheses\n",
          label, f, std::string(to_string(status.error())).c_str(), frame.detections.size(),
          frame.real_stars, out->patterns_tried, out->hypotheses_tested);
      continue;
    }
    Identification as_sim;
    as_sim.r_cam_from_cat = target != nullptr ? out->r_cam_from_icrs * q_sim_from_icrs.transpose()
                                              : out->r_cam_from_icrs;
    as_sim.focal_scale = out->focal_scale;
    const double error_px = testing::mapping_error_px(as_sim, frame, camera);
    if (error_px > kFalseMappingPx) {
      ++stats.false_identifications;
      std::printf(
          "%s frame %d: FALSE identification, %.1f px off, log10 pfalse %.1f, %zu matches\n", label,
          f, error_px, out->log10_false_match_probability, out->match_count());
      continue;
    }
    ++stats.identified;
    stats.hypotheses += out->hypotheses_tested;
    stats.patterns += out->patterns_tried;
    stats.worst_log10_pfalse =
        std::max(stats.worst_log10_pfalse, out->log10_false_match_probability);
  }
  std::printf(
      "%s: %d frames, %d identified, %d false, %d refused; %.1f detections per frame; "
      "%.1f patterns and %.2f hypotheses per identified frame; worst log10 pfalse %.1f; "
      "solve median %.2f ms, p99 %.2f ms, max %.2f ms\n",
      label, stats.frames, stats.identified, stats.false_identifications, stats.refused,
      static_cast<double>(stats.detections) / stats.frames,
      static_cast<double>(stats.patterns) / std::max(stats.identified, 1),
      static_cast<double>(stats.hypotheses) / std::max(stats.identified, 1),
      stats.worst_log10_pfalse, stats.percentile_ms(0.5), stats.percentile_ms(0.99),
      stats.percentile_ms(1.0));
  return stats;
}

TEST_F(LostInSpace, IdentifiesRandomPointings) {
  const LisStats stats = run(frame_count(200), 91, nullptr, 0.0, "random pointings");
  EXPECT_EQ(stats.false_identifications, 0);
  EXPECT_GE(stats.identified, (stats.frames * 98 + 99) / 100);
}

TEST_F(LostInSpace, IdentifiesTheGalacticPoles) {
  // Galactic poles (ICRS): the sparsest sky, within 3 deg of each.
  const Eigen::Vector3d north = test::unit_from_ra_dec(192.85948 * kDeg, 27.12825 * kDeg);
  const Eigen::Vector3d south = -north;
  const int frames = frame_count(100) / 2;
  const LisStats n = run(frames, 92, &north, 3.0 * kDeg, "north galactic pole");
  const LisStats s = run(frames, 93, &south, 3.0 * kDeg, "south galactic pole");
  EXPECT_EQ(n.false_identifications + s.false_identifications, 0);
  EXPECT_GE(n.identified + s.identified, (2 * frames * 95 + 99) / 100);
}

// The fewest identified frames of `frames` that a solver identifying the fraction `rate` of
// such frames reaches with probability >= 99.9 %: the largest k with
// P(Binomial(frames, rate) < k) <= 1e-3. Fewer is a regression, not bad luck.
int binomial_floor(int frames, double rate) {
  double below = 0.0;  // P(X < k)
  for (int k = 0; k < frames; ++k) {
    const double p_k =
        std::exp(std::lgamma(frames + 1.0) - std::lgamma(k + 1.0) - std::lgamma(frames - k + 1.0) +
                 k * std::log(rate) + (frames - k) * std::log1p(-rate));
    if (below + p_k > 1e-3) return k;
    below += p_k;
  }
  return frames;
}

TEST_F(LostInSpace, IdentifiesWithFewerDetectedStars) {
  // Stars detected to V 10 and V 9.5 only: the patterns' faintest stars are missing.
  const Eigen::Vector3d north = test::unit_from_ra_dec(192.85948 * kDeg, 27.12825 * kDeg);
  const int frames = frame_count(100) / 2;
  const LisStats random10 = run(frames, 97, nullptr, 0.0, "random pointings, V <= 10", 10.0);
  const LisStats pole10 = run(frames, 98, &north, 3.0 * kDeg, "north galactic pole, V <= 10", 10.0);
  const LisStats random95 = run(frames, 99, nullptr, 0.0, "random pointings, V <= 9.5", 9.5);
  EXPECT_EQ(random10.false_identifications, 0);
  EXPECT_EQ(pole10.false_identifications, 0);
  EXPECT_EQ(random95.false_identifications, 0);
  EXPECT_GE(random10.identified, (frames * 95 + 99) / 100);
  // The rates measured on 500 frames each (catalog/lost_in_space/README.md): north pole to
  // V 10 490/500, random pointings to V 9.5 485/500. The floors (binomial_floor) are 45 and 44
  // of the default 50 frames: a solver down to 80 % fails them with probability 0.95 and 0.90
  // (to 90 %: 0.38 and 0.23). With ZENITH_LIS_FRAMES=1000 (500 frames each) they are 479 and
  // 472, which a drop to 90 % fails with probability > 0.999.
  const int pole10_floor = binomial_floor(frames, 490.0 / 500.0);
  const int random95_floor = binomial_floor(frames, 485.0 / 500.0);
  std::printf("floors: north pole to V 10 %d of %d, random to V 9.5 %d of %d\n", pole10_floor,
              frames, random95_floor, frames);
  EXPECT_GE(pole10.identified, pole10_floor);
  EXPECT_GE(random95.identified, random95_floor);
}

TEST_F(LostInSpace, RefusesSkiesThatAreNotTheCatalog) {
  // Frames of a uniform random star field with the sky's magnitude distribution (right density,
  // wrong stars), and frames of detections scattered uniformly with random brightness.
  std::mt19937_64 rng(94);
  const int frames = frame_count(10) / 2;  // each refusal searches every pattern
  const testing::FrameSpec spec = lost_in_space_spec();
  int accepted = 0;
  std::size_t hypotheses = 0;
  std::vector<double> solve_ms;
  for (int f = 0; f < 2 * frames; ++f) {
    std::vector<Detection> detections;
    if (f < frames) {
      detections = testing::make_frame(testing::uniform_star_field(rng()), spec, camera,
                                       IdentifierConfig{}, rng)
                       .detections;
    } else {
      std::uniform_real_distribution<double> u(0.0, 1.0);
      const int n = 20 + static_cast<int>(60 * u(rng));
      for (int i = 0; i < n; ++i) {
        detections.push_back({(u(rng) - 0.5) * (camera.width_px - 1),
                              (u(rng) - 0.5) * (camera.height_px - 1), u(rng)});
      }
    }
    const auto start = std::chrono::steady_clock::now();
    const auto status = solver->solve(detections, camera, SolveDeadline{}, *out);
    solve_ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
            .count());
    hypotheses += out->hypotheses_tested;
    if (status) {
      ++accepted;
      continue;
    }
    EXPECT_EQ(status.error(), LostInSpaceError::kInsufficientEvidence);
  }
  std::sort(solve_ms.begin(), solve_ms.end());
  std::printf(
      "not the sky: %d frames, %d accepted, %.1f hypotheses verified per frame; refusal median "
      "%.1f ms, max %.1f ms\n",
      2 * frames, accepted, static_cast<double>(hypotheses) / (2 * frames),
      solve_ms[solve_ms.size() / 2], solve_ms.back());
  EXPECT_EQ(accepted, 0);
}

TEST_F(LostInSpace, ReportsBadInputMismatchFewStarsAndDeadline) {
  std::mt19937_64 rng(95);
  const testing::SyntheticFrame frame = testing::make_frame(
      testing::catalog_star_field(catalog), lost_in_space_spec(), camera, IdentifierConfig{}, rng);
  ASSERT_TRUE(solver->solve(frame.detections, camera, SolveDeadline{}, *out).ok());
  EXPECT_GE(out->match_count(), config.min_matches);
  EXPECT_LE(out->log10_false_match_probability, -6.0);

  IdentificationCamera bad_camera = camera;
  bad_camera.focal_x_px = 0.0;
  EXPECT_EQ(solver->solve(frame.detections, bad_camera, SolveDeadline{}, *out).error(),
            LostInSpaceError::kBadInput);
  LostInSpaceConfig bad_config;
  bad_config.pattern_detections = kMaxLostInSpacePatternDetections + 1;
  EXPECT_FALSE(bad_config.valid());
  EXPECT_EQ(LostInSpaceSolver(catalog, database, bad_config)
                .solve(frame.detections, camera, SolveDeadline{}, *out)
                .error(),
            LostInSpaceError::kBadInput);

  const PatternDatabaseView empty;
  EXPECT_EQ(LostInSpaceSolver(catalog, empty).solve(frame.detections, camera, {}, *out).error(),
            LostInSpaceError::kDatabaseMismatch);
  const CatalogView other_catalog;
  EXPECT_EQ(
      LostInSpaceSolver(other_catalog, database).solve(frame.detections, camera, {}, *out).error(),
      LostInSpaceError::kDatabaseMismatch);

  const std::vector<Detection> few(frame.detections.begin(), frame.detections.begin() + 5);
  EXPECT_EQ(solver->solve(few, camera, SolveDeadline{}, *out).error(),
            LostInSpaceError::kTooFewDetections);

  const auto passed = std::chrono::steady_clock::now() - std::chrono::seconds(1);
  EXPECT_EQ(solver->solve(frame.detections, camera, {steady_clock_passed, &passed}, *out).error(),
            LostInSpaceError::kDeadline);
}

// A solve allocates nothing, counted in every build type (tests/support/heap_counter.h;
// Eigen's own check is compiled out by NDEBUG).
TEST_F(LostInSpace, SolvesWithoutHeapAllocation) {
  std::mt19937_64 rng(96);
  const testing::SyntheticFrame frame = testing::make_frame(
      testing::catalog_star_field(catalog), lost_in_space_spec(), camera, IdentifierConfig{}, rng);
  ASSERT_TRUE(test_heap::counts_allocations());
  const std::size_t before = test_heap::allocation_count();
  const bool identified = solver->solve(frame.detections, camera, SolveDeadline{}, *out).ok();
  EXPECT_EQ(test_heap::allocation_count() - before, 0u);
  EXPECT_TRUE(identified);
}

}  // namespace
}  // namespace zenith::catalog
