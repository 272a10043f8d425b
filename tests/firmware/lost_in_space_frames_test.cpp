// Lost-in-space acceptance on simulated frames (tests/firmware/lost_in_space_sky.h): the
// harness's own truth checked with the prior identifier, then the solver (no prior) on frames
// at uniformly random pointings and around the galactic poles, and refusal of clouded frames.
//
// Sample sizes. The acceptance is >= 99% identified and 0 false on 1,000 frames, with
// the time per solve; that run is the benchmark (tests/bench/bench_lost_in_space.cpp, the same
// generator). Here 200 frames keep the test to about a minute: >= 99% of them (at most 2
// refused) and none false. The frames are fixed (seeded), so the test is deterministic; 0 false
// in 200 bounds the false rate at 1.5% (95% confidence, 3/N) only, which is why the benchmark's
// 1,000 frames are reported too.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "catalog/identification/star_identifier.h"
#include "tests/firmware/lost_in_space_eval.h"
#include "tests/firmware/lost_in_space_sky.h"

namespace zenith::firmware::lis_test {
namespace {

std::vector<std::byte> read_file(const char* path) {
  std::FILE* f = std::fopen(path, "rb");
  std::vector<std::byte> bytes;
  if (f == nullptr) return bytes;
  std::byte buffer[65536];
  std::size_t n = 0;
  while ((n = std::fread(buffer, 1, sizeof buffer, f)) > 0)
    bytes.insert(bytes.end(), buffer, buffer + n);
  std::fclose(f);
  return bytes;
}

class LostInSpaceFrames : public ::testing::Test {
 protected:
  void SetUp() override {
    catalog_image_ = read_file(ZENITH_CATALOG_FILE);
    const auto opened = catalog::CatalogView::open(catalog_image_);
    ASSERT_TRUE(opened.ok()) << catalog::to_string(opened.error());
    catalog_ = *opened;
    generator_ = std::make_unique<SkyGenerator>(catalog_);
  }

  std::vector<std::byte> catalog_image_;
  catalog::CatalogView catalog_;
  std::unique_ptr<SkyGenerator> generator_;
  std::unique_ptr<CentroidWorkspace> workspace_ = std::make_unique<CentroidWorkspace>();
  std::unique_ptr<CentroidResult> centroids_ = std::make_unique<CentroidResult>();
};

// The harness's truth is what a solver must find: identified around the true boresight with
// the prior identifier on ICRS catalog places, every match is the rendered star and the fitted
// attitude is the truth attitude to within the centroid and uncalibrated-optics error.
TEST_F(LostInSpaceFrames, TruthAgreesWithThePriorIdentifier) {
  const catalog::IdentificationCamera camera = nominal_camera();
  auto identifier = std::make_unique<catalog::StarIdentifier>();
  auto out = std::make_unique<catalog::Identification>();
  std::vector<catalog::CatalogStar> cone(catalog::kMaxCandidates);
  std::vector<catalog::CatalogCandidate> candidates;
  std::vector<catalog::Detection> detections;
  std::vector<std::size_t> centroid_index;
  auto frame = std::make_unique<Frame>();
  constexpr int kFrames = 20;
  for (int f = 0; f < kFrames; ++f) {
    const char* error = "";
    ASSERT_TRUE(generator_->make(7, f, Pointing::kUniform, *frame, &error)) << error;
    const FrameTruth& t = frame->truth;
    ASSERT_TRUE(find_centroids(frame->view, {}, *workspace_, *centroids_).ok());
    detections_of(*centroids_, detections, centroid_index);
    catalog::IdentificationPrior prior;
    prior.boresight_cat = t.boresight_icrs();
    prior.radius_rad = 0.5 * kDeg;
    const auto found = catalog_.cone_search(
        prior.boresight_cat,
        catalog::StarIdentifier::candidate_cone_radius_rad(camera, prior, identifier->config()),
        cone);
    ASSERT_TRUE(found.ok());
    candidates.clear();
    for (std::size_t i = 0; i < found->count; ++i) {
      candidates.push_back(
          {cone[i].id, catalog::dir_icrs(cone[i]), static_cast<float>(cone[i].vmag)});
    }
    const auto identified = identifier->identify(candidates, detections, camera, prior, *out);
    std::printf("frame %d: b %+6.1f deg, %zu stars rendered, %zu detections (%zu real)", f,
                t.galactic_latitude_deg, t.stars.size(), detections.size(),
                real_detections(t, detections));
    if (!identified.ok()) {
      std::printf(": not identified (%s)\n",
                  std::string(catalog::to_string(identified.error())).c_str());
      continue;
    }
    std::size_t wrong = 0;
    for (const catalog::StarMatch& m : out->matches) {
      if (!match_is_correct(t, detections[m.detection], m.catalog_id)) ++wrong;
    }
    const double error_arcsec =
        rotation_angle_rad(out->r_cam_from_cat, t.r_cam_from_icrs) / kArcsec;
    const double boresight_arcsec =
        boresight_error_rad(out->r_cam_from_cat, t.r_cam_from_icrs) / kArcsec;
    std::printf(
        ": %zu matches, %zu wrong, attitude error %.1f\" (boresight %.1f\"), focal %.4f "
        "(truth %.4f)\n",
        out->matches.size(), wrong, error_arcsec, boresight_arcsec, out->focal_scale,
        t.focal_scale);
    EXPECT_EQ(wrong, 0u) << "frame " << f;
    EXPECT_LT(boresight_arcsec, 5.0) << "frame " << f;
    // The whole rotation (printed) is not checked: its roll about the boresight comes from the
    // identifier's own fit, which has no distortion or principal point (the truth has up to
    // 0.5 px and 3 px of them) and reached 69" on a 21-star frame. The harness check is that
    // every match is right and the boresight agrees.
  }
}

class LostInSpaceSolverFrames : public LostInSpaceFrames {
 protected:
  void SetUp() override {
    LostInSpaceFrames::SetUp();
#ifndef ZENITH_PATTERN_FILE
    GTEST_SKIP() << "no default pattern database in this build (target zenith_patterns_default)";
#else
    database_image_ = read_file(ZENITH_PATTERN_FILE);
    const auto opened = catalog::PatternDatabaseView::open(database_image_);
    ASSERT_TRUE(opened.ok()) << ZENITH_PATTERN_FILE << ": " << catalog::to_string(opened.error());
    database_ = *opened;
    evaluator_ = std::make_unique<FrameEvaluator>(catalog_, database_);
#endif
  }

