// The daemon's lost-in-space fallback: on the simulated sky, with no usable attitude prior (a
// tilted base and no INS, or an INS that is wrong by 180 deg of heading and 10 deg of pitch),
// tracking and the prior search fail and the pattern database still gives the right attitude,
// with no heap allocation; without the database the same frames give no attitude and a level
// base works as before; zenithd says at start-up whether lost in space is on.
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>

#include "firmware/daemon/daemon.h"
#include "firmware/daemon/sim_spec.h"
#include "firmware/sim/sky_scene_provider.h"
#include "hal/clock/monotonic/monotonic_clock.h"
#include "hal/serial/termios/termios_serial_port.h"
#include "tests/firmware/daemon_test_support.h"
#include "tests/support/heap_counter.h"

namespace zenith::firmware::daemon::test {
namespace {

// A read-only mapping of a file for the test's life (the database is tens of MB).
class Mapping {
 public:
  explicit Mapping(const char* path) {
    const int fd = ::open(path, O_RDONLY | O_CLOEXEC);
    struct stat info {};
    if (fd < 0 || ::fstat(fd, &info) != 0 || info.st_size <= 0) {
      if (fd >= 0) ::close(fd);
      return;
    }
    void* address =
        ::mmap(nullptr, static_cast<std::size_t>(info.st_size), PROT_READ, MAP_PRIVATE, fd, 0);
    ::close(fd);
    if (address == MAP_FAILED) return;
    data_ = static_cast<const std::byte*>(address);
    size_ = static_cast<std::size_t>(info.st_size);
  }
  ~Mapping() {
    if (data_ != nullptr) ::munmap(const_cast<std::byte*>(data_), size_);
  }
  Mapping(const Mapping&) = delete;
  Mapping& operator=(const Mapping&) = delete;
  std::span<const std::byte> bytes() const { return {data_, size_}; }

 private:
  const std::byte* data_ = nullptr;
  std::size_t size_ = 0;
};

// The sky of these tests: a site and time other than the seed's, the truth camera mounted
// nominally (so that the uncalibrated output, the camera's attitude through the nominal
// mounting, is the base's) with its focal length 0.6% long, three frames a second apart.
constexpr const char* kUtc = "2025-03-01T20:00:00.000Z";
constexpr double kSecondsOfDay = 20 * 3600.0;
const std::string kSky =
    "utc=2025-03-01T20:00:00.000Z,lat=-33.9,lon=18.4,height=10,fx=1.006,"
    "fy=1.006,frames=3,interval=1,seed=5";
std::string site_and_time() { return nmea("PZEN,SET,SITE,-33.9,18.4,10"); }

class LostInSpaceDaemon : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto patterns = catalog::PatternDatabaseView::open(patterns_file_.bytes());
    ASSERT_TRUE(patterns.ok()) << ZENITH_PATTERN_FILE;
    patterns_ = *patterns;
    ASSERT_EQ(::pipe(input_), 0);
    ASSERT_EQ(::pipe(output_), 0);
    ASSERT_EQ(::fcntl(output_[0], F_SETFL, O_NONBLOCK), 0);
    serial_ = std::make_unique<hal::StdioSerialPort>(input_[0], output_[1]);
  }
  void TearDown() override {
    if (daemon_) daemon_->stop();
    for (int fd : {input_[0], input_[1], output_[0], output_[1]}) ::close(fd);
  }

