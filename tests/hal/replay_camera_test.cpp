#include "hal/camera/replay/replay_camera.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "hal/camera_spec.h"
#include "tests/hal/temp_dir.h"
#include "tests/support/heap_counter.h"

namespace zenith::hal {
namespace {

constexpr std::uint32_t kWidthPx = 32;
constexpr std::uint32_t kHeightPx = 16;

// Writes a 16-bit frame whose pixels all equal `value`, as FITS (with a time) or PGM.
void write_frame(const std::string& path, std::uint16_t value, bool fits, std::int64_t utc_ns) {
  std::vector<std::uint16_t> samples(kWidthPx * kHeightPx, value);
  FrameView frame;
  frame.width_px = kWidthPx;
  frame.height_px = kHeightPx;
  frame.format = PixelFormat::kMono16;
  frame.significant_bits = 12;
  frame.stride_bytes = kWidthPx * 2;
  frame.data = std::as_bytes(std::span(samples));
  frame.has_utc = true;
  frame.utc_mid_unix_ns = utc_ns;
  frame.exposure_us = 100'000;
  ASSERT_EQ(fits ? write_fits(path.c_str(), frame) : write_pgm(path.c_str(), frame),
            HalError::kNone);
}

std::uint16_t first_sample(const FrameView& frame) {
  std::uint16_t value = 0;
  std::memcpy(&value, frame.data.data(), 2);
  return value;
}

constexpr std::int64_t kT0Ns = 1'700'000'000'000'000'000;
constexpr std::int64_t kSpacingNs = 2'500'000'000;

TEST(ReplayCamera, PlaysADirectoryInNameOrderWithItsTimes) {
  TempDir dir;
  write_frame(dir.path() + "/frame_002.fits", 2, true, kT0Ns + 2 * kSpacingNs);
  write_frame(dir.path() + "/frame_000.FITS", 0, true, kT0Ns);
  write_frame(dir.path() + "/frame_001.fits", 1, true, kT0Ns + kSpacingNs);
  std::ofstream(dir.path() + "/frame_001.json") << "{}";  // simulator truth: not a frame

  ReplayCamera camera(dir.path());
  ASSERT_EQ(camera.start(), HalError::kNone) << camera.last_error_detail();
  ASSERT_EQ(camera.frame_count(), 3u);
  FrameView frame;
  std::int64_t first_monotonic_ns = 0;
  for (std::uint16_t i = 0; i < 3; ++i) {
    ASSERT_EQ(camera.next_frame(frame, 0), HalError::kNone) << camera.last_error_detail();
    EXPECT_EQ(first_sample(frame), i);
    EXPECT_EQ(frame.sequence, i);
    EXPECT_EQ(frame.width_px, kWidthPx);
    EXPECT_EQ(frame.format, PixelFormat::kMono16);
    ASSERT_TRUE(frame.has_utc);
    EXPECT_EQ(frame.utc_mid_unix_ns, kT0Ns + i * kSpacingNs);
    EXPECT_EQ(frame.exposure_us, 100'000u);
    if (i == 0) first_monotonic_ns = frame.monotonic_mid_ns;
    EXPECT_EQ(frame.monotonic_mid_ns - first_monotonic_ns, i * kSpacingNs);
    camera.release_frame();
  }
  EXPECT_EQ(camera.next_frame(frame, 0), HalError::kEndOfStream);
  EXPECT_EQ(camera.next_frame(frame, 0), HalError::kEndOfStream);
  EXPECT_EQ(camera.set_exposure_us(1000), HalError::kUnsupported);
  camera.stop();
}

TEST(ReplayCamera, PlaysACommaListAndSkipsPastABadFile) {
  TempDir dir;
  const std::string a = dir.path() + "/b.pgm";
  const std::string bad = dir.path() + "/bad.fits";
  const std::string c = dir.path() + "/a.pgm";
  write_frame(a, 7, false, 0);
  std::ofstream(bad) << "SIMPLE  = not really";
  write_frame(c, 9, false, 0);
  for (const ReplayMode mode : {ReplayMode::kStream, ReplayMode::kPreload}) {
    ReplayCamera camera(a + "," + bad + "," + c, mode);
    ASSERT_EQ(camera.start(), HalError::kNone);
    EXPECT_EQ(camera.preloaded(), mode == ReplayMode::kPreload);
    FrameView frame;
    ASSERT_EQ(camera.next_frame(frame, 0), HalError::kNone);
    EXPECT_EQ(first_sample(frame), 7);
    EXPECT_FALSE(frame.has_utc);
    EXPECT_EQ(frame.significant_bits, 12);
    EXPECT_EQ(camera.next_frame(frame, 0), HalError::kCorrupt);
    EXPECT_STRNE(camera.last_error_detail(), "");
    ASSERT_EQ(camera.next_frame(frame, 0), HalError::kNone);
    EXPECT_EQ(first_sample(frame), 9);
    EXPECT_EQ(frame.sequence, 2u);
    EXPECT_EQ(camera.next_frame(frame, 0), HalError::kEndOfStream);
  }
}

TEST(ReplayCamera, StartErrors) {
  TempDir dir;
  EXPECT_EQ(ReplayCamera(dir.path()).start(), HalError::kNotFound);  // no frames in it
  EXPECT_EQ(ReplayCamera(dir.path() + "/none.fits").start(), HalError::kNotFound);
  EXPECT_EQ(ReplayCamera("").start(), HalError::kInvalidArgument);
  write_frame(dir.path() + "/a.pgm", 1, false, 0);
  EXPECT_EQ(ReplayCamera(dir.path() + "/a.pgm,").start(), HalError::kInvalidArgument);
  FrameView frame;
  ReplayCamera not_started(dir.path());
  EXPECT_EQ(not_started.next_frame(frame, 0), HalError::kInvalidArgument);
}

// The file system's answers that fail, through the seam: a directory whose second entry
// readdir cannot give (EOVERFLOW: 64-bit inode numbers in a 32-bit off_t build) and a
// frame file whose status cannot be read (EIO), each over the real directory.
struct FailingFileSystem {
  static inline int fail_readdir_after = -1;  // entries given before readdir fails
  static inline int entries_given = 0;
  static inline std::string failing_stat_path;

  static int next_entry(void* directory, const char*& name) {
    if (fail_readdir_after >= 0 && entries_given++ >= fail_readdir_after) return EOVERFLOW;
    return system_replay_file_system().next_entry(directory, name);
  }
  static int path_status(const char* path, ReplayPathKind& kind, std::uint64_t& size_bytes) {
    if (path == failing_stat_path) return EIO;
    return system_replay_file_system().path_status(path, kind, size_bytes);
  }
  static ReplayFileSystem seam() {
    ReplayFileSystem file_system = system_replay_file_system();
    file_system.next_entry = next_entry;
    file_system.path_status = path_status;
    return file_system;
  }
};

TEST(ReplayCamera, DirectoryErrorsAreReportedWithTheirErrnoNeverAsNoFiles) {
  TempDir dir;
  for (const char* name : {"/a.pgm", "/b.pgm", "/c.pgm"}) {
    write_frame(dir.path() + name, 1, false, 0);
  }
  const ReplayFileSystem seam = FailingFileSystem::seam();

  FailingFileSystem::fail_readdir_after = 1;
  FailingFileSystem::entries_given = 0;
  ReplayCamera listing(dir.path(), ReplayMode::kAuto, seam);
  EXPECT_EQ(listing.start(), HalError::kIo);
  const std::string listing_detail = listing.last_error_detail();
  EXPECT_NE(listing_detail.find("readdir " + dir.path()), std::string::npos) << listing_detail;
  EXPECT_NE(listing_detail.find(std::strerror(EOVERFLOW)), std::string::npos) << listing_detail;
  EXPECT_NE(listing_detail.find("(EOVERFLOW)"), std::string::npos) << listing_detail;
  EXPECT_EQ(listing_detail.find("no "), std::string::npos) << listing_detail;

  FailingFileSystem::fail_readdir_after = -1;
  FailingFileSystem::failing_stat_path = dir.path() + "/b.pgm";
  ReplayCamera status(dir.path(), ReplayMode::kAuto, seam);
  EXPECT_EQ(status.start(), HalError::kIo);
  EXPECT_STREQ(status.last_error_detail(),
               ("stat " + dir.path() + "/b.pgm: " + std::strerror(EIO) + " (EIO)").c_str());
  FailingFileSystem::failing_stat_path.clear();
  ReplayCamera healthy(dir.path(), ReplayMode::kAuto, seam);
  ASSERT_EQ(healthy.start(), HalError::kNone) << healthy.last_error_detail();
  EXPECT_EQ(healthy.frame_count(), 3u);

  // The real file system: a path through a regular file, and a symbolic link loop.
  const std::string through_file = dir.path() + "/a.pgm/frames";
  ReplayCamera not_directory(through_file);
  EXPECT_EQ(not_directory.start(), HalError::kIo);
  EXPECT_NE(std::string(not_directory.last_error_detail()).find("(ENOTDIR)"), std::string::npos)
      << not_directory.last_error_detail();
  const std::string loop = dir.path() + "/loop";
  ASSERT_EQ(::symlink(loop.c_str(), loop.c_str()), 0);
  ReplayCamera looping(loop + "," + dir.path() + "/a.pgm");
  EXPECT_EQ(looping.start(), HalError::kIo);
  EXPECT_STREQ(looping.last_error_detail(),
               ("stat " + loop + ": " + std::strerror(ELOOP) + " (ELOOP)").c_str());
  // The daemon logs a camera's detail through the Camera interface.
  const Camera& camera = looping;
  EXPECT_STREQ(camera.last_error_detail(), looping.last_error_detail());
}

TEST(ReplayCamera, StreamedPgmReplayAllocatesNothingPerFrame) {
  TempDir dir;
  for (int i = 0; i < 20; ++i) {
    write_frame(dir.path() + "/f" + std::to_string(10 + i) + ".pgm", static_cast<std::uint16_t>(i),
                false, 0);
  }
  ReplayCamera camera(dir.path(), ReplayMode::kStream);
  ASSERT_EQ(camera.start(), HalError::kNone);
  EXPECT_FALSE(camera.preloaded());
  FrameView frame;
  const std::size_t before = test_heap::allocation_count();
  int frames = 0;
  while (camera.next_frame(frame, 0) == HalError::kNone) {
    EXPECT_EQ(first_sample(frame), frames);
    ++frames;
    camera.release_frame();
  }
  EXPECT_EQ(frames, 20);
  EXPECT_EQ(test_heap::allocation_count(), before);
}

TEST(ReplayCamera, PreloadedFramesNeedNoFilesAfterStart) {
  TempDir dir;
  const std::string a = dir.path() + "/a.fits";
  const std::string bad = dir.path() + "/b.fits";
  const std::string c = dir.path() + "/c.fits";
  write_frame(a, 3, true, kT0Ns);
  std::ofstream(bad) << "SIMPLE  = not really";
  write_frame(c, 4, true, kT0Ns + kSpacingNs);
  ReplayCamera camera(dir.path());  // kAuto: three small files are preloaded
  ASSERT_EQ(camera.start(), HalError::kNone);
  EXPECT_TRUE(camera.preloaded());
  for (const std::string& path : {a, bad, c}) std::remove(path.c_str());

  FrameView frame;
  const std::size_t before = test_heap::allocation_count();
  ASSERT_EQ(camera.next_frame(frame, 0), HalError::kNone);
  EXPECT_EQ(first_sample(frame), 3);
  EXPECT_EQ(frame.utc_mid_unix_ns, kT0Ns);
  EXPECT_EQ(camera.next_frame(frame, 0), HalError::kCorrupt);  // at its place in the order
  EXPECT_STRNE(camera.last_error_detail(), "");
  ASSERT_EQ(camera.next_frame(frame, 0), HalError::kNone);
  EXPECT_EQ(first_sample(frame), 4);
  EXPECT_EQ(frame.sequence, 2u);
  EXPECT_EQ(frame.utc_mid_unix_ns, kT0Ns + kSpacingNs);
  EXPECT_EQ(camera.next_frame(frame, 0), HalError::kEndOfStream);
  EXPECT_EQ(test_heap::allocation_count(), before);
}

TEST(CameraSpec, ParsesEveryKind) {
  CameraSpec spec;
  ASSERT_EQ(parse_camera_spec("replay:/data/a.fits,/data/b.fits", spec), HalError::kNone);
  EXPECT_EQ(spec.kind, CameraKind::kReplay);
  EXPECT_EQ(spec.argument, "/data/a.fits,/data/b.fits");
  ASSERT_EQ(parse_camera_spec("v4l2:/dev/video2", spec), HalError::kNone);
  EXPECT_EQ(spec.kind, CameraKind::kV4l2);
  EXPECT_EQ(spec.argument, "/dev/video2");
  ASSERT_EQ(parse_camera_spec("usb:1D50:60a1", spec), HalError::kNone);
  EXPECT_EQ(spec.kind, CameraKind::kUsb);
  EXPECT_EQ(spec.usb_vendor_id, 0x1d50);
  EXPECT_EQ(spec.usb_product_id, 0x60a1);
  ASSERT_EQ(parse_camera_spec("sim", spec), HalError::kNone);
  EXPECT_EQ(spec.kind, CameraKind::kSim);
  EXPECT_TRUE(spec.argument.empty());
  ASSERT_EQ(parse_camera_spec("sim:seed=4", spec), HalError::kNone);
  EXPECT_EQ(spec.argument, "seed=4");
  EXPECT_STREQ(to_string(spec.kind), "sim");
  for (const char* bad : {"", "replay", "replay:", "v4l2:", "usb:1d50", "usb:1d50:", "usb:12345:1",
                          "usb:xy:12", "gige:10.0.0.1"}) {
    EXPECT_EQ(parse_camera_spec(bad, spec), HalError::kInvalidArgument) << bad;
  }
}

}  // namespace
}  // namespace zenith::hal
