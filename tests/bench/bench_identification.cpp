// Star identification benchmarks: a prior search (target <= 2 ms) and a tracking frame
// (target <= 0.5 ms) on zenith-like frames (uniform random field of 15 stars/deg^2 to V 10.5,
// 2 deg mounting error, +-2% focal length, 10% missing and 3 spurious stars), cycling through
// 64 frames; and the refusal of a cloudy frame (the whole hypothesis search runs).
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <memory>
#include <random>
#include <vector>

#include "catalog/identification/star_identifier.h"
#include "tests/catalog/identification_sky.h"

namespace zenith::catalog {
namespace {

constexpr int kFrames = 64;

std::vector<testing::SyntheticFrame> make_frames(const testing::FrameSpec& spec,
                                                 std::uint64_t seed) {
  const testing::ConeSource sky = testing::uniform_star_field(seed);
  std::mt19937_64 rng(seed + 1);
  std::vector<testing::SyntheticFrame> frames;
  for (int f = 0; f < kFrames; ++f) {
    frames.push_back(
        testing::make_frame(sky, spec, IdentificationCamera{}, IdentifierConfig{}, rng));
  }
  return frames;
}

// The solver with its workspace, allocated once as the firmware holds it.
struct Solver {
  bool identify(const testing::SyntheticFrame& frame) {
    return identifier->identify(frame.candidates, frame.detections, camera, frame.prior, *out).ok();
  }
  bool track(const testing::SyntheticFrame& frame, const TrackingPrediction& prediction) {
    return identifier->track(frame.candidates, frame.detections, camera, prediction, *out).ok();
  }

  const IdentificationCamera camera{};
  const std::unique_ptr<StarIdentifier> identifier = std::make_unique<StarIdentifier>();
  const std::unique_ptr<Identification> out = std::make_unique<Identification>();
};

void BM_IdentifyWithPrior(benchmark::State& state) {
  const std::vector<testing::SyntheticFrame> frames = make_frames(testing::FrameSpec{}, 101);
  Solver solver;
  std::size_t f = 0, failures = 0;
  for (auto _ : state) {
    failures += solver.identify(frames[f++ % frames.size()]) ? 0 : 1;
    benchmark::DoNotOptimize(solver.out->r_cam_from_cat);
  }
  state.counters["failures"] = static_cast<double>(failures);
  state.counters["target_us"] = 2000.0;  // read by tools/bench.sh
}
BENCHMARK(BM_IdentifyWithPrior)->Unit(benchmark::kMicrosecond);

void BM_TrackFrame(benchmark::State& state) {
  const std::vector<testing::SyntheticFrame> frames = make_frames(testing::FrameSpec{}, 201);
  Solver solver;
  // Predictions: each frame's prior-search attitude, moved by 50" (motion between frames).
  std::vector<TrackingPrediction> predictions;
  std::mt19937_64 rng(202);
  for (const testing::SyntheticFrame& frame : frames) {
    TrackingPrediction p;
    if (solver.identify(frame)) {
      p.r_cam_from_cat = solver.out->r_cam_from_cat;
      p.focal_scale = solver.out->focal_scale;
    }
    p.r_cam_from_cat =
        Eigen::AngleAxisd(50.0 * testing::kArcsec, testing::random_unit(rng)).toRotationMatrix() *
        p.r_cam_from_cat;
    predictions.push_back(p);
  }
  std::size_t f = 0, failures = 0;
  for (auto _ : state) {
    const std::size_t k = f++ % frames.size();
    failures += solver.track(frames[k], predictions[k]) ? 0 : 1;
    benchmark::DoNotOptimize(solver.out->r_cam_from_cat);
  }
  state.counters["failures"] = static_cast<double>(failures);
  state.counters["target_us"] = 500.0;  // read by tools/bench.sh
}
BENCHMARK(BM_TrackFrame)->Unit(benchmark::kMicrosecond);

void BM_RefuseCloudyFrame(benchmark::State& state) {
  testing::FrameSpec spec;
  spec.max_real_stars = 5;
  const std::vector<testing::SyntheticFrame> frames = make_frames(spec, 301);
  Solver solver;
  std::size_t f = 0, accepted = 0;
  for (auto _ : state) accepted += solver.identify(frames[f++ % frames.size()]) ? 1 : 0;
  state.counters["accepted"] = static_cast<double>(accepted);
}
BENCHMARK(BM_RefuseCloudyFrame)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace zenith::catalog