  // The daemon on the sky `options`, with the pattern database or without; `input` is on the
  // serial line before the first frame. Returns the $PZEN,ATT sentences of all frames.
  std::vector<std::vector<std::string>> run(const std::string& options, bool with_patterns,
                                            const std::string& input) {
    SimSpec spec;
    std::string_view bad;
    EXPECT_TRUE(parse_sim_spec(options, spec, bad).ok()) << bad;
    scene_ = std::make_unique<SkySceneProvider>(catalog_, spec.sky);
    camera_ = std::make_unique<hal::sim::SimCamera>(spec.camera, *scene_);
    daemon_ = std::make_unique<Daemon>(catalog_, *camera_, *serial_, flash_.flash(), clock_,
                                       DaemonConfig{}, with_patterns ? &patterns_ : nullptr);
    EXPECT_TRUE(daemon_->start().ok());
    EXPECT_EQ(::write(input_[1], input.data(), input.size()), static_cast<ssize_t>(input.size()));
    std::string out;
    char buffer[4096];
    // The steady state allocates nothing: the frames' steps are counted, in every build type
    // (tests/support/heap_counter.h; the collecting of the output here allocates, outside).
    EXPECT_TRUE(test_heap::counts_allocations());
    std::size_t step_allocations = 0;
    for (int frame = 0; frame < 4; ++frame) {
      const std::size_t before = test_heap::allocation_count();
      const StepOutcome outcome = daemon_->step();
      step_allocations += test_heap::allocation_count() - before;
      if (outcome != StepOutcome::kContinue) break;
      ssize_t n = 0;
      while ((n = ::read(output_[0], buffer, sizeof buffer)) > 0) out.append(buffer, n);
    }
    EXPECT_EQ(step_allocations, 0u) << "heap allocations in the daemon's frames";
    return lines_with(out, "$PZEN,ATT");
  }

  DefaultCatalog default_catalog_;
  const catalog::CatalogView& catalog_ = default_catalog_.view();
  Mapping patterns_file_{ZENITH_PATTERN_FILE};
  catalog::PatternDatabaseView patterns_;
  int input_[2] = {-1, -1};
  int output_[2] = {-1, -1};
  std::unique_ptr<hal::StdioSerialPort> serial_;
  TempFileFlash flash_{"lost_in_space_daemon"};
  hal::MonotonicClock clock_;
  std::unique_ptr<SkySceneProvider> scene_;
  std::unique_ptr<hal::Camera> camera_;
  std::unique_ptr<Daemon> daemon_;
};

// One uncalibrated $PZEN,ATT (status 1: the camera through the nominal mounting, here the
// base's) against the truth. Heading: 3 sigma of its 15" (mostly the rotation about the
// boresight, which a scale error does not turn). Pitch and roll are not held to their noise
// (1-2" at 1 sigma, 0.3" for the 100-135 stars these frames give): the truth camera's focal
// length is 0.6% long and nothing calibrates it, so the fit moves the boresight by 0.6% of the
// offset of the matched stars' centroid from it, set by where the stars fall, not by noise
// (aarch64: up to 5.4", i.e. a 0.25 deg offset). 10" bounds that offset to 0.46 deg, a fifth of
// the field; the calibrated process tests hold pitch and roll to 3.5".
void expect_attitude(const std::vector<std::string>& a, double heading_deg, double pitch_deg,
                     double roll_deg) {
  ASSERT_EQ(a.size(), 12u);
  EXPECT_EQ(a[11], "1");
  const double dh = std::remainder(std::stod(a[3]) - heading_deg, 360.0) * 3600.0;
  const double dp = (std::stod(a[4]) - pitch_deg) * 3600.0;
  const double dr = (std::stod(a[5]) - roll_deg) * 3600.0;
  std::printf("ATT %s: %s stars, error heading %.1f\" pitch %.1f\" roll %.1f\"\n", a[2].c_str(),
              a[9].c_str(), dh, dp, dr);
  EXPECT_LT(std::abs(dh), 45.0);
  EXPECT_LT(std::abs(dp), 10.0);
  EXPECT_LT(std::abs(dr), 10.0);
}

// No INS, SET,BASE left at level: the prior is the zenith, 15 deg from the boresight.
TEST_F(LostInSpaceDaemon, ATiltedBaseWithoutAPriorIsIdentifiedLostInSpace) {
  const auto att = run(kSky + ",heading=150,pitch=12,roll=-9", true, site_and_time());
  ASSERT_EQ(att.size(), 3u);
  for (const auto& a : att) expect_attitude(a, 150.0, 12.0, -9.0);
  EXPECT_EQ(daemon_->counters().lost_in_space, 1u) << "then tracked";
  EXPECT_EQ(daemon_->counters().identification_failures, 0u);
  EXPECT_EQ(daemon_->state(), DaemonState::kTracking);
}

