// The dark map on the device, end to end: the daemon on the simulated sky with warm pixels of
// the sensor injected (2 x 2 squares and pairs, which the centroider takes for stars, and hot
// single pixels). DARK,TAKE on frames of the capped lens stores the map; with it applied no warm
// pixel is a centroid and the attitude is the one of the same frames without warm pixels. A take
// with the lens open is refused with the reason and keeps the stored map; a restarted daemon
// loads it; DARK,CLEAR removes it; TAKE needs UNLOCK and a flash with the dark pair.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "firmware/daemon/daemon.h"
#include "firmware/daemon/sim_spec.h"
#include "firmware/sim/sky_scene_provider.h"
#include "hal/camera/sim/sim_camera.h"
#include "hal/clock/monotonic/monotonic_clock.h"
#include "tests/firmware/daemon_test_support.h"

namespace zenith::firmware::daemon::test {
namespace {

// A defect of the sensor: `width` x `height` pixels `excess_adu` above their level.
struct WarmDefect {
  std::uint32_t col = 0, row = 0;
  std::uint32_t width = 1, height = 1;
  std::uint32_t excess_adu = 0;
};

// The simulated camera with the sensor's defects added; capped, it gives frames of the capped
// lens instead (bias, read noise, defects; no time: a capped frame has no sky to be dated by),
// without advancing the simulation, so that the sky frames after a take are those of a run
// without one.
class DefectCamera final : public hal::Camera {
 public:
  DefectCamera(const hal::sim::SimCameraConfig& config, hal::sim::SceneProvider& scene,
               std::vector<WarmDefect> defects)
      : sim_(config, scene), render_(config.render), defects_(std::move(defects)) {
    pixels_.resize(std::size_t{render_.width_px} * render_.height_px);
  }
  hal::HalError start() override { return sim_.start(); }
  hal::HalError next_frame(hal::FrameView& frame, int timeout_ms) override {
    const std::uint32_t max_code = (1u << render_.bit_depth) - 1u;
    if (capped) {
      std::normal_distribution<double> noise(render_.bias_adu,
                                             render_.read_noise_e / render_.gain_e_per_adu);
      for (std::uint16_t& p : pixels_) {
        p = static_cast<std::uint16_t>(
            std::clamp(std::lround(noise(rng_)), 0l, static_cast<long>(max_code)));
      }
      frame = view();
      frame.sequence = ++capped_frames_ + 1'000'000;
      frame.monotonic_mid_ns = static_cast<std::int64_t>(capped_frames_) * 100'000'000;
    } else {
      hal::FrameView sky;
      if (const hal::HalError e = sim_.next_frame(sky, timeout_ms); e != hal::HalError::kNone) {
        return e;
      }
      for (std::uint32_t row = 0; row < sky.height_px; ++row) {
        std::memcpy(&pixels_[std::size_t{row} * sky.width_px],
                    sky.data.data() + row * sky.stride_bytes, std::size_t{sky.width_px} * 2);
      }
      frame = view();
      frame.sequence = sky.sequence;
      frame.monotonic_mid_ns = sky.monotonic_mid_ns;
      frame.has_utc = sky.has_utc;
      frame.utc_mid_unix_ns = sky.utc_mid_unix_ns;
      frame.exposure_us = sky.exposure_us;
    }
    for (const WarmDefect& d : defects_) {
      for (std::uint32_t r = d.row; r < d.row + d.height; ++r) {
        for (std::uint32_t c = d.col; c < d.col + d.width; ++c) {
          std::uint16_t& p = pixels_[std::size_t{r} * render_.width_px + c];
          p = static_cast<std::uint16_t>(std::min(max_code, p + d.excess_adu));
        }
      }
    }
    return hal::HalError::kNone;
  }
  void release_frame() override { sim_.release_frame(); }
  hal::HalError set_exposure_us(std::uint32_t us) override { return sim_.set_exposure_us(us); }
  hal::HalError set_gain(std::uint32_t gain) override { return sim_.set_gain(gain); }
  void stop() override { sim_.stop(); }

