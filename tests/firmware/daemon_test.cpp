// The daemon in-process: its argument and sim-spec parsers, the state machine on a failing
// camera (fault, restarts, giving up), and on the simulated sky: a calibration's status and
// abort, a failed self-calibration leaving the stored factory calibration untouched, CAL,GET
// after CAL,DONE and on a version-1 record, and malformed input changing no setting.
#include "firmware/daemon/daemon.h"

#include <fcntl.h>
#include <unistd.h>

#include <array>
#include <filesystem>
#include <memory>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "firmware/daemon/daemon_options.h"
#include "firmware/daemon/sim_spec.h"
#include "firmware/sim/sky_scene_provider.h"
#include "hal/clock/monotonic/monotonic_clock.h"
#include "hal/frame_file/frame_file.h"
#include "hal/serial/termios/termios_serial_port.h"
#include "tests/calib/version_one_record.h"
#include "tests/firmware/daemon_test_support.h"

namespace zenith::firmware::daemon::test {
namespace {

// ------------------------------------------------------------------------ options, sim spec

TEST(DaemonOptions, ParsesTheDocumentedArguments) {
  const char* argv[] = {"zenithd", "--camera",      "replay:/data", "--serial", "/dev/ttyS1:9600",
                        "--flash", "mtd:/dev/mtd3", "--frames",     "12"};
  DaemonOptions options;
  std::string_view offending;
  ASSERT_TRUE(parse_options(9, argv, options, offending).ok());
  EXPECT_EQ(options.camera, "replay:/data");
  EXPECT_EQ(options.serial, "/dev/ttyS1:9600");
  EXPECT_EQ(options.flash, "mtd:/dev/mtd3");
  EXPECT_TRUE(options.catalog.empty());
  EXPECT_EQ(options.frames, 12u);
  EXPECT_FALSE(options.set_maintenance_code);
  EXPECT_EQ(options.max_boresight_sigma_arcsec, 0.0);  // the pipeline's default
  EXPECT_FALSE(options.timed_exposures);
  const char* at_sea[] = {"zenithd",
                          "--flash",
                          "file:a",
                          "--camera",
                          "sim:x",
                          "--serial",
                          "stdio",
                          "--max-boresight-sigma",
                          "60",
                          "--timed-exposures",
                          "--gyro-free-streaks"};
  ASSERT_TRUE(parse_options(11, at_sea, options, offending).ok());
  EXPECT_EQ(options.max_boresight_sigma_arcsec, 60.0);
  EXPECT_TRUE(options.timed_exposures);
  EXPECT_TRUE(options.gyro_free_streaks);
}

TEST(DaemonOptions, RefusesBadArgumentsWithTheOffendingOne) {
  DaemonOptions options;
  std::string_view offending;
  const char* missing[] = {"zenithd", "--camera", "sim:utc=2011-01-01T00:00:00Z"};
  EXPECT_EQ(parse_options(3, missing, options, offending).error(), OptionsError::kMissingRequired);
  const char* no_value[] = {"zenithd", "--flash"};
  EXPECT_EQ(parse_options(2, no_value, options, offending).error(), OptionsError::kMissingValue);
  const char* frames[] = {"zenithd", "--frames", "-3"};
  EXPECT_EQ(parse_options(3, frames, options, offending).error(), OptionsError::kBadNumber);
  EXPECT_EQ(offending, "-3");
  for (const char* sigma : {"0", "0.5", "3601", "60x", "nan"}) {
    const char* bad_sigma[] = {"zenithd", "--max-boresight-sigma", sigma};
    EXPECT_EQ(parse_options(3, bad_sigma, options, offending).error(), OptionsError::kBadSigma)
        << sigma;
    EXPECT_EQ(offending, sigma);
  }
  const char* twice[] = {"zenithd", "--flash", "file:a", "--flash", "file:b"};
  EXPECT_EQ(parse_options(5, twice, options, offending).error(), OptionsError::kDuplicate);
  const char* unknown[] = {"zenithd", "--verbose"};
  EXPECT_EQ(parse_options(2, unknown, options, offending).error(), OptionsError::kUnknownOption);
  EXPECT_EQ(offending, "--verbose");
  const char* code[] = {"zenithd", "--flash", "file:a", "--set-maintenance-code", "a*bc"};
  EXPECT_EQ(parse_options(5, code, options, offending).error(), OptionsError::kBadCode);
  const char* set_code[] = {"zenithd", "--flash", "file:a", "--set-maintenance-code", "abcd"};
  ASSERT_TRUE(parse_options(5, set_code, options, offending).ok());
  EXPECT_EQ(options.maintenance_code, "abcd");
}

TEST(DaemonOptions, ParsesFlashSpecs) {
  FlashSpec spec;
  ASSERT_TRUE(parse_flash_spec("file:/tmp/f.bin", spec).ok());
  EXPECT_EQ(spec.kind, FlashKind::kFile);
  EXPECT_STREQ(spec.path.data(), "/tmp/f.bin");
  EXPECT_EQ(spec.size_bytes, FlashSpec::kDefaultFileBytes);
  ASSERT_TRUE(parse_flash_spec("file:/tmp/f.bin:1M", spec).ok());
  EXPECT_EQ(spec.size_bytes, 1024u * 1024u);
  ASSERT_TRUE(parse_flash_spec("file:f:393216", spec).ok());
  EXPECT_EQ(spec.size_bytes, 393216u);
  ASSERT_TRUE(parse_flash_spec("mtd:/dev/mtd3", spec).ok());
  EXPECT_EQ(spec.kind, FlashKind::kMtd);
  EXPECT_STREQ(spec.path.data(), "/dev/mtd3");
  EXPECT_FALSE(parse_flash_spec("file:f:1000", spec).ok());  // not whole erase blocks
  EXPECT_FALSE(parse_flash_spec("file:", spec).ok());
  EXPECT_FALSE(parse_flash_spec("nand:/dev/mtd0", spec).ok());
}

TEST(SimSpec, ParsesSiteTimeCameraAndBase) {
  SimSpec spec;
  std::string_view bad;
  const std::string text =
      "utc=2011-12-14T11:53:39.343Z,lat=38.5,lon=121.4,height=50,heading=37,pitch=2,roll=-1.5,"
      "pressure=1013,temperature=5,humidity=0.5,interval=300,frames=4,seed=11,rot=3,fx=1.004,"
      "ppx=2.5,k1=1,p1=0.0002,hot=0";
  ASSERT_TRUE(parse_sim_spec(text, spec, bad).ok()) << bad;
  std::int64_t utc_ns = 0;
  ASSERT_EQ(hal::parse_iso_utc("2011-12-14T11:53:39.343Z", utc_ns), hal::HalError::kNone);
  EXPECT_EQ(spec.camera.start_utc_unix_ns, utc_ns);
  EXPECT_EQ(spec.camera.frame_interval_ns, 300'000'000'000);
  EXPECT_EQ(spec.camera.frame_count, 4u);
  EXPECT_EQ(spec.camera.render.noise_seed, 11u);
  EXPECT_EQ(spec.camera.render.hot_pixel_count, 0u);
  EXPECT_NEAR(spec.sky.conditions.site.latitude_rad, 38.5 * std::numbers::pi / 180, 1e-12);
  EXPECT_EQ(spec.sky.conditions.weather.pressure_hpa, 1013.0);
  EXPECT_EQ(spec.sky.camera.principal_point_px.x(), 2.5);
  EXPECT_EQ(spec.sky.camera.p1, 2e-4);
  const calib::BaseAttitude base = calib::base_attitude_from(spec.sky.r_base_from_ned);
  EXPECT_NEAR(base.heading_rad * 180 / std::numbers::pi, 37.0, 1e-9);
  EXPECT_NEAR(base.roll_rad * 180 / std::numbers::pi, -1.5, 1e-9);
}

TEST(SimSpec, RefusesUnknownKeysBadValuesAndNoTime) {
  SimSpec spec;
  std::string_view bad;
  EXPECT_EQ(parse_sim_spec("utc=2011-12-14T11:53:39Z,colour=red", spec, bad).error(),
            SimSpecError::kUnknownKey);
  EXPECT_EQ(bad, "colour=red");
  EXPECT_EQ(parse_sim_spec("utc=2011-12-14T11:53:39Z,lat=91", spec, bad).error(),
            SimSpecError::kBadValue);
  EXPECT_EQ(parse_sim_spec("utc=2011-12-14T11:53:39Z,lat=1e", spec, bad).error(),
            SimSpecError::kBadValue);
  EXPECT_EQ(parse_sim_spec("utc=yesterday", spec, bad).error(), SimSpecError::kBadValue);
  EXPECT_EQ(parse_sim_spec("lat=10", spec, bad).error(), SimSpecError::kMissingUtc);
  EXPECT_EQ(parse_sim_spec("utc=2011-12-14T11:53:39Z,lat", spec, bad).error(),
            SimSpecError::kBadValue);
}

// ------------------------------------------------------------------------ in-process daemon

// A camera that always fails, and may refuse to start again.
class FailingCamera final : public hal::Camera {
 public:
  hal::HalError start() override {
    ++starts;
    return starts > 1 && !restart_works ? hal::HalError::kDeviceLost : hal::HalError::kNone;
  }
  hal::HalError next_frame(hal::FrameView&, int) override { return hal::HalError::kIo; }
  void release_frame() override {}
  hal::HalError set_exposure_us(std::uint32_t) override { return hal::HalError::kNone; }
  hal::HalError set_gain(std::uint32_t) override { return hal::HalError::kNone; }
  void stop() override {}
  int starts = 0;
  bool restart_works = true;
};

// The daemon on a serial line of two pipes (the test writes input and reads output between
// steps) and a fresh file flash.
class DaemonTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_EQ(::pipe(input_), 0);
    ASSERT_EQ(::pipe(output_), 0);
    ASSERT_EQ(::fcntl(output_[0], F_SETFL, O_NONBLOCK), 0);
    serial_ = std::make_unique<hal::StdioSerialPort>(input_[0], output_[1]);
  }
  void TearDown() override {
    for (int fd : {input_[0], input_[1], output_[0], output_[1]}) ::close(fd);
  }

