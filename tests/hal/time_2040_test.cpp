// Times past 2038-01-19 (where a 32-bit time_t ends) through the hal on every target, armhf
// included: clock readings, ISO 8601 frame times, FITS DATE-OBS/DATE-AVG, the replay and sim
// cameras' frame times, and a frame file's own modification time.
#include <fcntl.h>
#include <fitsio.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <time.h>

#include <array>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "hal/camera/replay/replay_camera.h"
#include "hal/camera/sim/sim_camera.h"
#include "hal/clock.h"
#include "hal/frame_file/frame_file.h"
#include "tests/hal/temp_dir.h"

namespace zenith::hal {
namespace {

// 2040-01-01T00:00:00Z: 25567 days since 1970 (70 years, 17 of them leap years).
constexpr std::int64_t k2040Seconds = 2'208'988'800;
constexpr std::int64_t k2040Ns = k2040Seconds * 1'000'000'000;
constexpr std::int64_t kSpacingNs = 2'500'000'000;

FrameView small_frame(std::vector<std::uint16_t>& samples, std::int64_t utc_mid_ns) {
  FrameView frame;
  frame.width_px = 16;
  frame.height_px = 8;
  frame.format = PixelFormat::kMono16;
  frame.significant_bits = 12;
  frame.stride_bytes = 32;
  samples.assign(16 * 8, 100);
  frame.data = std::as_bytes(std::span(samples));
  frame.has_utc = true;
  frame.utc_mid_unix_ns = utc_mid_ns;
  frame.exposure_us = 200'000;
  return frame;
}

TEST(Time2040, TheTargetsTimeAndOffsetTypesAre64Bit) {
  EXPECT_EQ(sizeof(time_t), 8u);
  EXPECT_EQ(sizeof(off_t), 8u);
}

TEST(Time2040, ClockReadingsAndIsoTimesRoundTrip) {
  timespec reading{};
  reading.tv_sec = static_cast<time_t>(k2040Seconds);
  reading.tv_nsec = 5;
  EXPECT_EQ(timespec_ns(reading), k2040Ns + 5);
  // The realtime clock of this machine, read the way the hal reads clocks: after 2026.
  timespec now{};
  ASSERT_EQ(::clock_gettime(CLOCK_REALTIME, &now), 0);
  std::int64_t year_2026_ns = 0;
  ASSERT_EQ(parse_iso_utc("2026-01-01T00:00:00Z", year_2026_ns), HalError::kNone);
  EXPECT_GT(timespec_ns(now), year_2026_ns);

  std::int64_t parsed_ns = 0;
  ASSERT_EQ(parse_iso_utc("2040-01-01T00:00:00Z", parsed_ns), HalError::kNone);
  EXPECT_EQ(parsed_ns, k2040Ns);
  std::array<char, kIsoUtcCapacity> iso{};
  ASSERT_EQ(format_iso_utc(k2040Ns, iso), HalError::kNone);
  EXPECT_STREQ(iso.data(), "2040-01-01T00:00:00.000000Z");
}

TEST(Time2040, FitsDateKeywordsRoundTrip) {
  TempDir dir;
  const std::string file = dir.path() + "/2040.fits";
  std::vector<std::uint16_t> samples;
  ASSERT_EQ(write_fits(file.c_str(), small_frame(samples, k2040Ns)), HalError::kNone);

  fitsfile* fits = nullptr;
  int status = 0;
  ASSERT_EQ(fits_open_diskfile(&fits, file.c_str(), READONLY, &status), 0);
  char date_obs[FLEN_VALUE] = {};
  char date_avg[FLEN_VALUE] = {};
  fits_read_key(fits, TSTRING, "DATE-OBS", date_obs, nullptr, &status);
  fits_read_key(fits, TSTRING, "DATE-AVG", date_avg, nullptr, &status);
  fits_close_file(fits, &status);
  ASSERT_EQ(status, 0);
  EXPECT_STREQ(date_obs, "2039-12-31T23:59:59.900000");  // the start: 0.1 s before the middle
  EXPECT_STREQ(date_avg, "2040-01-01T00:00:00.000000");

  std::vector<std::byte> pixels(kFrameFileCapacityBytes);
  FrameFileInfo info;
  ASSERT_EQ(read_frame_file(file.c_str(), pixels, info), HalError::kNone) << info.error_detail;
  ASSERT_TRUE(info.has_utc);
  EXPECT_EQ(info.utc_mid_unix_ns, k2040Ns);
  EXPECT_STREQ(info.utc_mid_iso.data(), "2040-01-01T00:00:00.000000Z");
}

TEST(Time2040, ReplayedFramesKeepTheirTimesAndSpacing) {
  TempDir dir;
  std::vector<std::uint16_t> samples;
  for (int i = 0; i < 2; ++i) {
    const std::string file = dir.path() + "/f" + std::to_string(i) + ".fits";
    ASSERT_EQ(write_fits(file.c_str(), small_frame(samples, k2040Ns + i * kSpacingNs)),
              HalError::kNone);
  }
  ReplayCamera camera(dir.path());
  ASSERT_EQ(camera.start(), HalError::kNone) << camera.last_error_detail();
  FrameView first;
  ASSERT_EQ(camera.next_frame(first, 0), HalError::kNone) << camera.last_error_detail();
  EXPECT_EQ(first.utc_mid_unix_ns, k2040Ns);
  const std::int64_t first_monotonic_ns = first.monotonic_mid_ns;
  FrameView second;
  ASSERT_EQ(camera.next_frame(second, 0), HalError::kNone) << camera.last_error_detail();
  EXPECT_EQ(second.utc_mid_unix_ns, k2040Ns + kSpacingNs);
  EXPECT_EQ(second.monotonic_mid_ns - first_monotonic_ns, kSpacingNs);
}

// A provider of empty skies: only the times are looked at.
class EmptySky final : public sim::SceneProvider {
 public:
  HalError fill_scene(std::uint64_t /*frame_index*/, std::int64_t utc_mid_unix_ns,
                      double /*exposure_s*/, sim::Scene& /*scene*/) override {
    last_utc_ns = utc_mid_unix_ns;
    return HalError::kNone;
  }
  std::int64_t last_utc_ns = 0;
};

TEST(Time2040, SimulatedFramesCarryTheirUtc) {
  sim::SimCameraConfig config;
  config.render.width_px = 32;
  config.render.height_px = 16;
  config.start_utc_unix_ns = k2040Ns;
  config.frame_interval_ns = kSpacingNs;
  config.frame_count = 2;
  EmptySky sky;
  sim::SimCamera camera(config, sky);
  ASSERT_EQ(camera.start(), HalError::kNone);
  FrameView frame;
  for (std::int64_t k = 0; k < 2; ++k) {
    ASSERT_EQ(camera.next_frame(frame, 0), HalError::kNone);
    EXPECT_EQ(frame.utc_mid_unix_ns, k2040Ns + k * kSpacingNs);
    EXPECT_EQ(sky.last_utc_ns, k2040Ns + k * kSpacingNs);
    camera.release_frame();
  }
}

TEST(Time2040, AFrameFilesModificationTimeRoundTrips) {
  TempDir dir;
  const std::string file = dir.path() + "/2040.fits";
  std::vector<std::uint16_t> samples;
  ASSERT_EQ(write_fits(file.c_str(), small_frame(samples, k2040Ns)), HalError::kNone);
  const std::array<timespec, 2> times = {timespec{static_cast<time_t>(k2040Seconds), 0},
                                         timespec{static_cast<time_t>(k2040Seconds), 0}};
  ASSERT_EQ(::utimensat(AT_FDCWD, file.c_str(), times.data(), 0), 0) << std::strerror(errno);
  struct stat status {};
  ASSERT_EQ(::stat(file.c_str(), &status), 0) << std::strerror(errno);
  EXPECT_EQ(std::int64_t{status.st_mtim.tv_sec}, k2040Seconds);
}

}  // namespace
}  // namespace zenith::hal