  bool capped = false;

 private:
  hal::FrameView view() const {
    hal::FrameView v;
    v.width_px = render_.width_px;
    v.height_px = render_.height_px;
    v.format = hal::PixelFormat::kMono16;
    v.significant_bits = render_.bit_depth;
    v.stride_bytes = std::size_t{render_.width_px} * 2;
    v.data = std::as_bytes(std::span(pixels_));
    return v;
  }

  hal::sim::SimCamera sim_;
  hal::sim::RenderParams render_;
  std::vector<WarmDefect> defects_;
  std::vector<std::uint16_t> pixels_;
  std::mt19937 rng_{5};
  std::uint64_t capped_frames_ = 0;
};

class DaemonDarkTest : public ::testing::Test {
 protected:
  void SetUp() override {
    store_maintenance_code(flash_.flash(), "abcd");
    std::string_view bad;
    ASSERT_TRUE(parse_sim_spec(sim_camera(kSeedUtc, 0, 1.0, 7, "hot=0").substr(4), spec_, bad).ok())
        << bad;
  }
  void TearDown() override { daemon_.reset(); }

  void send(const std::string& text) { serial_.send(text); }
  std::string output() { return serial_.output(); }
  // A fresh daemon on the flash, its camera the simulation from its first frame.
  void start_daemon(const std::vector<WarmDefect>& defects) {
    daemon_.reset();
    scene_ = std::make_unique<SkySceneProvider>(catalog_, spec_.sky);
    camera_ = std::make_unique<DefectCamera>(spec_.camera, *scene_, defects);
    daemon_ = std::make_unique<Daemon>(catalog_, *camera_, serial_.port(), flash_.flash(), clock_,
                                       config_);
    ASSERT_TRUE(daemon_->start().ok());
  }
  // One step; the ATT angles (heading, pitch, roll, sigma heading) of its frame.
  std::vector<double> step_attitude() {
    EXPECT_EQ(daemon_->step(), StepOutcome::kContinue);
    const auto att = lines_with(output(), "$PZEN,ATT");
    EXPECT_EQ(att.size(), 1u);
    std::vector<double> angles;
    if (att.size() != 1 || att[0][3].empty()) return angles;
    for (int i : {3, 4, 5, 6}) angles.push_back(std::stod(att[0][i]));
    return angles;
  }
  std::size_t centroids_near(const std::vector<WarmDefect>& defects) const {
    std::size_t n = 0;
    for (const Centroid& c : daemon_->pipeline().centroids().stars) {
      for (const WarmDefect& d : defects) {
        const double col = d.col + (d.width - 1) / 2.0, row = d.row + (d.height - 1) / 2.0;
        n += std::hypot(c.col_px - col, c.row_px - row) <= 2.0;
      }
    }
    return n;
  }

