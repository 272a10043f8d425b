// The daemon on a colour sensor: the sim camera's frames behind an RGGB filter (red at half and
// blue at 0.35 of green's response), with the optics' `sensor = bayer_rggb` (DaemonConfig::
// sensor) equalised before centroiding, against the same mosaic centroided as it comes and
// against the mono frames.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "firmware/daemon/daemon.h"
#include "firmware/daemon/sim_spec.h"
#include "firmware/sim/sky_scene_provider.h"
#include "hal/clock/monotonic/monotonic_clock.h"
#include "tests/firmware/daemon_test_support.h"

namespace zenith::firmware::daemon::test {
namespace {

// The sim camera's 16-bit frames with each pixel's charge (above the bias) scaled by its colour
// filter's response.
class MosaicCamera final : public hal::Camera {
 public:
  MosaicCamera(hal::sim::SimCamera& inner, double bias_adu) : inner_(inner), bias_adu_(bias_adu) {}
  hal::HalError start() override { return inner_.start(); }
  hal::HalError next_frame(hal::FrameView& frame, int timeout_ms) override {
    hal::FrameView sky;
    if (const hal::HalError e = inner_.next_frame(sky, timeout_ms); e != hal::HalError::kNone) {
      return e;
    }
    pixels_.resize(std::size_t{sky.width_px} * sky.height_px);
    constexpr double kResponse[2][2] = {{0.5, 1.0}, {1.0, 0.35}};  // RGGB: [row % 2][col % 2]
    for (std::uint32_t row = 0; row < sky.height_px; ++row) {
      for (std::uint32_t col = 0; col < sky.width_px; ++col) {
        std::uint16_t v = 0;
        std::memcpy(&v, sky.data.data() + row * sky.stride_bytes + 2 * col, sizeof v);
        const double charge = (v - bias_adu_) * kResponse[row % 2][col % 2];
        pixels_[std::size_t{row} * sky.width_px + col] =
            static_cast<std::uint16_t>(std::lround(std::max(0.0, bias_adu_ + charge)));
      }
    }
    frame = sky;
    frame.stride_bytes = std::size_t{sky.width_px} * 2;
    frame.data = std::as_bytes(std::span(pixels_));
    return hal::HalError::kNone;
  }
  void release_frame() override { inner_.release_frame(); }
  hal::HalError set_exposure_us(std::uint32_t us) override { return inner_.set_exposure_us(us); }
  hal::HalError set_gain(std::uint32_t gain) override { return inner_.set_gain(gain); }
  void stop() override { inner_.stop(); }

 private:
  hal::sim::SimCamera& inner_;
  double bias_adu_;
  std::vector<std::uint16_t> pixels_;
};

// A one-frame six-parameter factory calibration on the level base through `mosaic` or the mono
// camera, with `sensor` configured; the fields of its $PZEN,CAL,DONE.
std::vector<std::string> calibrate(bool mosaic, calib::SensorLayout sensor) {
  const DefaultCatalog catalog;
  TempFileFlash flash("daemon_bayer");
  store_maintenance_code(flash.flash(), "abcd");
  PipeSerial serial;
  SimSpec spec;
  std::string_view bad;
  const std::string camera = sim_camera(kSeedUtc, 0, 60.0, 7);
  EXPECT_TRUE(parse_sim_spec(std::string_view(camera).substr(4), spec, bad).ok()) << bad;
  const auto scene = std::make_unique<SkySceneProvider>(catalog.view(), spec.sky);
  const auto sim = std::make_unique<hal::sim::SimCamera>(spec.camera, *scene);
  MosaicCamera colour(*sim, spec.camera.render.bias_adu);
  DaemonConfig config;
  config.sensor = sensor;
  const hal::MonotonicClock clock;
  hal::Camera& used = mosaic ? static_cast<hal::Camera&>(colour) : *sim;
  const auto daemon =
      std::make_unique<Daemon>(catalog.view(), used, serial.port(), flash.flash(), clock, config);
  EXPECT_TRUE(daemon->start().ok());
  serial.send(site_commands() + nmea("PZEN,UNLOCK,abcd") + nmea("PZEN,CAL,FACTORY,6,1,0"));
  testing::internal::CaptureStderr();
  EXPECT_EQ(daemon->step(), StepOutcome::kContinue);
  testing::internal::GetCapturedStderr();
  daemon->stop();
  const std::string out = serial.output();
  const auto done = lines_with(out, "$PZEN,CAL,DONE");

  return done.size() == 1 ? done[0] : std::vector<std::string>{};
}

// Equalised, the mosaic calibrates with at least 80 % of the mono frame's stars and a residual
// RMS within 1.5 times its; centroided as it comes (before zenithd took the optics' sensor), its
// stars were not even identified: no calibration at all.
TEST(DaemonBayer, AnEqualisedMosaicCalibratesAsTheMonoFramesDo) {
  const auto mono = calibrate(false, calib::SensorLayout::kMono);
  const auto equalised = calibrate(true, calib::SensorLayout::kBayerRggb);
  const auto as_it_comes = calibrate(true, calib::SensorLayout::kMono);
  ASSERT_GE(mono.size(), 6u);
  ASSERT_GE(equalised.size(), 6u);
  std::printf("CAL,DONE stars, RA residual RMS: mono %s, %s\"; mosaic equalised %s, %s\"\n",
              mono[4].c_str(), mono[5].c_str(), equalised[4].c_str(), equalised[5].c_str());
  EXPECT_EQ(mono[3], "1");
  EXPECT_EQ(equalised[3], "1");
  EXPECT_GE(std::stod(equalised[4]), 0.8 * std::stod(mono[4]));
  EXPECT_LE(std::stod(equalised[5]), 1.5 * std::stod(mono[5]));
  EXPECT_TRUE(as_it_comes.empty() || as_it_comes[3] == "0");
}

}  // namespace
}  // namespace zenith::firmware::daemon::test
