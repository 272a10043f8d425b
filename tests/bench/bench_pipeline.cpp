// Whole frame to attitude: a simulated 768 x 576 16-bit zenith frame through centroiding,
// observed places of the catalog cone, identification (from the prior, and tracking the
// previous frame) and the attitude with a calibration applied. Target <= 3 ms on the host.
#include <benchmark/benchmark.h>

#include <cstring>
#include <fstream>
#include <iterator>
#include <memory>
#include <numbers>
#include <vector>

#include "firmware/pipeline/frame_pipeline.h"
#include "firmware/sim/sky_scene_provider.h"
#include "hal/camera/sim/sim_camera.h"

namespace {

using namespace zenith;

constexpr double kDeg = std::numbers::pi / 180.0;

struct PipelineFixture {
  std::vector<std::byte> image;
  catalog::CatalogView catalog;
  firmware::SkyFrameSpec spec;
  std::unique_ptr<firmware::SkySceneProvider> provider;
  std::unique_ptr<hal::sim::SimCamera> camera;
  hal::FrameView frame;
  firmware::FrameContext context;

  PipelineFixture() {
    std::ifstream in(ZENITH_CATALOG_FILE, std::ios::binary);
    const std::vector<char> bytes((std::istreambuf_iterator<char>(in)),
                                  std::istreambuf_iterator<char>());
    image.resize(bytes.size());
    std::memcpy(image.data(), bytes.data(), bytes.size());
    catalog = *catalog::CatalogView::open(image);
    spec.conditions.site = {(38.0 + 31.0 / 60 + 20.0 / 3600) * kDeg,
                            (121.0 + 23.0 / 60 + 40.0 / 3600) * kDeg, 50.0};
    spec.conditions.weather.pressure_hpa = 1013.0;
    spec.camera.r_cam_from_base = firmware::TruthCamera::mounting(3.0 * kDeg, 0.3 * kDeg, 0.0);
    provider = std::make_unique<firmware::SkySceneProvider>(catalog, spec);
    hal::sim::SimCameraConfig config;
    config.start_utc_unix_ns = 1'323'863'619'343'000'000;  // 2011-12-14T11:53:39.343Z
    config.render.hot_pixel_count = 20;
    camera = std::make_unique<hal::sim::SimCamera>(config, *provider);
    if (camera->start() != hal::HalError::kNone ||
        camera->next_frame(frame, 0) != hal::HalError::kNone) {
      std::abort();
    }
    context.conditions = spec.conditions;
    context.conditions.utc = catalog::utc_from_unix_ns(frame.utc_mid_unix_ns);
  }
};

PipelineFixture& fixture() {
  static PipelineFixture f;
  return f;
}

void run(benchmark::State& state, bool track) {
  PipelineFixture& f = fixture();
  auto pipeline = std::make_unique<firmware::FramePipeline>(f.catalog, firmware::PipelineConfig{});
  auto stars = std::make_unique<firmware::FrameStars>();
  const calib::CalibrationParams calibration{};
  if (!pipeline->process(f.frame, f.context, *stars).ok()) std::abort();
  for (auto _ : state) {
    if (!track) pipeline->reset_tracking();
    if (!pipeline->process(f.frame, f.context, *stars).ok()) {
      state.SkipWithError("frame not identified");
      break;
    }
    auto attitude = pipeline->attitude(*stars, calibration);
    benchmark::DoNotOptimize(attitude);
  }
  state.counters["stars_matched"] = static_cast<double>(stars->stars.size());
  state.counters["detected"] = static_cast<double>(stars->detected);
  state.counters["target_us"] = 3000.0;  // read by tools/bench.sh
}

void BM_FrameToAttitudeFromPrior(benchmark::State& state) { run(state, false); }
void BM_FrameToAttitudeTracking(benchmark::State& state) { run(state, true); }

BENCHMARK(BM_FrameToAttitudeFromPrior)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FrameToAttitudeTracking)->Unit(benchmark::kMillisecond);

}  // namespace
