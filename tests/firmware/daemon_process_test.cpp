// zenithd as a process, end to end: the maintenance code is set, a factory calibration on the
// simulated seed sky (UNLOCK + CAL,FACTORY over a stdio serial line) is stored in a file flash,
// and a second process on later frames of a tilted base outputs $PZEN,ATT with the stored
// calibration applied, matching the simulator's truth. A self-calibration on a tilted carrier
// with INS attitude input gives the same mapping; malformed input changes nothing; SIGTERM stops
// the loop cleanly. Recorded frames replay with their own times.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "firmware/daemon/sim_spec.h"
#include "firmware/sim/sky_scene_provider.h"
#include "hal/camera/sim/sim_camera.h"
#include "hal/frame_file/frame_file.h"
#include "tests/firmware/daemon_test_support.h"

namespace zenith::firmware::daemon::test {
namespace {

constexpr double kArcsecPerDeg = 3600.0;

struct ProcessResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

// One $PZEN,ATT (its fields) against the truth: a base attitude (status 0) with calibration
// `sequence`, within 3 sigma of the pipeline issue's 1" (pitch, roll) and 15" (heading); the
// output's 4 decimals of a degree add 0.2" of rounding.
void expect_base_attitude(const std::vector<std::string>& a, std::uint32_t sequence,
                          double heading_deg, double pitch_deg, double roll_deg) {
  ASSERT_EQ(a.size(), 12u);
  EXPECT_EQ(a[11], "0") << "base attitude with the calibration applied";
  EXPECT_EQ(a[10], std::to_string(sequence));
  const double dh = std::remainder(std::stod(a[3]) - heading_deg, 360.0) * kArcsecPerDeg;
  const double dp = (std::stod(a[4]) - pitch_deg) * kArcsecPerDeg;
  const double dr = (std::stod(a[5]) - roll_deg) * kArcsecPerDeg;
  std::printf("ATT %s: error heading %.2f\" pitch %.2f\" roll %.2f\" (sigma %s %s %s deg)\n",
              a[2].c_str(), dh, dp, dr, a[6].c_str(), a[7].c_str(), a[8].c_str());
  EXPECT_LT(std::abs(dp), 3.5);
  EXPECT_LT(std::abs(dr), 3.5);
  EXPECT_LT(std::abs(dh), 45.0);
}

class DaemonProcessTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = std::filesystem::temp_directory_path() / ("zenithd_test_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  static void TearDownTestSuite() { std::filesystem::remove_all(dir_); }

  static std::string path(const std::string& name) { return (dir_ / name).string(); }

  // Starts zenithd with `args`, its stdin from `input`; returns the child's pid.
  static pid_t spawn(const std::vector<std::string>& args, const std::string& input,
                     const std::string& name) {
    {
      std::ofstream in(path(name + ".in"), std::ios::binary);
      in << input;
    }
    std::vector<std::string> command = zenithd_command();
    command.insert(command.end(), args.begin(), args.end());
    // posix_spawn, not fork: under qemu-user (the cross builds' tests) a forked child of the
    // emulated test binary spins before it reaches exec; a spawned one starts the emulator with
    // zenithd (CMAKE_CROSSCOMPILING_EMULATOR, see zenithd_command).
    posix_spawn_file_actions_t files;
    ::posix_spawn_file_actions_init(&files);
    ::posix_spawn_file_actions_addopen(&files, STDIN_FILENO, path(name + ".in").c_str(), O_RDONLY,
                                       0);
    ::posix_spawn_file_actions_addopen(&files, STDOUT_FILENO, path(name + ".out").c_str(),
                                       O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::posix_spawn_file_actions_addopen(&files, STDERR_FILENO, path(name + ".err").c_str(),
                                       O_WRONLY | O_CREAT | O_TRUNC, 0644);
    std::vector<char*> argv;
    for (std::string& a : command) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_t pid = -1;
    const int spawned = ::posix_spawnp(&pid, argv[0], &files, nullptr, argv.data(), environ);
    ::posix_spawn_file_actions_destroy(&files);
    EXPECT_EQ(spawned, 0) << "cannot start " << argv[0] << ": " << std::strerror(spawned);
    return pid;
  }

  static ProcessResult wait_for(pid_t pid, const std::string& name) {
    int status = 0;
    ProcessResult result;
    if (::waitpid(pid, &status, 0) == pid && WIFEXITED(status)) {
      result.exit_code = WEXITSTATUS(status);
    }
    result.out = read_text(path(name + ".out"));
    result.err = read_text(path(name + ".err"));
    return result;
  }

  static ProcessResult run(const std::vector<std::string>& args, const std::string& input,
                           const std::string& name) {
    return wait_for(spawn(args, input, name), name);
  }

  static std::vector<std::string> daemon_args(const std::string& camera, const std::string& flash) {
    return {"--camera", camera,          "--serial",  "stdio",
            "--flash",  "file:" + flash, "--catalog", ZENITH_CATALOG_FILE};
  }

  static std::filesystem::path dir_;
};

std::filesystem::path DaemonProcessTest::dir_;

constexpr const char* kCode = "z3nith-maint";

// The factory calibration of the seed sky, run once for the tests that need it.
class FactoryCalibrated : public DaemonProcessTest {
 protected:
  static void SetUpTestSuite() {
    DaemonProcessTest::SetUpTestSuite();
    flash_ = path("factory.flash");
    const ProcessResult set =
        run({"--flash", "file:" + flash_, "--set-maintenance-code", kCode}, "", "set_code");
    ASSERT_EQ(set.exit_code, 0) << set.err;
    // Four zenith frames 5 minutes apart, as the pipeline test calibrates.
    const std::string input = site_commands() + nmea(std::string("PZEN,UNLOCK,") + kCode) +
                              nmea("PZEN,CAL,FACTORY,14,4,250");
    calibration_ = run(daemon_args(sim_camera(kSeedUtc, 4, 300.0, 11), flash_), input, "factory");
  }

  static std::string flash_;
  static ProcessResult calibration_;
};

std::string FactoryCalibrated::flash_;
ProcessResult FactoryCalibrated::calibration_;

TEST_F(FactoryCalibrated, UnlockAndFactoryCalibrationAreAcknowledgedAndStored) {
  const ProcessResult& r = calibration_;
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(lines_with(r.out, "$PZEN,ACK").size(), 4u) << r.out;  // SITE, WEATHER, UNLOCK, CAL
  EXPECT_TRUE(lines_with(r.out, "$PZEN,NAK").empty()) << r.out;
  const auto att = lines_with(r.out, "$PZEN,ATT");
  ASSERT_EQ(att.size(), 4u) << r.out;
  for (const auto& a : att) {
    ASSERT_EQ(a.size(), 12u);
    EXPECT_EQ(a[11], "1") << "uncalibrated: the camera's attitude, flagged";
    EXPECT_EQ(a[10], "0");
  }
  const auto done = lines_with(r.out, "$PZEN,CAL,DONE");
  ASSERT_EQ(done.size(), 1u) << r.out << r.err;
  EXPECT_EQ(done[0][3], "1") << r.out;
  EXPECT_GT(std::stoi(done[0][4]), 100);
  std::printf("factory CAL,DONE: stars %s, rms ra %s\", dec %s\"\n", done[0][4].c_str(),
              done[0][5].c_str(), done[0][6].c_str());

  const auto stored = stored_calibration(flash_);
  ASSERT_TRUE(stored.has_value());
  EXPECT_EQ(stored->origin, store::CalibrationOrigin::kFactory);
  const double mapping_rms = mapping_error_rms_px(stored->params, seed_truth_camera());
  std::printf("factory calibration: mapping error vs truth %.4f px\n", mapping_rms);
  EXPECT_LT(mapping_rms, 0.1);
}

TEST_F(FactoryCalibrated, LaterProcessAppliesTheStoredCalibrationToATiltedBase) {
  ASSERT_EQ(calibration_.exit_code, 0);
  const auto stored = stored_calibration(flash_);
  ASSERT_TRUE(stored.has_value());
  // 30 minutes later, the base turned to 37 deg and tilted; the INS gives a rough prior.
  const double t0 = kSeedSecondsOfDay + 1800.0;
  const std::string input = site_commands() + pashr(t0, 36.8, 2.1, -1.4);
  const ProcessResult r = run(daemon_args(sim_camera("2011-12-14T12:23:39.343Z", 3, 1.0, 23,
                                                     "heading=37,pitch=2,roll=-1.5"),
                                          flash_),
                              input, "attitude");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto att = lines_with(r.out, "$PZEN,ATT");
  ASSERT_EQ(att.size(), 3u) << r.out << r.err;
  for (const auto& a : att) expect_base_attitude(a, stored->sequence, 37.0, 2.0, -1.5);
}

// Recorded frames (rendered here by the same simulator and written as FITS) replay with their
// own DATE-AVG times; the stored calibration is applied to them as to live frames.
TEST_F(FactoryCalibrated, ReplayedFramesUseTheirOwnTimesAndTheStoredCalibration) {
  ASSERT_EQ(calibration_.exit_code, 0);
  const auto stored = stored_calibration(flash_);
  ASSERT_TRUE(stored.has_value());
  const std::vector<std::byte> image = read_catalog_image();
  const auto catalog = catalog::CatalogView::open(image);
  ASSERT_TRUE(catalog.ok());
  SimSpec spec;
  std::string_view bad;
  const std::string options =
      sim_camera("2011-12-14T12:33:39.343Z", 2, 10.0, 41, "heading=250,pitch=-1.2,roll=0.8");
  ASSERT_TRUE(parse_sim_spec(options.substr(4), spec, bad).ok()) << bad;
  auto scene = std::make_unique<SkySceneProvider>(*catalog, spec.sky);
  hal::sim::SimCamera camera(spec.camera, *scene);
  ASSERT_EQ(camera.start(), hal::HalError::kNone);
  const std::filesystem::path frames = dir_ / "replay";
  std::filesystem::create_directories(frames);
  for (int i = 0; i < 2; ++i) {
    hal::FrameView frame;
    ASSERT_EQ(camera.next_frame(frame, 0), hal::HalError::kNone);
    const std::string file = (frames / ("frame" + std::to_string(i) + ".fits")).string();
    ASSERT_EQ(hal::write_fits(file.c_str(), frame), hal::HalError::kNone);
  }
  const std::string input = site_commands() + pashr(kSeedSecondsOfDay + 2400.0, 250.3, -1.0, 0.7);
  const ProcessResult r = run(daemon_args("replay:" + frames.string(), flash_), input, "replay");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto att = lines_with(r.out, "$PZEN,ATT");
  ASSERT_EQ(att.size(), 2u) << r.out << r.err;
  EXPECT_EQ(att[0][2], "123339.343");
  EXPECT_EQ(att[1][2], "123349.343");
  for (const auto& a : att) expect_base_attitude(a, stored->sequence, 250.0, -1.2, 0.8);
}

TEST_F(FactoryCalibrated, SelfCalibrationOnATiltedCarrierGivesTheSameMapping) {
  ASSERT_EQ(calibration_.exit_code, 0);
  const auto factory = stored_calibration(flash_);
  ASSERT_TRUE(factory.has_value());
  // A carrier at 37 / 2 / -1.5 deg, 4 frames 5 minutes apart from 20 minutes after the factory
  // run; the INS reports its attitude at each frame's time.
  const double t0 = kSeedSecondsOfDay + 1200.0;
  std::string input = site_commands();
  for (int k = 0; k < 4; ++k) input += pashr(t0 + 300.0 * k, 37.0, 2.0, -1.5);
  input += nmea("PZEN,CAL,SELF,14,4,250");
  const std::string flash = path("self.flash");
  const ProcessResult r = run(daemon_args(sim_camera("2011-12-14T12:13:39.343Z", 4, 300.0, 31,
                                                     "heading=37,pitch=2,roll=-1.5"),
                                          flash),
                              input, "self");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto done = lines_with(r.out, "$PZEN,CAL,DONE");
  ASSERT_EQ(done.size(), 1u) << r.out << r.err;
  EXPECT_EQ(done[0][3], "1") << r.out;
  const auto self = stored_calibration(flash);
  ASSERT_TRUE(self.has_value());
  EXPECT_EQ(self->origin, store::CalibrationOrigin::kSelf);
  const double vs_truth = mapping_error_rms_px(self->params, seed_truth_camera());
  const double vs_factory = mapping_difference_rms_px(self->params, factory->params);
  std::printf("self calibration: mapping error vs truth %.4f px, vs factory %.4f px\n", vs_truth,
              vs_factory);
  EXPECT_LT(vs_truth, 0.1);
  EXPECT_LT(vs_factory, 0.15);
}

TEST_F(DaemonProcessTest, MalformedInputIsRefusedAndChangesNothing) {
  const std::string flash = path("malformed.flash");
  ASSERT_EQ(
      run({"--flash", "file:" + flash, "--set-maintenance-code", kCode}, "", "m_code").exit_code,
      0);
  std::string input;
  input += "$PZEN,UNLOCK," + std::string(kCode) + "*00\r\n";                // bad checksum
  input += "$PZEN,CAL,FACTORY,14,4,250\r\n";                                // no checksum
  input += "$" + std::string(120, 'A') + "\r\n";                            // overlong
  input += std::string("$PZEN,\x01\x02\xff,7*11\r\n", 16);                  // binary bytes
  input += nmea("PZEN,CAL,FACTORY,14,4");                                   // wrong field count
  input += nmea("PZEN,CAL,FACTORY,14,4,250");                               // locked
  input += nmea("PZEN,SET,WEATHER,5000,5,0.5");                             // out of range
  input += nmea("PZEN,SET,SITE,95,0,0");                                    // out of range
  input += nmea("PZEN,FROB");                                               // unknown
  input += nmea("PZEN,UNLOCK,wrong-code");                                  // bad code
  input += nmea("PZEN,UNLOCK," + std::string(kCode));                       // rate limited
  input += nmea("GPGGA,115339.34,3831.33,N,12123.67,E,1,08,0.9,x,M,,M,,");  // bad number
  input += nmea("PASHR,999999.000,37,T,0,0,,,,,,");                         // bad time
  std::mt19937 random(5);
  for (int i = 0; i < 4000; ++i) input += static_cast<char>(random() & 0xff);
  input += "\r\n" + nmea("PZEN,GET,WEATHER");
  const ProcessResult r =
      run(daemon_args(sim_camera(kSeedUtc, 2, 1.0, 3), flash), input, "malformed");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(lines_with(r.out, "$PZEN,ACK,UNLOCK").empty()) << r.out;
  EXPECT_TRUE(lines_with(r.out, "$PZEN,ACK,CAL.FACTORY").empty()) << r.out;
  EXPECT_GE(lines_with(r.out, "$PZEN,NAK").size(), 7u) << r.out;
  const auto weather = lines_with(r.out, "$PZEN,ACK,GET.WEATHER");
  ASSERT_EQ(weather.size(), 1u) << r.out;
  EXPECT_EQ(std::stod(weather[0][3]), 0.0) << "the refused SET,WEATHER changed nothing";
  EXPECT_EQ(lines_with(r.out, "$PZEN,ATT").size(), 2u) << r.out;
  EXPECT_TRUE(lines_with(r.out, "$PZEN,CAL,DONE").empty());
  EXPECT_FALSE(stored_calibration(flash).has_value());
}

TEST_F(DaemonProcessTest, SigtermStopsAnEndlessRunCleanly) {
  const std::string flash = path("sigterm.flash");
  const pid_t pid = spawn(daemon_args(sim_camera(kSeedUtc, 0, 1.0, 4), flash), "", "sigterm");
  std::this_thread::sleep_for(std::chrono::seconds(2));
  ASSERT_EQ(::kill(pid, SIGTERM), 0);
  const ProcessResult r = wait_for(pid, "sigterm");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("signal 15: stopping"), std::string::npos) << r.err;
}

TEST_F(DaemonProcessTest, UsageErrorsExitWithCode2) {
  EXPECT_EQ(run({"--camera", "sim:utc=2011-12-14T11:53:39Z"}, "", "usage1").exit_code, 2);
  EXPECT_EQ(run({"--bogus"}, "", "usage2").exit_code, 2);
  const ProcessResult r =
      run({"--flash", "file:" + path("u.flash"), "--set-maintenance-code", "a,b"}, "", "usage3");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("maintenance code"), std::string::npos) << r.err;
  const ProcessResult bad_sim =
      run(daemon_args("sim:utc=2011-12-14T11:53:39Z,colour=red", path("u.flash")), "", "usage4");
  EXPECT_EQ(bad_sim.exit_code, 3);
  EXPECT_NE(bad_sim.err.find("colour=red"), std::string::npos) << bad_sim.err;
}

// A replay source the file system refuses is logged with the call, the path and the errno
// (hal's replay camera through Camera::last_error_detail), never as "no files".
TEST_F(DaemonProcessTest, AReplayDirectoryErrorIsLoggedWithItsErrno) {
  const std::string file = path("not_a_folder.fits");
  std::ofstream(file) << "SIMPLE";
  const std::string through_file = file + "/frames";
  const ProcessResult r =
      run(daemon_args("replay:" + through_file, path("r.flash")), "", "replay_errno");
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.err.find("stat " + through_file + ": Not a directory (ENOTDIR)"), std::string::npos)
      << r.err;
  EXPECT_EQ(r.err.find("no .fits"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace zenith::firmware::daemon::test
