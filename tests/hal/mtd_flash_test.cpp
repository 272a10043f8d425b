#include "hal/flash/mtd/mtd_flash.h"

#include <fcntl.h>
#include <glob.h>
#include <gtest/gtest.h>
#include <mtd/mtd-abi.h>
#include <sys/ioctl.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace zenith::hal {
namespace {

constexpr int kFakeFd = 7;
constexpr std::uint32_t kBlockBytes = 1024;

// A scripted NOR device behind the MTD syscall seam.
struct FakeMtd {
  std::uint8_t type = MTD_NORFLASH;
  std::uint32_t flags = MTD_WRITEABLE | MTD_BIT_WRITEABLE;
  std::uint32_t write_size = 1;
  std::vector<std::byte> cells = std::vector<std::byte>(8 * kBlockBytes, std::byte{0xFF});
  std::vector<bool> locked = std::vector<bool>(8, false);
  std::string opened_path;
  int open_flags = -1;
  int open_error = 0;
  int next_io_error = 0;      // returned (negated) by the next pread/pwrite, then cleared
  std::size_t max_chunk = 0;  // when set, pread/pwrite transfer at most this many bytes
  int closes = 0;
  std::vector<unsigned long> ioctls;
  std::vector<erase_info_user> ranges;
};
FakeMtd* fake = nullptr;

int fake_open(const char* path, int flags) {
  fake->opened_path = path;
  fake->open_flags = flags;
  return fake->open_error != 0 ? -fake->open_error : kFakeFd;
}
int fake_close(int fd) {
  EXPECT_EQ(fd, kFakeFd);
  ++fake->closes;
  return 0;
}
int fake_ioctl(int fd, unsigned long request, void* argument) {
  EXPECT_EQ(fd, kFakeFd);
  fake->ioctls.push_back(request);
  if (request == MEMGETINFO) {
    auto* info = static_cast<mtd_info_user*>(argument);
    *info = mtd_info_user{};
    info->type = fake->type;
    info->flags = fake->flags;
    info->size = static_cast<std::uint32_t>(fake->cells.size());
    info->erasesize = kBlockBytes;
    info->writesize = fake->write_size;
    return 0;
  }
  const auto* range = static_cast<const erase_info_user*>(argument);
  fake->ranges.push_back(*range);
  const std::uint32_t first = range->start / kBlockBytes;
  const std::uint32_t end = (range->start + range->length) / kBlockBytes;
  if (request == MEMERASE) {
    for (std::uint32_t b = first; b < end; ++b) {
      if (fake->locked[b]) return -EPERM;
    }
    std::fill_n(fake->cells.begin() + range->start, range->length, std::byte{0xFF});
    return 0;
  }
  if (request == MEMLOCK || request == MEMUNLOCK) {
    for (std::uint32_t b = first; b < end; ++b) fake->locked[b] = request == MEMLOCK;
    return 0;
  }
  return -ENOTTY;
}
std::size_t chunk(std::size_t bytes) {
  return fake->max_chunk != 0 ? std::min(bytes, fake->max_chunk) : bytes;
}
long take_error() {
  const int error = fake->next_io_error;
  fake->next_io_error = 0;
  return -error;
}
long fake_pread(int, void* buffer, std::size_t bytes, std::int64_t offset) {
  if (fake->next_io_error != 0) return take_error();
  const std::size_t n = chunk(bytes);
  std::memcpy(buffer, fake->cells.data() + offset, n);
  return static_cast<long>(n);
}
long fake_pwrite(int, const void* buffer, std::size_t bytes, std::int64_t offset) {
  if (fake->next_io_error != 0) return take_error();
  const std::size_t n = chunk(bytes);
  const auto* in = static_cast<const std::byte*>(buffer);
  for (std::size_t i = 0; i < n; ++i) fake->cells[offset + i] &= in[i];
  return static_cast<long>(n);
}
constexpr MtdSyscalls kFakeSyscalls{fake_open, fake_close, fake_ioctl, fake_pread, fake_pwrite};

class MtdFlashSeamTest : public ::testing::Test {
 protected:
  void SetUp() override { fake = &device_; }
  void TearDown() override { fake = nullptr; }
  FakeMtd device_;
};

TEST_F(MtdFlashSeamTest, OpenReadsGeometry) {
  MtdFlash flash(kFakeSyscalls);
  ASSERT_EQ(flash.open("/dev/mtd3"), HalError::kNone);
  EXPECT_EQ(device_.opened_path, "/dev/mtd3");
  EXPECT_EQ(device_.open_flags & O_ACCMODE, O_RDWR);
  ASSERT_EQ(device_.ioctls.size(), 1u);
  EXPECT_EQ(device_.ioctls[0], static_cast<unsigned long>(MEMGETINFO));
  EXPECT_EQ(flash.size_bytes(), 8u * kBlockBytes);
  EXPECT_EQ(flash.erase_block_bytes(), kBlockBytes);
  EXPECT_TRUE(flash.writable());
  flash.close();
  EXPECT_EQ(device_.closes, 1);
}

TEST_F(MtdFlashSeamTest, RefusesNandAndReportsOpenErrors) {
  device_.type = MTD_NANDFLASH;
  MtdFlash flash(kFakeSyscalls);
  EXPECT_EQ(flash.open("/dev/mtd0"), HalError::kUnsupported);
  EXPECT_EQ(device_.closes, 1);
  device_.open_error = EACCES;
  EXPECT_EQ(flash.open("/dev/mtd0"), HalError::kPermission);
  device_.open_error = ENOENT;
  EXPECT_EQ(flash.open("/dev/mtd9"), HalError::kNotFound);
}

TEST_F(MtdFlashSeamTest, EraseProgramReadGoThroughTheSeam) {
  MtdFlash flash(kFakeSyscalls);
  ASSERT_EQ(flash.open("/dev/mtd0"), HalError::kNone);
  const std::array<std::byte, 3> data{std::byte{0x01}, std::byte{0x80}, std::byte{0x7E}};
  device_.max_chunk = 1;  // the driver takes one byte per call: the backend must loop
  ASSERT_EQ(flash.program(kBlockBytes + 2, data), HalError::kNone);
  std::array<std::byte, 3> got{};
  ASSERT_EQ(flash.read(kBlockBytes + 2, got), HalError::kNone);
  EXPECT_EQ(got, data);

  ASSERT_EQ(flash.erase(kBlockBytes, 2 * kBlockBytes), HalError::kNone);
  ASSERT_EQ(device_.ranges.size(), 1u);
  EXPECT_EQ(device_.ranges[0].start, kBlockBytes);
  EXPECT_EQ(device_.ranges[0].length, 2 * kBlockBytes);
  EXPECT_EQ(device_.ioctls.back(), static_cast<unsigned long>(MEMERASE));
  ASSERT_EQ(flash.read(kBlockBytes + 2, got), HalError::kNone);
  EXPECT_EQ(got[0], std::byte{0xFF});
}

TEST_F(MtdFlashSeamTest, LocksAndErrnoConversion) {
  MtdFlash flash(kFakeSyscalls);
  ASSERT_EQ(flash.open("/dev/mtd0"), HalError::kNone);
  ASSERT_EQ(flash.set_locked(0, kBlockBytes, true), HalError::kNone);
  EXPECT_EQ(device_.ioctls.back(), static_cast<unsigned long>(MEMLOCK));
  EXPECT_EQ(flash.erase(0, kBlockBytes), HalError::kPermission);  // EPERM from the driver
  ASSERT_EQ(flash.set_locked(0, kBlockBytes, false), HalError::kNone);
  EXPECT_EQ(device_.ioctls.back(), static_cast<unsigned long>(MEMUNLOCK));
  EXPECT_EQ(flash.erase(0, kBlockBytes), HalError::kNone);

  std::array<std::byte, 4> buffer{};
  device_.next_io_error = EINTR;  // retried transparently
  EXPECT_EQ(flash.read(0, buffer), HalError::kNone);
  device_.next_io_error = EIO;
  EXPECT_EQ(flash.read(0, buffer), HalError::kIo);
  device_.next_io_error = ENODEV;
  EXPECT_EQ(flash.program(0, buffer), HalError::kDeviceLost);
}

TEST_F(MtdFlashSeamTest, RejectsBadRequestsWithoutSystemCalls) {
  device_.write_size = 4;
  MtdFlash flash(kFakeSyscalls);
  ASSERT_EQ(flash.open("/dev/mtd0"), HalError::kNone);
  const std::size_t calls = device_.ioctls.size();
  std::array<std::byte, 4> four{};
  EXPECT_EQ(flash.erase(100, kBlockBytes), HalError::kInvalidArgument);
  EXPECT_EQ(flash.erase(0, 9 * kBlockBytes), HalError::kInvalidArgument);
  EXPECT_EQ(flash.set_locked(0, 1, true), HalError::kInvalidArgument);
  EXPECT_EQ(flash.program(2, four), HalError::kInvalidArgument);  // not write-unit aligned
  EXPECT_EQ(flash.read(8 * kBlockBytes - 2, four), HalError::kInvalidArgument);
  EXPECT_EQ(device_.ioctls.size(), calls);
  EXPECT_EQ(flash.program(4, four), HalError::kNone);

  MtdFlash read_only(kFakeSyscalls);
  ASSERT_EQ(read_only.open("/dev/mtd0", true), HalError::kNone);
  EXPECT_EQ(device_.open_flags & O_ACCMODE, O_RDONLY);
  EXPECT_EQ(read_only.erase(0, kBlockBytes), HalError::kPermission);
  EXPECT_EQ(read_only.program(0, four), HalError::kPermission);
}

// Against the real interface: the first MTD character device, read only (never erased).
TEST(MtdFlashDevice, ReadsGeometryAndFirstBlock) {
  glob_t found{};
  const bool any = ::glob("/dev/mtd[0-9]*", 0, nullptr, &found) == 0;
  std::string device;
  for (std::size_t i = 0; any && i < found.gl_pathc; ++i) {
    const std::string path = found.gl_pathv[i];
    if (path.back() != 'o') {  // not the /dev/mtdNro read-only aliases
      device = path;
      break;
    }
  }
  ::globfree(&found);
  if (device.empty()) GTEST_SKIP() << "no /dev/mtd* device on this machine";

  MtdFlash flash;
  const HalError opened = flash.open(device.c_str(), true);
  if (opened == HalError::kPermission) GTEST_SKIP() << "no permission to open " << device;
  ASSERT_EQ(opened, HalError::kNone) << to_string(opened);
  ASSERT_GT(flash.erase_block_bytes(), 0u);
  std::vector<std::byte> block(flash.erase_block_bytes());
  EXPECT_EQ(flash.read(0, block), HalError::kNone);
}

// Erase and program need a device that may be overwritten: only the one a person names.
TEST(MtdFlashDevice, ErasesAndProgramsTheScratchDevice) {
  const char* scratch = std::getenv("ZENITH_MTD_SCRATCH");
  if (scratch == nullptr) {
    GTEST_SKIP() << "ZENITH_MTD_SCRATCH is not set (name an MTD device that may be erased, e.g. "
                    "/dev/mtd3, to test erase and program)";
  }
  MtdFlash writable;
  ASSERT_EQ(writable.open(scratch), HalError::kNone);
  ASSERT_EQ(writable.erase(0, writable.erase_block_bytes()), HalError::kNone);
  std::vector<std::byte> pattern(writable.write_unit_bytes(), std::byte{0x5A});
  ASSERT_EQ(writable.program(0, pattern), HalError::kNone);
  std::vector<std::byte> back(pattern.size());
  ASSERT_EQ(writable.read(0, back), HalError::kNone);
  EXPECT_EQ(back, pattern);
}

}  // namespace
}  // namespace zenith::hal