  // Frames [0, count) of `seed` at `pointing`, solved without a deadline (time is the
  // benchmark's business), failures printed.
  Summary run(std::uint64_t seed, int count, Pointing pointing, const char* label,
              SkyGenerator& generator) {
    std::vector<FrameOutcome> outcomes;
    auto frame = std::make_unique<Frame>();
    for (int f = 0; f < count; ++f) {
      const char* error = "";
      if (!generator.make(seed, static_cast<std::uint64_t>(f), pointing, *frame, &error)) {
        ADD_FAILURE() << "frame " << f << ": " << error;
        continue;
      }
      outcomes.push_back(evaluator_->run(*frame, 0.0));
      if (outcomes.back().verdict != Verdict::kIdentified) {
        std::printf("%s %s\n", label, describe_failure(f, outcomes.back()).c_str());
      }
    }
    const Summary s = summarise(outcomes);
    std::printf("%s\n", describe(label, s).c_str());
    return s;
  }

  std::vector<std::byte> database_image_;
  catalog::PatternDatabaseView database_;
  std::unique_ptr<FrameEvaluator> evaluator_;
};

TEST_F(LostInSpaceSolverFrames, IdentifiesFramesAtUniformlyRandomPointings) {
  constexpr int kFrames = 200;
  const Summary s = run(2026, kFrames, Pointing::kUniform, "uniform", *generator_);
  EXPECT_EQ(s.false_ids, 0u);
  EXPECT_GE(s.identified, static_cast<std::size_t>(std::ceil(0.99 * kFrames)));
}

// The fewest stars: |b| > 80 deg, about 10-25 stars to V 10.5 in the field. The issue asks for
// them to be reported separately; never a false identification, and most identified.
TEST_F(LostInSpaceSolverFrames, GalacticPoleFrames) {
  constexpr int kFramesPerPole = 25;
  const Summary north =
      run(2027, kFramesPerPole, Pointing::kNorthGalacticPole, "north galactic pole", *generator_);
  const Summary south =
      run(2027, kFramesPerPole, Pointing::kSouthGalacticPole, "south galactic pole", *generator_);
  EXPECT_EQ(north.false_ids + south.false_ids, 0u);
  EXPECT_GE(north.identified + south.identified,
            static_cast<std::size_t>(std::ceil(0.9 * 2 * kFramesPerPole)));
}

// Clouds: 3 and 7.5 magnitudes of extinction leave a handful of bright stars or none, among
// the hot pixels. The solver must refuse, never guess.
TEST_F(LostInSpaceSolverFrames, RefusesCloudedFrames) {
  for (const double extinction_mag : {3.0, 7.5}) {
    FrameOptions options;
    options.zero_point_e_per_s *= std::pow(10.0, -0.4 * extinction_mag);
    SkyGenerator clouded(catalog_, options);
    char label[64];
    std::snprintf(label, sizeof label, "clouded (%.1f mag)", extinction_mag);
    const Summary s = run(2028, 10, Pointing::kUniform, label, clouded);
    EXPECT_EQ(s.false_ids, 0u) << label;
    if (extinction_mag > 5.0) {
      EXPECT_EQ(s.refused, s.frames) << label;
    }
  }
}

}  // namespace
}  // namespace zenith::firmware::lis_test
