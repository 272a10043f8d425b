// The daemon on a moving base fed by the simulated INS (SimInsSerial, as zenithd wires a `sim:`
// camera with ins_hz=): what CAL,SELF does with frames whose motion is not known well enough,
// what timed exposures do with a camera that cannot start an exposure on command, and what the
// $PZEN,INS of a camera fault carries.
#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "firmware/daemon/daemon.h"
#include "firmware/daemon/sim_spec.h"
#include "firmware/sim/ins_stream.h"
#include "firmware/sim/sim_ins_serial.h"
#include "firmware/sim/sky_scene_provider.h"
#include "hal/clock/monotonic/monotonic_clock.h"
#include "tests/firmware/daemon_test_support.h"

namespace zenith::firmware::daemon::test {
namespace {

// The sim camera behind a camera that may refuse exposures on command and may fail one frame:
// the seams a real backend has (hal/README.md, "Exposures on command").
class SeaCamera final : public hal::Camera {
 public:
  explicit SeaCamera(hal::sim::SimCamera& inner) : inner_(inner) {}
  hal::HalError start() override { return inner_.start(); }
  hal::HalError next_frame(hal::FrameView& frame, int timeout_ms) override {
    if (frames_delivered == fail_after_frames) {
      fail_after_frames = -1;
      return hal::HalError::kIo;
    }
    const hal::HalError error = inner_.next_frame(frame, timeout_ms);
    if (error == hal::HalError::kNone) ++frames_delivered;
    return error;
  }
  void release_frame() override { inner_.release_frame(); }
  hal::HalError set_exposure_us(std::uint32_t exposure_us) override {
    exposures_set_us.push_back(exposure_us);
    return inner_.set_exposure_us(exposure_us);
  }
  hal::HalError set_gain(std::uint32_t gain) override { return inner_.set_gain(gain); }
  hal::HalError schedule_exposure(std::int64_t mid_monotonic_ns) override {
    ++schedule_calls;
    if (!schedules) return hal::HalError::kUnsupported;
    return inner_.schedule_exposure(mid_monotonic_ns);
  }
  void stop() override { inner_.stop(); }

  bool schedules = true;
  int fail_after_frames = -1;  // the next_frame after this many frames fails once (kIo)
  int frames_delivered = 0;
  int schedule_calls = 0;
  std::vector<std::uint32_t> exposures_set_us;

 private:
  hal::sim::SimCamera& inner_;
};

// A moving base, its INS on the serial line, a fresh file flash.
class DaemonAtSea : public ::testing::Test {
 protected:
  void TearDown() override {
    if (daemon_) daemon_->stop();
  }