  void send(const std::string& text) {
    ASSERT_EQ(::write(input_[1], text.data(), text.size()), static_cast<ssize_t>(text.size()));
  }
  // Everything the daemon wrote since the last call.
  std::string output() {
    std::string out;
    char buffer[4096];
    ssize_t n = 0;
    while ((n = ::read(output_[0], buffer, sizeof buffer)) > 0) out.append(buffer, n);
    return out;
  }

  void make_sim_daemon(const std::string& options) {
    SimSpec spec;
    std::string_view bad;
    ASSERT_TRUE(parse_sim_spec(options, spec, bad).ok()) << bad;
    scene_ = std::make_unique<SkySceneProvider>(catalog_, spec.sky);
    camera_ = std::make_unique<hal::sim::SimCamera>(spec.camera, *scene_);
    daemon_ =
        std::make_unique<Daemon>(catalog_, *camera_, *serial_, flash_.flash(), clock_, config_);
    ASSERT_TRUE(daemon_->start().ok());
  }
  // A one-frame, six-parameter factory calibration of the level base on the simulated sky
  // (maintenance code "abcd" stored first); the fields of its $PZEN,CAL,DONE, or none.
  std::vector<std::string> calibrate_factory_on_one_frame() {
    store_maintenance_code(flash_.flash(), "abcd");
    make_sim_daemon(sim_options(kSeedUtc, 0, 60.0));
    if (!daemon_) return {};
    send(site_commands() + nmea("PZEN,UNLOCK,abcd") + nmea("PZEN,CAL,FACTORY,6,1,0"));
    EXPECT_EQ(daemon_->step(), StepOutcome::kContinue);
    const std::string out = output();
    const auto done = lines_with(out, "$PZEN,CAL,DONE");
    EXPECT_EQ(done.size(), 1u) << out;
    return done.empty() ? std::vector<std::string>{} : done[0];
  }
  std::string sim_options(const std::string& utc, int frames, double interval_s,
                          const std::string& extra = "") {
    return sim_camera(utc, frames, interval_s, 7, extra).substr(4);
  }

