// Zero heap allocations per frame: the daemon's main loop on the simulated sky, with every
// C allocation call of the statically linked code and every operator new of the program counted
// (tests/support/heap_counter.h). After start-up, N frames and then N more frames (with a
// calibration solved and stored, and commands answered) must not allocate at all.
#include <Eigen/Core>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <fcntl.h>
#include <unistd.h>

#include "firmware/daemon/daemon.h"
#include "firmware/daemon/sim_spec.h"
#include "firmware/sim/sky_scene_provider.h"
#include "hal/clock/monotonic/monotonic_clock.h"
#include "hal/flash/file/file_flash.h"
#include "hal/serial/termios/termios_serial_port.h"
#include "tests/firmware/daemon_test_support.h"
#include "tests/support/heap_counter.h"

namespace zenith::firmware::daemon::test {
namespace {

TEST(DaemonHeap, NoAllocationAfterStartUp) {
  const std::vector<std::byte> image = read_catalog_image();
  auto opened = catalog::CatalogView::open(image);
  ASSERT_TRUE(opened.ok());
  const catalog::CatalogView catalog = *opened;

  int input[2];
  int output[2];
  ASSERT_EQ(::pipe(input), 0);
  ASSERT_EQ(::pipe(output), 0);
  ASSERT_EQ(::fcntl(output[0], F_SETFL, O_NONBLOCK), 0);
  hal::StdioSerialPort serial(input[0], output[1]);
  const std::string flash_path = (std::filesystem::temp_directory_path() /
                                  ("daemon_heap_" + std::to_string(::getpid()) + ".flash"))
                                     .string();
  std::filesystem::remove(flash_path);
  hal::FileFlash flash;
  ASSERT_EQ(flash.open(flash_path.c_str(), 512 * 1024, 64 * 1024), hal::HalError::kNone);
  {
    store::CalibrationStore store(flash);
    ASSERT_TRUE(store.mount().ok());
    const std::array<std::byte, 16> salt{};
    ASSERT_TRUE(store.save_maintenance_key(protocol::make_maintenance_key("abcd", salt)).ok());
  }
  SimSpec spec;
  std::string_view bad;
  ASSERT_TRUE(parse_sim_spec(sim_camera(kSeedUtc, 0, 60.0, 5).substr(4), spec, bad).ok());
  const hal::MonotonicClock clock;
  auto scene = std::make_unique<SkySceneProvider>(catalog, spec.sky);
  auto camera = std::make_unique<hal::sim::SimCamera>(spec.camera, *scene);
  auto daemon = std::make_unique<Daemon>(catalog, *camera, serial, flash, clock, DaemonConfig{});
  ASSERT_TRUE(daemon->start().ok());
  // The commands of the second half, prepared before counting (the strings allocate).
  const std::string commands = nmea("PZEN,UNLOCK,abcd") + nmea("PZEN,CAL,FACTORY,14,2,0") +
                               nmea("PZEN,CAL,STATUS") + nmea("PZEN,SET,OUTPUT,ATT,HDT,PASHR");
  const std::string later = nmea("PZEN,CAL,GET") + nmea("PZEN,GET,SITE");
  const std::string setup = site_commands();
  ASSERT_EQ(::write(input[1], setup.data(), setup.size()), static_cast<ssize_t>(setup.size()));
  std::array<char, 65536> sink{};
  const auto drain = [&] {
    while (::read(output[0], sink.data(), sink.size()) > 0) {
    }
  };

  constexpr int kFrames = 3;
  const std::size_t at_start = test_heap::allocation_count();
  Eigen::internal::set_is_malloc_allowed(false);
  for (int i = 0; i < kFrames; ++i) {
    ASSERT_EQ(daemon->step(), StepOutcome::kContinue);
    drain();
  }
  const std::size_t after_n = test_heap::allocation_count();
  ASSERT_EQ(::write(input[1], commands.data(), commands.size()),
            static_cast<ssize_t>(commands.size()));
  for (int i = 0; i < kFrames; ++i) {
    ASSERT_EQ(daemon->step(), StepOutcome::kContinue);
    if (i == 1) {
      ASSERT_EQ(::write(input[1], later.data(), later.size()), static_cast<ssize_t>(later.size()));
    }
    drain();
  }
  const std::size_t after_2n = test_heap::allocation_count();
  Eigen::internal::set_is_malloc_allowed(true);

  EXPECT_EQ(daemon->counters().calibrations_stored, 1u) << "the calibration ran in the window";
  EXPECT_EQ(daemon->counters().attitudes, 2u * kFrames);
  std::printf("allocations: start-up -> %d frames: %zu, %d -> %d frames: %zu\n", kFrames,
              after_n - at_start, kFrames, 2 * kFrames, after_2n - after_n);
  // The counter sees the allocations of this binary and of the libraries linked into it.
  EXPECT_TRUE(test_heap::counts_allocations());
  EXPECT_EQ(after_n, at_start);
  EXPECT_EQ(after_2n, after_n);
  daemon->stop();
  for (int fd : {input[0], input[1], output[0], output[1]}) ::close(fd);
  std::filesystem::remove(flash_path);
}

}  // namespace
}  // namespace zenith::firmware::daemon::test