  // A one-frame, six-parameter factory calibration on a level base, stored in the flash (with
  // the maintenance code "abcd" it needs): the state a ship's sensor is in before CAL,SELF.
  void calibrate_at_the_factory() {
    store_maintenance_code(flash_.flash(), "abcd");
    SimSpec level;
    std::string_view bad;
    const std::string camera = sim_camera(kSeedUtc, 0, 60.0, 7);
    ASSERT_TRUE(parse_sim_spec(std::string_view(camera).substr(4), level, bad).ok()) << bad;
    // On the heap: a daemon holds its frame workspaces (megabytes).
    const auto scene = std::make_unique<SkySceneProvider>(catalog_, level.sky);
    const auto sim = std::make_unique<hal::sim::SimCamera>(level.camera, *scene);
    const auto factory =
        std::make_unique<Daemon>(catalog_, *sim, serial_.port(), flash_.flash(), clock_, config_);
    ASSERT_TRUE(factory->start().ok());
    serial_.send(site_commands() + nmea("PZEN,UNLOCK,abcd") + nmea("PZEN,CAL,FACTORY,6,1,0"));
    testing::internal::CaptureStderr();
    EXPECT_EQ(factory->step(), StepOutcome::kContinue);
    testing::internal::GetCapturedStderr();
    const std::string out = serial_.output();
    const auto done = lines_with(out, "$PZEN,CAL,DONE");
    ASSERT_EQ(done.size(), 1u) << out;
    ASSERT_EQ(done[0][3], "1") << out;
    factory_done_ = done[0];
    factory->stop();
  }
  // `sea` are the sim keys of the motion and the INS (sea_state=, exposure_ms=, ins_hz=, ...).
  void make_daemon(const std::string& sea) {
    std::string_view bad;
    const std::string camera = sim_camera(kSeedUtc, 0, 1.0, 5, sea);
    ASSERT_TRUE(parse_sim_spec(std::string_view(camera).substr(4), spec_, bad).ok()) << bad;
    ASSERT_TRUE(spec_.moving);
    ASSERT_TRUE(spec_.ins);
    scene_ = std::make_unique<SkySceneProvider>(catalog_, spec_.sky, spec_.zero_point_e_per_s);
    scene_->set_motion(spec_.motion, spec_.camera.start_utc_unix_ns);
    sim_camera_ = std::make_unique<hal::sim::SimCamera>(spec_.camera, *scene_);
    camera_ = std::make_unique<SeaCamera>(*sim_camera_);
    stream_ =
        std::make_unique<InsStream>(spec_.motion, spec_.camera.start_utc_unix_ns, spec_.ins_stream);
    ins_serial_ = std::make_unique<SimInsSerial>(serial_.port(), *stream_, *sim_camera_,
                                                 SimInsTimeline{spec_.ins_delivery_s});
    daemon_ =
        std::make_unique<Daemon>(catalog_, *camera_, *ins_serial_, flash_.flash(), clock_, config_);
    ASSERT_TRUE(daemon_->start().ok());
    serial_.send(site_commands());
  }
  // `frames` steps; the daemon's log (stderr) of them.
  std::string step(int frames) {
    testing::internal::CaptureStderr();
    for (int i = 0; i < frames; ++i) EXPECT_EQ(daemon_->step(), StepOutcome::kContinue);
    return testing::internal::GetCapturedStderr();
  }