  DefaultCatalog default_catalog_;
  const catalog::CatalogView& catalog_ = default_catalog_.view();
  int input_[2] = {-1, -1};
  int output_[2] = {-1, -1};
  std::unique_ptr<hal::StdioSerialPort> serial_;
  TempFileFlash flash_{"daemon_test"};
  hal::MonotonicClock clock_;
  DaemonConfig config_;
  std::unique_ptr<SkySceneProvider> scene_;
  std::unique_ptr<hal::Camera> camera_;
  std::unique_ptr<Daemon> daemon_;
};

TEST_F(DaemonTest, RepeatedCameraErrorsRestartTheCameraAndReportFaults) {
  FailingCamera camera;
  config_.camera_timeout_ms = 1;
  config_.restart_camera_after_errors = 3;
  // On the heap: the daemon holds the frame pipeline's fixed workspaces (several MB).
  auto owned =
      std::make_unique<Daemon>(catalog_, camera, *serial_, flash_.flash(), clock_, config_);
  Daemon& daemon = *owned;
  ASSERT_TRUE(daemon.start().ok());
  for (int i = 0; i < 3; ++i) EXPECT_EQ(daemon.step(), StepOutcome::kContinue);
  EXPECT_EQ(daemon.state(), DaemonState::kCameraFault);
  EXPECT_EQ(daemon.counters().camera_errors, 3u);
  const auto att = lines_with(output(), "$PZEN,ATT");
  ASSERT_EQ(att.size(), 3u);
  EXPECT_EQ(att[0][11], "3");  // camera fault: no angles
  EXPECT_TRUE(att[0][3].empty());
  EXPECT_EQ(daemon.step(), StepOutcome::kContinue);  // restarts, then fails again
  EXPECT_EQ(daemon.counters().camera_restarts, 1u);
  EXPECT_EQ(camera.starts, 2);
  EXPECT_EQ(daemon.state(), DaemonState::kIdle);
}

TEST_F(DaemonTest, ACameraThatCannotRestartEndsTheLoop) {
  FailingCamera camera;
  camera.restart_works = false;
  config_.camera_timeout_ms = 1;
  config_.restart_camera_after_errors = 1;
  config_.max_failed_restarts = 3;
  // On the heap: the daemon holds the frame pipeline's fixed workspaces (several MB).
  auto owned =
      std::make_unique<Daemon>(catalog_, camera, *serial_, flash_.flash(), clock_, config_);
  Daemon& daemon = *owned;
  ASSERT_TRUE(daemon.start().ok());
  EXPECT_EQ(daemon.step(), StepOutcome::kContinue);  // error: fault
  EXPECT_EQ(daemon.step(), StepOutcome::kContinue);  // restart 1 fails
  EXPECT_EQ(daemon.step(), StepOutcome::kContinue);  // restart 2 fails
  EXPECT_EQ(daemon.step(), StepOutcome::kCameraLost);
  EXPECT_EQ(daemon.counters().camera_restarts, 3u);
}

TEST_F(DaemonTest, CalibrationStatusAndAbortLeaveTheStoreUntouched) {
  make_sim_daemon(sim_options(kSeedUtc, 0, 300.0));
  send(site_commands() + pashr(kSeedSecondsOfDay, 0, 0, 0) + nmea("PZEN,CAL,SELF,14,3,250"));
  EXPECT_EQ(daemon_->step(), StepOutcome::kContinue);
  EXPECT_EQ(daemon_->state(), DaemonState::kCalibrating);
  send(nmea("PZEN,CAL,STATUS") + nmea("PZEN,CAL,SELF,6,3,0"));
  EXPECT_EQ(daemon_->step(), StepOutcome::kContinue);
  const std::string out = output();
  const auto status = lines_with(out, "$PZEN,ACK,CAL.STATUS");
  ASSERT_EQ(status.size(), 1u) << out;
  EXPECT_EQ(status[0][3], "SELF");
  EXPECT_EQ(status[0][4], "1");  // the first frame was taken (the INS gave its attitude)
  EXPECT_EQ(status[0][5], "3");
  EXPECT_GT(std::stoi(status[0][6]), 20);
  const auto busy = lines_with(out, "$PZEN,NAK,CAL.SELF");
  ASSERT_EQ(busy.size(), 1u) << out;
  EXPECT_EQ(busy[0][3], "9");
  send(nmea("PZEN,CAL,ABORT"));
  EXPECT_EQ(daemon_->step(), StepOutcome::kContinue);
  const std::string aborted = output();
  EXPECT_EQ(lines_with(aborted, "$PZEN,ACK,CAL.ABORT").size(), 1u) << aborted;
  const auto done = lines_with(aborted, "$PZEN,CAL,DONE");
  ASSERT_EQ(done.size(), 1u) << aborted;
  EXPECT_EQ(done[0][3], "0");
  EXPECT_EQ(done[0].back(), "aborted");
  EXPECT_NE(daemon_->state(), DaemonState::kCalibrating);
  EXPECT_FALSE(daemon_->calibrated());
  EXPECT_EQ(daemon_->counters().calibrations_failed, 1u);
  send(nmea("PZEN,CAL,ABORT") + nmea("PZEN,CAL,GET"));
  EXPECT_EQ(daemon_->step(), StepOutcome::kContinue);
  const std::string after = output();
  EXPECT_EQ(lines_with(after, "$PZEN,NAK,CAL.ABORT")[0][3], "10");
  EXPECT_EQ(lines_with(after, "$PZEN,NAK,CAL.GET")[0][3], "11");
}

TEST_F(DaemonTest, AnInvalidSelfCalibrationKeepsTheStoredFactoryCalibration) {
  const auto factory_done = calibrate_factory_on_one_frame();
  ASSERT_GE(factory_done.size(), 4u);
  ASSERT_EQ(factory_done[3], "1");
  ASSERT_TRUE(daemon_->calibrated());
  const calib::CalibrationParams factory = daemon_->calibration();
  // The INS says the carrier is turned 15 deg: the solution's axis rotation is beyond the
  // verdict's limit, so nothing is stored.
  send(pashr(kSeedSecondsOfDay + 60.0, 15.0, 0.0, 0.0) + nmea("PZEN,CAL,SELF,6,1,0"));
  EXPECT_EQ(daemon_->step(), StepOutcome::kContinue);
  std::string out = output();
  const auto done = lines_with(out, "$PZEN,CAL,DONE");
  ASSERT_EQ(done.size(), 1u) << out;
  EXPECT_EQ(done[0][3], "0");
  EXPECT_NE(done[0].back().find("rotation"), std::string::npos) << out;
  EXPECT_EQ(daemon_->calibration(), factory);
  const auto stored = stored_calibration(flash_.path());
  ASSERT_TRUE(stored.has_value());
  EXPECT_EQ(stored->origin, store::CalibrationOrigin::kFactory);
  EXPECT_EQ(stored->params, factory);
  // The next frame's attitude is the base's with the factory calibration.
  EXPECT_EQ(daemon_->step(), StepOutcome::kContinue);
  const auto att = lines_with(output(), "$PZEN,ATT");
  ASSERT_EQ(att.size(), 1u);
  EXPECT_EQ(att[0][11], "0");
  EXPECT_EQ(att[0][10], std::to_string(stored->sequence));
  // CAL,GET reports it with its six parameters.
  send(nmea("PZEN,CAL,GET"));
  EXPECT_EQ(daemon_->step(), StepOutcome::kContinue);
  out = output();
  const auto get = lines_with(out, "$PZEN,ACK,CAL.GET");
  ASSERT_EQ(get.size(), 1u) << out;
  EXPECT_EQ(get[0][3], "FACTORY");
  EXPECT_EQ(lines_with(out, "$PZEN,CAL,PARAM").size(), 6u) << out;
}

// CAL,GET reports the residual RMS the calibration measured: RA and Dec exactly as CAL,DONE
// sent them, x and y as the record keeps them (before record version 2 both axes were the
// radial RMS / sqrt(2)).
// A calibrated attitude whose about-boresight sigma is above its limit is refused (status 4),
// and the log gives that reason -- not the solution-separation test the attitude passed.
TEST_F(DaemonTest, ATooUncertainAttitudeIsRefusedWithItsOwnReason) {
  config_.pipeline.max_about_boresight_sigma_rad = 0.1 / 3600.0 * std::numbers::pi / 180.0;
  const auto done = calibrate_factory_on_one_frame();
  ASSERT_GE(done.size(), 4u);
  ASSERT_EQ(done[3], "1");
  testing::internal::CaptureStderr();
  EXPECT_EQ(daemon_->step(), StepOutcome::kContinue);
  const std::string log = testing::internal::GetCapturedStderr();
  const auto att = lines_with(output(), "$PZEN,ATT");
  ASSERT_EQ(att.size(), 1u);
  EXPECT_EQ(att[0][11], "4");
  EXPECT_NE(log.find("attitude refused: attitude too uncertain"), std::string::npos) << log;
  EXPECT_NE(log.find("about the boresight, above the 0.1\" limit"), std::string::npos) << log;
  EXPECT_EQ(log.find("solution separation"), std::string::npos) << log;
}

TEST_F(DaemonTest, CalGetReportsTheResidualRmsOfCalDone) {
  const std::vector<std::string> done = calibrate_factory_on_one_frame();
  ASSERT_GE(done.size(), 7u);
  ASSERT_EQ(done[3], "1");
  const auto stored = stored_calibration(flash_.path());
  ASSERT_TRUE(stored.has_value());
  ASSERT_TRUE(stored->params.axis_rms.has_value());

  send(nmea("PZEN,CAL,GET"));
  EXPECT_EQ(daemon_->step(), StepOutcome::kContinue);
  const std::string out = output();
  const auto get = lines_with(out, "$PZEN,ACK,CAL.GET");
  ASSERT_EQ(get.size(), 1u) << out;
  ASSERT_EQ(get[0].size(), 13u) << out;
  EXPECT_EQ(get[0][6], done[4]);  // stars used
  EXPECT_EQ(get[0][7], done[5]) << "RA RMS";
  EXPECT_EQ(get[0][8], done[6]) << "Dec RMS";
  EXPECT_EQ(get[0][9], "6");
  const auto px = [](double value) {
    char text[32];
    std::snprintf(text, sizeof text, "%.3f", value);
    return std::string(text);
  };
  EXPECT_EQ(get[0][10], px(stored->params.axis_rms->x_px));
  EXPECT_EQ(get[0][11], px(stored->params.axis_rms->y_px));
  EXPECT_EQ(get[0][12], px(stored->params.rms_px));
  // The two axes are measured separately, not one number twice.
  EXPECT_NE(stored->params.axis_rms->x_px, stored->params.axis_rms->y_px);
  std::printf("CAL,DONE RMS %s\" / %s\"; CAL,GET %s\" / %s\", x %s y %s radial %s px\n",
              done[5].c_str(), done[6].c_str(), get[0][7].c_str(), get[0][8].c_str(),
              get[0][10].c_str(), get[0][11].c_str(), get[0][12].c_str());
}

// A version-1 record (bytes the version-1 firmware stored) still loads and is applied; CAL,GET
// leaves the per-axis fields it lacks empty and gives the radial RMS it has.
TEST_F(DaemonTest, AVersionOneRecordLoadsAndCalGetLeavesItsMissingFieldsEmpty) {
  const std::vector<std::byte> v1 = calib::testing::version_one_record();
  {
    store::CalibrationStore store(flash_.flash());
    ASSERT_TRUE(store.mount().ok());
    ASSERT_TRUE(store.save_factory(v1).ok());
  }
  const auto expected = calib::CalibrationParams::parse(v1);
  ASSERT_TRUE(expected.ok());
  make_sim_daemon(sim_options(kSeedUtc, 0, 60.0));
  ASSERT_TRUE(daemon_->calibrated());
  EXPECT_EQ(daemon_->calibration(), *expected);
  send(site_commands() + nmea("PZEN,CAL,GET"));
  EXPECT_EQ(daemon_->step(), StepOutcome::kContinue);
  const std::string out = output();
  const auto get = lines_with(out, "$PZEN,ACK,CAL.GET");
  ASSERT_EQ(get.size(), 1u) << out;
  ASSERT_EQ(get[0].size(), 13u) << out;
  EXPECT_EQ(get[0][3], "FACTORY");
  EXPECT_EQ(get[0][5], "14");
  EXPECT_EQ(get[0][6], "242");
  for (const std::size_t missing : {7u, 8u, 10u, 11u}) {
    EXPECT_TRUE(get[0][missing].empty()) << missing << ": " << out;
  }
  EXPECT_EQ(get[0][9], "14");
  char radial[32];
  std::snprintf(radial, sizeof radial, "%.3f", expected->rms_px);
  EXPECT_EQ(get[0][12], radial);
  EXPECT_EQ(lines_with(out, "$PZEN,CAL,PARAM").size(), 14u) << out;
  // Its parameters are applied: the frame's attitude is the base's (status 0).
  const auto att = lines_with(out, "$PZEN,ATT");
  ASSERT_EQ(att.size(), 1u) << out;
  EXPECT_EQ(att[0][11], "0");
}

TEST_F(DaemonTest, MalformedAndRandomInputNeverChangesSettingsOrState) {
  make_sim_daemon(sim_options(kSeedUtc, 0, 1.0));
  send(site_commands());
  EXPECT_EQ(daemon_->step(), StepOutcome::kContinue);
  const protocol::Settings before = daemon_->settings();
  ASSERT_EQ(daemon_->state(), DaemonState::kTracking);
  std::mt19937 random(11);
  std::string garbage;
  // The daemon reads up to 4 KiB a step: the garbage and the commands after it take 2 steps.
  for (int i = 0; i < 6000; ++i) {
    const auto r = random();
    // Mostly NMEA-like characters, so that lines form and reach the parsers.
    garbage += (r & 7) == 0 ? static_cast<char>(r >> 8) : ",$*PZENCALSET0123456789.-\r\n"[r % 27];
  }
  send(garbage);
  send("\r\n" + nmea("PZEN,SET,WEATHER,1013") + nmea("PZEN,SET,BASE,400,0,0") +
       nmea("PZEN,SET,DUT1,1.5") + nmea("PZEN,SET,OUTPUT,ATT,XYZ") + nmea("PZEN,CAL,SELF,7,4,1") +
       nmea("PZEN,CAL,SELF,14,0,1") + nmea("PZEN,CAL,FACTORY,14,4,250") +
       nmea("PZEN,SET,SITE,12,500,0"));
  for (int i = 0; i < 3; ++i) EXPECT_EQ(daemon_->step(), StepOutcome::kContinue);
  const protocol::Settings& after = daemon_->settings();
  EXPECT_EQ(after.weather.pressure_hpa, before.weather.pressure_hpa);
  EXPECT_EQ(after.base.heading_deg, before.base.heading_deg);
  EXPECT_EQ(after.dut1_s, before.dut1_s);
  EXPECT_EQ(after.output, before.output);
  EXPECT_EQ(after.site.longitude_deg, before.site.longitude_deg);
  EXPECT_EQ(daemon_->state(), DaemonState::kTracking);
  EXPECT_FALSE(daemon_->calibrated());
  EXPECT_GT(daemon_->counters().rejected_sentences, 0u);
  EXPECT_GE(daemon_->counters().naks, 8u);
  const std::string out = output();
  EXPECT_TRUE(lines_with(out, "$PZEN,ACK,CAL.SELF").empty()) << out;
  EXPECT_TRUE(lines_with(out, "$PZEN,ACK,CAL.FACTORY").empty()) << out;
}

// A line that echoes the daemon's own output back must not start a NAK loop.
TEST_F(DaemonTest, EchoedOwnOutputIsIgnored) {
  make_sim_daemon(sim_options(kSeedUtc, 0, 1.0));
  send(site_commands());
  EXPECT_EQ(daemon_->step(), StepOutcome::kContinue);
  const std::string first = output();
  const auto att = lines_with(first, "$PZEN,ATT");
  ASSERT_FALSE(att.empty()) << first;
  const std::uint64_t naks = daemon_->counters().naks;
  send(first);
  EXPECT_EQ(daemon_->step(), StepOutcome::kContinue);
  EXPECT_EQ(daemon_->counters().naks, naks);
  EXPECT_TRUE(lines_with(output(), "$PZEN,NAK").empty());
}

TEST_F(DaemonTest, OutputsTheConfiguredSentencesEveryFrame) {
  make_sim_daemon(sim_options(kSeedUtc, 0, 1.0));
  send(site_commands() + nmea("PZEN,SET,OUTPUT,ATT,HDT,THS,PASHR"));
  EXPECT_EQ(daemon_->step(), StepOutcome::kContinue);
  const std::string out = output();
  EXPECT_EQ(lines_with(out, "$PZEN,ATT").size(), 1u) << out;
  EXPECT_EQ(lines_with(out, "$HEHDT").size(), 1u) << out;
  const auto ths = lines_with(out, "$HETHS");
  ASSERT_EQ(ths.size(), 1u) << out;
  EXPECT_EQ(ths[0][2], "V");  // uncalibrated: no base heading
  EXPECT_EQ(lines_with(out, "$PASHR").size(), 1u) << out;
  EXPECT_EQ(daemon_->state(), DaemonState::kTracking);
}

// Every ATT is followed by its ATI (same time): the protection levels of an attitude and the
// stars left out of its fit (PROTOCOL.md, section 5).
TEST_F(DaemonTest, EachAttitudeIsFollowedByItsIntegrity) {
  make_sim_daemon(sim_options(kSeedUtc, 0, 1.0));
  send(site_commands());
  for (int i = 0; i < 2; ++i) EXPECT_EQ(daemon_->step(), StepOutcome::kContinue);
  const std::string out = output();
  const auto att = lines_with(out, "$PZEN,ATT");
  const auto ati = lines_with(out, "$PZEN,ATI");
  ASSERT_EQ(att.size(), 2u) << out;
  ASSERT_EQ(ati.size(), att.size()) << out;
  EXPECT_LT(out.find("$PZEN,ATT"), out.find("$PZEN,ATI"));
  for (std::size_t i = 0; i < att.size(); ++i) {
    ASSERT_EQ(ati[i].size(), 9u) << out;
    EXPECT_EQ(ati[i][2], att[i][2]);
    ASSERT_EQ(att[i][11], "1") << out;  // uncalibrated: the camera's attitude, with its levels
    const auto tilt = protocol::parse_decimal(ati[i][3]);
    const auto heading = protocol::parse_decimal(ati[i][4]);
    ASSERT_TRUE(tilt && heading) << out;
    EXPECT_GT(*tilt, 0.0);
    EXPECT_GT(*heading, *tilt);  // about the boresight the field's stars say less than in tilt
    for (std::size_t k = 5; k < 9; ++k) EXPECT_TRUE(protocol::parse_unsigned(ati[i][k])) << out;
  }
}

TEST_F(DaemonTest, OutputRateThinsTheOutputByFrameTime) {
  make_sim_daemon(sim_options(kSeedUtc, 0, 1.0));
  send(site_commands() + nmea("PZEN,SET,RATE,0.5"));
  for (int i = 0; i < 4; ++i) EXPECT_EQ(daemon_->step(), StepOutcome::kContinue);
  const auto att = lines_with(output(), "$PZEN,ATT");
  ASSERT_EQ(att.size(), 2u);
  EXPECT_EQ(att[0][2], "115339.343");
  EXPECT_EQ(att[1][2], "115341.343");
  EXPECT_EQ(daemon_->counters().attitudes, 4u);
}

// A sim camera dated 2040-01-01 (its sky made with TAI - UTC 37 s, UT1 - UTC 0): without
// SET,TIME the daemon gives no attitude, says why in its log and flags it (ATT time flag 3);
// after SET,TIME it answers with attitudes flagged 2 (the operator's values alone).
TEST_F(DaemonTest, A2040FrameNeedsSetTimeAndThenCarriesTheTimeFlag) {
  make_sim_daemon(sim_options("2040-01-01T10:42:01Z", 0, 1.0, "tai_utc=37,dut1=0"));
  ::testing::internal::CaptureStderr();
  send(site_commands());
  EXPECT_EQ(daemon_->step(), StepOutcome::kContinue);
  const std::string refused_log = ::testing::internal::GetCapturedStderr();
  const auto refused = lines_with(output(), "$PZEN,ATT");
  ASSERT_EQ(refused.size(), 1u);
  ASSERT_EQ(refused[0].size(), 13u);
  EXPECT_EQ(refused[0][11], "2");  // no attitude
  EXPECT_EQ(refused[0][12], "3");  // because the time scales are needed
  EXPECT_TRUE(refused_log.find("$PZEN,SET,TIME,<tai_utc_s>,<dut1_s>") != std::string::npos)
      << refused_log;
  EXPECT_TRUE(refused_log.find("IERS Bulletin C") != std::string::npos) << refused_log;

  ::testing::internal::CaptureStderr();
  send(nmea("PZEN,SET,TIME,37,0") + nmea("PZEN,GET,TIME"));
  EXPECT_EQ(daemon_->step(), StepOutcome::kContinue);
  const std::string accepted_log = ::testing::internal::GetCapturedStderr();
  const std::string out = output();
  EXPECT_NE(out.find(nmea("PZEN,ACK,SET.TIME,37,0.0000")), std::string::npos) << out;
  EXPECT_NE(out.find(nmea("PZEN,ACK,GET.TIME,37,0.0000")), std::string::npos) << out;
  const auto att = lines_with(out, "$PZEN,ATT");
  ASSERT_EQ(att.size(), 1u) << out;
  ASSERT_EQ(att[0].size(), 13u) << out;
  EXPECT_EQ(att[0][11], "1") << out;  // the camera's attitude (no calibration stored)
  EXPECT_EQ(att[0][12], "2") << out;  // on the operator's time scales alone
  EXPECT_FALSE(att[0][3].empty());
  EXPECT_EQ(daemon_->settings().tai_minus_utc_s, 37.0);
  EXPECT_EQ(daemon_->settings().dut1_s, 0.0);
  EXPECT_TRUE(accepted_log.find("time flag 2") != std::string::npos) << accepted_log;
  EXPECT_EQ(daemon_->state(), DaemonState::kTracking);
}

// 2027-03-01: past ERFA's table, the defaults serve with time flag 1 and one log line.
TEST_F(DaemonTest, A2027FrameGivesAnAttitudeWithTimeFlag1) {
  make_sim_daemon(sim_options("2027-03-01T06:49:27Z", 0, 1.0));
  ::testing::internal::CaptureStderr();
  send(site_commands());
  for (int i = 0; i < 2; ++i) EXPECT_EQ(daemon_->step(), StepOutcome::kContinue);
  const std::string log = ::testing::internal::GetCapturedStderr();
  const auto att = lines_with(output(), "$PZEN,ATT");
  ASSERT_EQ(att.size(), 2u);
  for (const auto& fields : att) {
    ASSERT_EQ(fields.size(), 13u);
    EXPECT_EQ(fields[11], "1");
    EXPECT_EQ(fields[12], "1");
  }
  EXPECT_NE(log.find("2027-03-01 is past ERFA's leap-second table"), std::string::npos) << log;
  EXPECT_EQ(log.find("time flag 1"), log.rfind("time flag 1")) << "logged once: " << log;
  // SET,TIME with TAI - UTC settles it: the flag goes (an ATT of 11 fields again).
  send(nmea("PZEN,SET,TIME,37,"));
  EXPECT_EQ(daemon_->step(), StepOutcome::kContinue);
  const auto settled = lines_with(output(), "$PZEN,ATT");
  ASSERT_EQ(settled.size(), 1u);
  EXPECT_EQ(settled[0].size(), 12u);
  EXPECT_FALSE(daemon_->settings().dut1_s.has_value());
}

}  // namespace
}  // namespace zenith::firmware::daemon::test