  DefaultCatalog default_catalog_;
  const catalog::CatalogView& catalog_ = default_catalog_.view();
  PipeSerial serial_;
  TempFileFlash flash_{"daemon_dark_test"};
  hal::MonotonicClock clock_;
  DaemonConfig config_;
  SimSpec spec_;
  std::unique_ptr<SkySceneProvider> scene_;
  std::unique_ptr<DefectCamera> camera_;
  std::unique_ptr<Daemon> daemon_;
};

TEST_F(DaemonDarkTest, TheTakenMapRemovesEveryWarmPixelAndKeepsTheAttitude) {
  // The frames without defects: their attitudes, and where their centroids are.
  start_daemon({});
  send(site_commands());
  const std::vector<double> clean0 = step_attitude();
  std::vector<Eigen::Vector2d> stars;
  for (const Centroid& c : daemon_->pipeline().centroids().stars) {
    stars.emplace_back(c.col_px, c.row_px);
  }
  const std::vector<double> clean1 = step_attitude();
  ASSERT_EQ(clean0.size(), 4u);
  ASSERT_EQ(clean1.size(), 4u);
  ASSERT_GE(stars.size(), 10u);

  // Defects 12 px or more from every star: 12 squares and 12 pairs of 250..800 ADU over a sky
  // of about 16 ADU noise, and 12 hot pixels of 20000 ADU.
  std::vector<WarmDefect> defects;
  const hal::sim::RenderParams& render = spec_.camera.render;
  for (std::uint32_t row = 20; row + 20 < render.height_px && defects.size() < 36; row += 37) {
    for (std::uint32_t col = 20; col + 20 < render.width_px && defects.size() < 36; col += 53) {
      bool apart = true;
      for (const Eigen::Vector2d& s : stars)
        apart = apart && std::hypot(s.x() - col, s.y() - row) > 12;
      if (!apart) continue;
      const std::size_t k = defects.size();
      const std::uint32_t kind = static_cast<std::uint32_t>(k % 3);
      defects.push_back({col, row, kind == 2 ? 1u : 2u, kind == 0 ? 2u : 1u,
                         kind == 2 ? 20000u : 250u + 15u * static_cast<std::uint32_t>(k)});
    }
  }
  ASSERT_EQ(defects.size(), 36u);
  std::vector<WarmDefect> warm;  // squares and pairs: what the centroider may take for stars
  for (const WarmDefect& d : defects) {
    if (d.width == 2) warm.push_back(d);
  }

  // Without a map the squares are centroids.
  start_daemon(defects);
  send(site_commands());
  step_attitude();
  const std::size_t false_without = centroids_near(warm);
  EXPECT_GE(false_without, 8u) << "the warm squares should look like stars without the map";

  // The take: locked first, then on the capped lens.
  start_daemon(defects);
  send(site_commands() + nmea("PZEN,DARK,TAKE,5"));
  camera_->capped = true;
  EXPECT_EQ(daemon_->step(), StepOutcome::kContinue);
  std::string out = output();
  ASSERT_EQ(lines_with(out, "$PZEN,NAK,DARK.TAKE").size(), 1u) << out;
  EXPECT_EQ(lines_with(out, "$PZEN,NAK,DARK.TAKE")[0][3], "5");
  send(nmea("PZEN,UNLOCK,abcd") + nmea("PZEN,DARK,TAKE,5"));
  for (int i = 0; i < 5; ++i) EXPECT_EQ(daemon_->step(), StepOutcome::kContinue);
  out = output();
  EXPECT_EQ(lines_with(out, "$PZEN,ACK,DARK.TAKE").size(), 1u) << out;
  const auto done = lines_with(out, "$PZEN,DARK,DONE");
  ASSERT_EQ(done.size(), 1u) << out;
  EXPECT_EQ(done[0][3], "1") << out;
  const DarkPixelMap& map = daemon_->dark_map();
  EXPECT_EQ(map.frames, 5u);
  EXPECT_EQ(map.hot_count(), 12u);
  EXPECT_GE(map.count, 12u * 4 + 12u * 2 + 12u);  // every defect pixel (noise may add one)
  EXPECT_LE(map.count, 12u * 4 + 12u * 2 + 12u + 2u);
  EXPECT_EQ(std::stoul(done[0][4]), map.count);

  // The sky: no defect is a centroid, and the attitudes are those of the frames without them.
  camera_->capped = false;
  const std::vector<double> mapped0 = step_attitude();
  EXPECT_EQ(centroids_near(warm), 0u);
  EXPECT_EQ(centroids_near(defects), 0u);
  const std::vector<double> mapped1 = step_attitude();
  EXPECT_EQ(centroids_near(defects), 0u);
  ASSERT_EQ(mapped0.size(), 4u);
  ASSERT_EQ(mapped1.size(), 4u);
  for (int i = 0; i < 3; ++i) {
    // The map's offsets err by the median's noise (a few ADU) on pixels away from the stars.
    EXPECT_NEAR(mapped0[i], clean0[i], 0.0002) << "angle " << i;
    EXPECT_NEAR(mapped1[i], clean1[i], 0.0002) << "angle " << i;
  }
  std::printf(
      "dark map: %zu pixels (%zu masked); warm centroids %zu without it, 0 with it; "
      "heading %.4f / %.4f deg (clean / with map), sigma %.4f deg\n",
      map.count, map.hot_count(), false_without, clean1[0], mapped1[0], clean1[3]);

  send(nmea("PZEN,DARK,STATUS"));
  EXPECT_EQ(daemon_->step(), StepOutcome::kContinue);
  out = output();
  const auto status = lines_with(out, "$PZEN,ACK,DARK.STATUS");
  ASSERT_EQ(status.size(), 1u) << out;
  EXPECT_EQ(status[0][3], "STORED");
  EXPECT_EQ(std::stoul(status[0][6]), map.count);
  EXPECT_EQ(status[0][7], "12");
  const std::string sequence = status[0][8];
  EXPECT_EQ(status[0][9], "1");

  // A take with the lens open is refused with the reason; the stored map stays.
  const std::size_t stored_count = map.count;
  send(nmea("PZEN,DARK,TAKE,3"));
  EXPECT_EQ(daemon_->step(), StepOutcome::kContinue);
  out = output();
  const auto refused = lines_with(out, "$PZEN,DARK,DONE");
  ASSERT_EQ(refused.size(), 1u) << out;
  EXPECT_EQ(refused[0][3], "0");
  EXPECT_NE(refused[0].back().find("cap the lens"), std::string::npos) << out;
  EXPECT_EQ(daemon_->dark_map().count, stored_count);

  // A restart loads the map; CLEAR removes it, also across a restart.
  start_daemon(defects);
  EXPECT_EQ(daemon_->dark_map().count, stored_count);
  send(site_commands());
  step_attitude();
  EXPECT_EQ(centroids_near(defects), 0u);
  send(nmea("PZEN,UNLOCK,abcd") + nmea("PZEN,DARK,CLEAR") + nmea("PZEN,DARK,STATUS"));
  EXPECT_EQ(daemon_->step(), StepOutcome::kContinue);
  out = output();
  EXPECT_EQ(lines_with(out, "$PZEN,ACK,DARK.CLEAR").size(), 1u) << out;
  const auto cleared = lines_with(out, "$PZEN,ACK,DARK.STATUS");
  ASSERT_EQ(cleared.size(), 1u) << out;
  EXPECT_EQ(cleared[0][3], "NONE");
  EXPECT_EQ(cleared[0][6], "0");
  EXPECT_NE(sequence, "0");
  start_daemon(defects);
  EXPECT_EQ(daemon_->dark_map().frames, 0u);
}

TEST_F(DaemonDarkTest, AFlashWithoutTheDarkPairRefusesTheTake) {
  // Six blocks: the calibration store's, none for the dark map.
  flash_.reset(6 * 64 * 1024);
  store_maintenance_code(flash_.flash(), "abcd");
  start_daemon({});
  camera_->capped = true;
  send(nmea("PZEN,UNLOCK,abcd") + nmea("PZEN,DARK,TAKE,3") + nmea("PZEN,DARK,STATUS"));
  EXPECT_EQ(daemon_->step(), StepOutcome::kContinue);
  const std::string out = output();
  const auto nak = lines_with(out, "$PZEN,NAK,DARK.TAKE");
  ASSERT_EQ(nak.size(), 1u) << out;
  EXPECT_EQ(nak[0][3], "13");
  const auto status = lines_with(out, "$PZEN,ACK,DARK.STATUS");
  ASSERT_EQ(status.size(), 1u) << out;
  EXPECT_EQ(status[0][3], "NONE");
}

}  // namespace
}  // namespace zenith::firmware::daemon::test
