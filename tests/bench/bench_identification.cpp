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

void BM_IdentifyWithPrior(benchmark::State& state) {
  const std::vector<testing::SyntheticFrame> frames = make_frames(testing::FrameSpec{}, 101);
  const auto identifier = std::make_unique<StarIdentifier>();
  const auto out = std::make_unique<Identification>();
  const IdentificationCamera camera;
  std::size_t f = 0, failures = 0;
  for (auto _ : state) {
    const testing::SyntheticFrame& frame = frames[f++ % frames.size()];
    failures +=
        !identifier->identify(frame.candidates, frame.detections, camera, frame.prior, *out).ok();
    benchmark::DoNotOptimize(out->r_cam_from_cat);
  }
  state.counters["failures"] = static_cast<double>(failures);
}
BENCHMARK(BM_IdentifyWithPrior)->Unit(benchmark::kMicrosecond);

void BM_TrackFrame(benchmark::State& state) {
  const std::vector<testing::SyntheticFrame> frames = make_frames(testing::FrameSpec{}, 201);
  const auto identifier = std::make_unique<StarIdentifier>();
  const auto out = std::make_unique<Identification>();
  const IdentificationCamera camera;
  // Predictions: each frame's prior-search attitude, moved by 50" (motion between frames).
  std::vector<TrackingPrediction> predictions;
  std::mt19937_64 rng(202);
  for (const testing::SyntheticFrame& frame : frames) {
    TrackingPrediction p;
    if (identifier->identify(frame.candidates, frame.detections, camera, frame.prior, *out).ok()) {
      p.r_cam_from_cat = out->r_cam_from_cat;
      p.focal_scale = out->focal_scale;
    }
    p.r_cam_from_cat =
        Eigen::AngleAxisd(50.0 * testing::kArcsec, testing::random_unit(rng)).toRotationMatrix() *
        p.r_cam_from_cat;
    predictions.push_back(p);
  }
  std::size_t f = 0, failures = 0;
  for (auto _ : state) {
    const std::size_t k = f++ % frames.size();
    failures +=
        !identifier->track(frames[k].candidates, frames[k].detections, camera, predictions[k], *out)
             .ok();
    benchmark::DoNotOptimize(out->r_cam_from_cat);
  }
  state.counters["failures"] = static_cast<double>(failures);
}
BENCHMARK(BM_TrackFrame)->Unit(benchmark::kMicrosecond);

void BM_RefuseCloudyFrame(benchmark::State& state) {
  testing::FrameSpec spec;
  spec.max_real_stars = 5;
  const std::vector<testing::SyntheticFrame> frames = make_frames(spec, 301);
  const auto identifier = std::make_unique<StarIdentifier>();
  const auto out = std::make_unique<Identification>();
  const IdentificationCamera camera;
  std::size_t f = 0, accepted = 0;
  for (auto _ : state) {
    const testing::SyntheticFrame& frame = frames[f++ % frames.size()];
    accepted +=
        identifier->identify(frame.candidates, frame.detections, camera, frame.prior, *out).ok();
  }
  state.counters["accepted"] = static_cast<double>(accepted);
}
BENCHMARK(BM_RefuseCloudyFrame)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace zenith::catalog