  std::vector<std::string> factory_done_;  // $PZEN,CAL,DONE of calibrate_at_the_factory
  DefaultCatalog default_catalog_;
  const catalog::CatalogView& catalog_ = default_catalog_.view();
  PipeSerial serial_;
  TempFileFlash flash_{"daemon_at_sea"};
  const hal::MonotonicClock clock_;
  DaemonConfig config_;
  SimSpec spec_;
  std::unique_ptr<SkySceneProvider> scene_;
  std::unique_ptr<hal::sim::SimCamera> sim_camera_;
  std::unique_ptr<SeaCamera> camera_;
  std::unique_ptr<InsStream> stream_;
  std::unique_ptr<SimInsSerial> ins_serial_;
  std::unique_ptr<Daemon> daemon_;
};

std::size_t occurrences(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) {
    ++n;
  }
  return n;
}

// The frames a calibration session was offered: those identified (the others never reach it).
std::uint64_t identified_frames(const Daemon& daemon) {
  return daemon.counters().frames - daemon.counters().identification_failures;
}

// Sea state 2 with 100 ms exposures streaks the stars (10-20 px): CAL,SELF takes none of those
// frames, counts each and says why once.
TEST_F(DaemonAtSea, SelfCalibrationSkipsStreakedFrames) {
  calibrate_at_the_factory();
  config_.pipeline.estimate_streak_rate = true;
  make_daemon("sea_state=2,exposure_ms=100,ins_hz=50");
  serial_.send(nmea("PZEN,CAL,SELF,6,3,0"));
  const std::string log = step(6);
  ASSERT_GE(identified_frames(*daemon_), 3u) << log;
  EXPECT_EQ(daemon_->counters().calibration_frames_skipped, identified_frames(*daemon_)) << log;
  EXPECT_EQ(occurrences(log, "self-calibration: frame skipped: streaked"), 1u) << log;
  const std::string out = serial_.output();
  EXPECT_TRUE(lines_with(out, "$PZEN,CAL,DONE").empty()) << out;
}

// The gyro-free streak search on a still frame: round stars, centroided as such (a few blends
// are no motion), so the level factory calibration is the same with it as without.
TEST_F(DaemonAtSea, TheGyroFreeStreakSearchLeavesAStillFrameToTheCentroider) {
  calibrate_at_the_factory();
  const std::vector<std::string> without = factory_done_;
  flash_.reset();
  config_.pipeline.estimate_streak_rate = true;
  calibrate_at_the_factory();
  ASSERT_GE(factory_done_.size(), 6u);
  ASSERT_GE(without.size(), 6u);
  EXPECT_EQ(factory_done_[4], without[4]);  // stars used
  EXPECT_EQ(factory_done_[5], without[5]);  // residual RMS, RA
}

// Round stars (no streak search; sea state 1 turns the base by up to 0.2 deg/s, a few px in
// 100 ms) whose INS is 40 ms late, the offset not yet estimated: the INS attitude at the frame's
// time is up to 30" of motion off, and the calibration would take it into its mounting.
// Skipped, with that reason.
TEST_F(DaemonAtSea, SelfCalibrationSkipsATurningBaseWhileTheInsClockOffsetIsUnknown) {
  calibrate_at_the_factory();
  make_daemon("sea_state=1,exposure_ms=100,ins_hz=50,ins_offset_ms=40");
  serial_.send(nmea("PZEN,CAL,SELF,6,3,0"));
  const std::string log = step(6);
  ASSERT_GE(identified_frames(*daemon_), 3u) << log;
  EXPECT_EQ(daemon_->counters().calibration_frames_skipped, identified_frames(*daemon_)) << log;
  EXPECT_EQ(occurrences(log, "frame skipped: the base turns and the INS clock offset is not yet"),
            1u)
      << log;
  EXPECT_TRUE(lines_with(serial_.output(), "$PZEN,CAL,DONE").empty());
}

// Timed exposures with a camera that free-runs: asked once, it says kUnsupported, and the daemon
// leaves its exposure as it was (never the shortened, planned one) and says so once.
TEST_F(DaemonAtSea, ACameraThatCannotStartExposuresOnCommandKeepsItsOwnExposure) {
  config_.timed_exposures = true;
  config_.pipeline.estimate_streak_rate = true;
  make_daemon("sea_state=3,exposure_ms=100,ins_hz=50");
  camera_->schedules = false;
  const std::string log = step(5);
  EXPECT_EQ(camera_->schedule_calls, 1);
  EXPECT_TRUE(camera_->exposures_set_us.empty());
  EXPECT_EQ(occurrences(log, "cannot start an exposure on command: free-running"), 1u) << log;
  const auto ins = lines_with(serial_.output(), "$PZEN,INS");
  ASSERT_EQ(ins.size(), 5u);
  for (const auto& fields : ins) EXPECT_EQ(fields[11], "100.0");
}

// The $PZEN,INS that follows a camera fault carries no rate, exposure or streak: there was no
// exposure, and the frame before's are not this moment's.
TEST_F(DaemonAtSea, TheInsReportOfACameraFaultCarriesNoRateExposureOrStreak) {
  config_.pipeline.estimate_streak_rate = true;
  make_daemon("sea_state=3,exposure_ms=100,ins_hz=50");
  camera_->fail_after_frames = 2;
  step(3);
  const std::string out = serial_.output();
  const auto att = lines_with(out, "$PZEN,ATT");
  const auto ins = lines_with(out, "$PZEN,INS");
  ASSERT_EQ(att.size(), 3u) << out;
  ASSERT_EQ(ins.size(), 3u) << out;
  // The frame before the fault had its rate from the INS.
  EXPECT_EQ(ins[1][3], "0") << out;
  EXPECT_FALSE(ins[1][7].empty()) << out;
  EXPECT_EQ(ins[1][11], "100.0") << out;
  EXPECT_EQ(daemon_->counters().camera_errors, 1u);
  for (const std::size_t field : {7u, 8u, 9u, 11u, 12u}) EXPECT_EQ(ins[2][field], "") << out;
}

}  // namespace
}  // namespace zenith::firmware::daemon::test
