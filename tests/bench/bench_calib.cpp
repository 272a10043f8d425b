// Calibration solve times: the 6- and 14-parameter models with 20, 200 and 2000 stars (one
// frame of 20; 200 and 2000 as multi-frame sets). Target: 14 parameters, 200 stars <= 50 us.
#include <benchmark/benchmark.h>

#include <memory>
#include <random>
#include <vector>

#include "calib/calibration.h"
#include "calib/calibration_params.h"
#include "tests/calib/synthetic_sky.h"

namespace zenith::calib {
namespace {

struct BenchSetup {
  std::vector<StarObservation> stars;
  std::vector<FrameObservation> frames;
};

BenchSetup make_setup(int star_count) {
  std::mt19937_64 rng(42);
  const testing::TruthCamera camera = testing::random_truth_camera(rng);
  BenchSetup setup;
  const int per_frame = 20;
  const int frame_count = (star_count + per_frame - 1) / per_frame;
  setup.frames.resize(static_cast<std::size_t>(frame_count));
  for (int f = 0; f < frame_count; ++f) {
    const auto stars = testing::make_stars(camera, per_frame, static_cast<std::uint32_t>(f),
                                           Eigen::Matrix3d::Identity(), 0.05, rng);
    setup.stars.insert(setup.stars.end(), stars.begin(), stars.end());
  }
  setup.stars.resize(static_cast<std::size_t>(star_count));
  return setup;
}

void solve(benchmark::State& state, CalibrationModel model) {
  const BenchSetup setup = make_setup(static_cast<int>(state.range(0)));
  auto workspace = std::make_unique<CalibrationWorkspace>();
  auto solution = std::make_unique<CalibrationSolution>();
  SolveOptions options;
  options.model = model;
  for (auto _ : state) {
    const auto status =
        solve_calibration(setup.stars, setup.frames, options, *workspace, *solution);
    benchmark::DoNotOptimize(status.ok());
    benchmark::DoNotOptimize(solution->params.a);
  }
  state.counters["stars"] = static_cast<double>(setup.stars.size());
  state.counters["passes"] = 1.0 + solution->quality.rejection_passes;
  if (model == CalibrationModel::kFourteenParameter && setup.stars.size() == 200) {
    state.counters["target_us"] = 50.0;  // read by tools/bench.sh
  }
}

void BM_CalibSolveSixParameter(benchmark::State& state) {
  solve(state, CalibrationModel::kSixParameter);
}
void BM_CalibSolveFourteenParameter(benchmark::State& state) {
  solve(state, CalibrationModel::kFourteenParameter);
}
BENCHMARK(BM_CalibSolveSixParameter)->Arg(20)->Arg(200)->Arg(2000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CalibSolveFourteenParameter)
    ->Arg(20)
    ->Arg(200)
    ->Arg(2000)
    ->Unit(benchmark::kMicrosecond);

void BM_CalibApplyToCentroid(benchmark::State& state) {
  CalibrationParams params;
  params.model.model = CalibrationModel::kFourteenParameter;
  params.model.a = 1e-3, params.model.k17 = 2e-9, params.model.k27 = 2e-9;
  Eigen::Vector2d m(100.0, -50.0);
  for (auto _ : state) {
    benchmark::DoNotOptimize(params.base_from_measured(m));
    m.x() += 1e-3;
  }
}
BENCHMARK(BM_CalibApplyToCentroid);

}  // namespace
}  // namespace zenith::calib
