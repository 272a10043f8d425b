// Zero heap allocations per frame: the daemon's main loop on the simulated sky, with every
// malloc/calloc/realloc of the statically linked code (linker --wrap) and every operator new of
// the program counted. After start-up, N frames and then N more frames (with a calibration
// solved and stored, and commands answered) must not allocate at all. Its own test binary: the
// counting replaces the global allocation functions.
#include <Eigen/Core>
#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <new>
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

namespace {
std::atomic<long> g_allocations{0};
// Where the probe allocations go, so that the optimiser cannot elide them.
void* volatile g_probe = nullptr;
}  // namespace

extern "C" {
void* __real_malloc(std::size_t bytes);
void* __real_calloc(std::size_t count, std::size_t bytes);
void* __real_realloc(void* pointer, std::size_t bytes);
void* __wrap_malloc(std::size_t bytes) {
  ++g_allocations;
  return __real_malloc(bytes);
}
void* __wrap_calloc(std::size_t count, std::size_t bytes) {
  ++g_allocations;
  return __real_calloc(count, bytes);
}
void* __wrap_realloc(void* pointer, std::size_t bytes) {
  ++g_allocations;
  return __real_realloc(pointer, bytes);
}
}

void* operator new(std::size_t bytes) {
  ++g_allocations;
  if (void* p = __real_malloc(bytes == 0 ? 1 : bytes)) return p;
  std::abort();
}
void* operator new[](std::size_t bytes) { return operator new(bytes); }
void* operator new(std::size_t bytes, const std::nothrow_t&) noexcept {
  ++g_allocations;
  return __real_malloc(bytes == 0 ? 1 : bytes);
}
void* operator new[](std::size_t bytes, const std::nothrow_t& tag) noexcept {
  return operator new(bytes, tag);
}
// The replaced operator new allocates with malloc, so free is its match; GCC cannot see that
// once the two are inlined into one caller.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void operator delete(void* pointer) noexcept { std::free(pointer); }
void operator delete[](void* pointer) noexcept { std::free(pointer); }
void operator delete(void* pointer, std::size_t) noexcept { std::free(pointer); }
void operator delete[](void* pointer, std::size_t) noexcept { std::free(pointer); }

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
  const long at_start = g_allocations.load();
  Eigen::internal::set_is_malloc_allowed(false);
  for (int i = 0; i < kFrames; ++i) {
    ASSERT_EQ(daemon->step(), StepOutcome::kContinue);
    drain();
  }
  const long after_n = g_allocations.load();
  ASSERT_EQ(::write(input[1], commands.data(), commands.size()),
            static_cast<ssize_t>(commands.size()));
  for (int i = 0; i < kFrames; ++i) {
    ASSERT_EQ(daemon->step(), StepOutcome::kContinue);
    if (i == 1) {
      ASSERT_EQ(::write(input[1], later.data(), later.size()), static_cast<ssize_t>(later.size()));
    }
    drain();
  }
  const long after_2n = g_allocations.load();
  Eigen::internal::set_is_malloc_allowed(true);

  EXPECT_EQ(daemon->counters().calibrations_stored, 1u) << "the calibration ran in the window";
  EXPECT_EQ(daemon->counters().attitudes, 2u * kFrames);
  std::printf("allocations: start-up -> %d frames: %ld, %d -> %d frames: %ld\n", kFrames,
              after_n - at_start, kFrames, 2 * kFrames, after_2n - after_n);
  // The counter sees the allocations of this binary and of the libraries linked into it.
  const long before_probe = g_allocations.load();
  g_probe = new char[64];
  delete[] static_cast<char*>(g_probe);
  g_probe = std::malloc(64);
  std::free(g_probe);
  EXPECT_EQ(g_allocations.load() - before_probe, 2);
  EXPECT_EQ(after_n, at_start);
  EXPECT_EQ(after_2n, after_n);
  daemon->stop();
  for (int fd : {input[0], input[1], output[0], output[1]}) ::close(fd);
  std::filesystem::remove(flash_path);
}

}  // namespace
}  // namespace zenith::firmware::daemon::test