// The INS says heading 330 and pitch 12 where the base is at 150 and 2: heading alone would
// not matter (the prior search does not know the roll about the boresight), the 10 deg of
// pitch put the prior's boresight far outside the field.
TEST_F(LostInSpaceDaemon, AWrongInsAttitudeIsOverruledByLostInSpace) {
  const std::string input = site_and_time() + pashr(kSecondsOfDay, 330.0, 12.0, 1.0);
  const auto att = run(kSky + ",heading=150,pitch=2,roll=1", true, input);
  ASSERT_EQ(att.size(), 3u);
  for (const auto& a : att) expect_attitude(a, 150.0, 2.0, 1.0);
  EXPECT_EQ(daemon_->counters().lost_in_space, 1u);
}

TEST_F(LostInSpaceDaemon, WithoutTheDatabaseTheSameFramesHaveNoAttitudeAndALevelBaseWorks) {
  const auto tilted = run(kSky + ",heading=150,pitch=12,roll=-9", false, site_and_time());
  ASSERT_EQ(tilted.size(), 3u);
  for (const auto& a : tilted) EXPECT_EQ(a[11], "2") << "no attitude";
  EXPECT_EQ(daemon_->counters().identification_failures, 3u);
  EXPECT_EQ(daemon_->counters().lost_in_space, 0u);
  daemon_->stop();
  const auto level = run(kSky + ",heading=150", false, site_and_time());
  ASSERT_EQ(level.size(), 3u);
  for (const auto& a : level) expect_attitude(a, 150.0, 0.0, 0.0);
}

// zenithd itself: the default database beside the catalog turns lost in space on (said at
// start-up); a catalog folder without one is said too and the daemon runs as before; an
// explicit --patterns that cannot be used is a start-up failure (exit 3).
TEST(LostInSpaceZenithd, SaysAtStartUpWhetherLostInSpaceIsOn) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("lis_zenithd_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir / "bare");
  std::filesystem::create_symlink(ZENITH_CATALOG_FILE, dir / "bare" / "stars.zcat");
  const auto zenithd = [&](const std::string& catalog, const std::string& extra,
                           const std::string& name) {
    // Through the shell (its redirections); in cross builds the emulator runs zenithd.
    std::string command;
    for (const std::string& word : zenithd_command()) command += word + " ";
    command += "--camera sim:" + kSky + ",heading=150,pitch=12,roll=-9" +
               " --serial stdio --flash file:" + (dir / (name + ".flash")).string() +
               " --catalog " + catalog + extra + " < /dev/null > " +
               (dir / (name + ".out")).string() + " 2> " + (dir / (name + ".err")).string();
    const int status = std::system(command.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  };
  // No serial input (the attitude itself is checked in process above): the start-up message,
  // the frames run and the exit status.
  EXPECT_EQ(zenithd(ZENITH_CATALOG_FILE, "", "default"), 0);
  const std::string with = read_text((dir / "default.err").string());
  EXPECT_NE(with.find("(lost in space on)"), std::string::npos) << with;
  EXPECT_EQ(zenithd((dir / "bare" / "stars.zcat").string(), "", "bare"), 0);
  const std::string without = read_text((dir / "bare.err").string());
  EXPECT_NE(without.find("lost-in-space identification is off"), std::string::npos) << without;
  EXPECT_NE(without.find("frames 3"), std::string::npos) << without;
  EXPECT_EQ(
      zenithd(ZENITH_CATALOG_FILE, " --patterns " + (dir / "missing.zpat").string(), "missing"), 3);
  const std::string missing = read_text((dir / "missing.err").string());
  EXPECT_NE(missing.find("missing.zpat"), std::string::npos) << missing;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace zenith::firmware::daemon::test
