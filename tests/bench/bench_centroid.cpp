// Benchmarks of centroiding (issue 5 target: a 768 x 576 16-bit frame in <= 1 ms on the host) and,
// for information, of the sky renderer that makes the frames.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "firmware/image/centroid.h"
#include "hal/camera/sim/sky_render.h"

namespace {

using zenith::hal::sim::RenderParams;
using zenith::hal::sim::Scene;

constexpr std::size_t kBenchStars = 200;

RenderParams bench_params(std::uint8_t bits) {
  RenderParams p;
  p.width_px = 768;
  p.height_px = 576;
  p.exposure_s = 1.0;
  p.background_e = 200.0;
  p.background_gradient_col_e_per_px = 0.08;
  p.read_noise_e = 8.0;
  p.gain_e_per_adu = bits == 8 ? 8.0 : 1.0;
  p.bias_adu = bits == 8 ? 10.0 : 100.0;
  p.bit_depth = bits;
  p.hot_pixel_count = 40;
  p.hot_pixel_e = 1500.0;
  return p;
}

// 200 stars, 1.4 px of trail, fluxes log-uniform over 300..60000 e- (SNR about 5..200).
Scene bench_scene(const RenderParams& p) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> col(5.0, p.width_px - 6.0);
  std::uniform_real_distribution<double> row(5.0, p.height_px - 6.0);
  std::uniform_real_distribution<double> log_flux(std::log(300.0), std::log(60000.0));
  Scene scene;
  while (scene.size() < kBenchStars) {
    if (!scene.add({col(rng), row(rng), 1.0, 1.0, std::exp(log_flux(rng))})) break;
  }
  return scene;
}

struct BenchFrame {
  std::vector<float> charge;
  std::vector<std::byte> bytes;
  zenith::hal::FrameView view;
};

BenchFrame make_frame(std::uint8_t bits) {
  const RenderParams p = bench_params(bits);
  BenchFrame f;
  f.charge.resize(zenith::hal::sim::render_workspace_floats(p));
  const std::size_t stride = p.width_px * zenith::hal::sim::render_bytes_per_pixel(p);
  f.bytes.resize(stride * p.height_px);
  if (zenith::hal::sim::render_sky(p, bench_scene(p), f.charge, f.bytes, stride) !=
      zenith::hal::HalError::kNone) {
    return f;
  }
  f.view.width_px = p.width_px;
  f.view.height_px = p.height_px;
  f.view.format = zenith::hal::sim::render_format(p);
  f.view.significant_bits = p.bit_depth;
  f.view.stride_bytes = stride;
  f.view.data = f.bytes;
  return f;
}

zenith::firmware::CentroidWorkspace g_workspace;

void run_centroids(benchmark::State& state, std::uint8_t bits) {
  const BenchFrame f = make_frame(bits);
  zenith::firmware::CentroidConfig config;
  config.gain_e_per_adu = static_cast<float>(bench_params(bits).gain_e_per_adu);
  zenith::firmware::CentroidResult result;
  for (auto _ : state) {
    const auto status = zenith::firmware::find_centroids(f.view, config, g_workspace, result);
    if (!status.ok()) {
      state.SkipWithError(zenith::firmware::to_string(status.error()));
      return;
    }
    benchmark::DoNotOptimize(result.stars.data());
    benchmark::ClobberMemory();
  }
  state.counters["stars"] = static_cast<double>(result.stars.size());
  state.counters["hot_rejected"] = static_cast<double>(result.hot_pixels_rejected);
  state.counters["target_us"] = 1000.0;  // read by tools/bench.sh
}

void BM_Centroid768x576Mono16(benchmark::State& state) { run_centroids(state, 16); }
void BM_Centroid768x576Mono8(benchmark::State& state) { run_centroids(state, 8); }
BENCHMARK(BM_Centroid768x576Mono16)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Centroid768x576Mono8)->Unit(benchmark::kMicrosecond);

void BM_RenderSky768x576Mono16(benchmark::State& state) {
  const RenderParams p = bench_params(16);
  const Scene scene = bench_scene(p);
  std::vector<float> charge(zenith::hal::sim::render_workspace_floats(p));
  std::vector<std::byte> bytes(2 * p.width_px * p.height_px);
  for (auto _ : state) {
    if (zenith::hal::sim::render_sky(p, scene, charge, bytes, 2 * p.width_px) !=
        zenith::hal::HalError::kNone) {
      state.SkipWithError("render failed");
      return;
    }
    benchmark::DoNotOptimize(bytes.data());
  }
}
BENCHMARK(BM_RenderSky768x576Mono16)->Unit(benchmark::kMillisecond);

}  // namespace
