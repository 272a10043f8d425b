#include "hal/flash/file/file_flash.h"

#include <gtest/gtest.h>

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "hal/flash_spec.h"
#include "tests/hal/temp_dir.h"

namespace zenith::hal {
namespace {

constexpr std::size_t kBlockBytes = 4096;
constexpr std::size_t kSizeBytes = 4 * kBlockBytes;

std::vector<std::byte> bytes_of(std::initializer_list<unsigned> values) {
  std::vector<std::byte> out;
  for (const unsigned v : values) out.push_back(static_cast<std::byte>(v));
  return out;
}

class FileFlashTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_EQ(flash_.open(path_.c_str(), kSizeBytes, kBlockBytes), HalError::kNone);
  }
  TempDir dir_;
  std::string path_ = dir_.path() + "/flash.bin";
  FileFlash flash_;
};

TEST_F(FileFlashTest, NewFileIsErasedAndSized) {
  EXPECT_EQ(flash_.size_bytes(), kSizeBytes);
  EXPECT_EQ(flash_.erase_block_bytes(), kBlockBytes);
  EXPECT_EQ(std::filesystem::file_size(path_), kSizeBytes);
  std::vector<std::byte> all(kSizeBytes);
  ASSERT_EQ(flash_.read(0, all), HalError::kNone);
  for (const std::byte b : all) ASSERT_EQ(b, std::byte{0xFF});
}

TEST_F(FileFlashTest, ProgramAndsAndEraseRestoresOnes) {
  ASSERT_EQ(flash_.program(10, bytes_of({0xF0, 0x3C})), HalError::kNone);
  ASSERT_EQ(flash_.program(10, bytes_of({0x0F, 0xFF})), HalError::kNone);
  std::array<std::byte, 2> got{};
  ASSERT_EQ(flash_.read(10, got), HalError::kNone);
  EXPECT_EQ(got[0], std::byte{0x00});  // 0xF0 & 0x0F: bits never come back by programming
  EXPECT_EQ(got[1], std::byte{0x3C});

  // A program that spans two blocks, then erasing only the first block.
  std::vector<std::byte> zeros(kBlockBytes + 100, std::byte{0});
  ASSERT_EQ(flash_.program(50, zeros), HalError::kNone);
  ASSERT_EQ(flash_.erase(0, kBlockBytes), HalError::kNone);
  std::array<std::byte, 1> cell{};
  ASSERT_EQ(flash_.read(kBlockBytes - 1, cell), HalError::kNone);
  EXPECT_EQ(cell[0], std::byte{0xFF});
  ASSERT_EQ(flash_.read(kBlockBytes + 10, cell), HalError::kNone);
  EXPECT_EQ(cell[0], std::byte{0x00});
}

TEST_F(FileFlashTest, ContentSurvivesReopen) {
  ASSERT_EQ(flash_.program(kBlockBytes * 3, bytes_of({0x12, 0x34})), HalError::kNone);
  ASSERT_EQ(flash_.close(), HalError::kNone);
  FileFlash again;
  ASSERT_EQ(again.open(path_.c_str(), kSizeBytes, kBlockBytes), HalError::kNone);
  std::array<std::byte, 2> got{};
  ASSERT_EQ(again.read(kBlockBytes * 3, got), HalError::kNone);
  EXPECT_EQ(got[0], std::byte{0x12});
  EXPECT_EQ(got[1], std::byte{0x34});
  // The file's size is the flash's size: a different geometry is refused.
  FileFlash wrong;
  EXPECT_EQ(wrong.open(path_.c_str(), 2 * kSizeBytes, kBlockBytes), HalError::kInvalidArgument);
}

TEST_F(FileFlashTest, LockedBlocksRefuseEraseAndProgram) {
  ASSERT_EQ(flash_.set_locked(kBlockBytes, kBlockBytes, true), HalError::kNone);
  EXPECT_TRUE(flash_.is_locked(kBlockBytes + 5));
  EXPECT_FALSE(flash_.is_locked(0));
  EXPECT_EQ(flash_.erase(0, 2 * kBlockBytes), HalError::kPermission);
  EXPECT_EQ(flash_.program(kBlockBytes - 1, bytes_of({0, 0})), HalError::kPermission);
  // Nothing of the refused program reached the unlocked block either.
  std::array<std::byte, 1> cell{};
  ASSERT_EQ(flash_.read(kBlockBytes - 1, cell), HalError::kNone);
  EXPECT_EQ(cell[0], std::byte{0xFF});
  EXPECT_EQ(flash_.program(0, bytes_of({0})), HalError::kNone);
  ASSERT_EQ(flash_.set_locked(kBlockBytes, kBlockBytes, false), HalError::kNone);
  EXPECT_EQ(flash_.erase(0, 2 * kBlockBytes), HalError::kNone);
}

TEST_F(FileFlashTest, BoundsAndAlignment) {
  std::array<std::byte, 2> two{};
  EXPECT_EQ(flash_.read(kSizeBytes - 1, two), HalError::kInvalidArgument);
  EXPECT_EQ(flash_.program(kSizeBytes, two), HalError::kInvalidArgument);
  EXPECT_EQ(flash_.erase(1, kBlockBytes), HalError::kInvalidArgument);
  EXPECT_EQ(flash_.erase(0, kBlockBytes + 1), HalError::kInvalidArgument);
  EXPECT_EQ(flash_.erase(kSizeBytes, kBlockBytes), HalError::kInvalidArgument);
  EXPECT_EQ(flash_.set_locked(0, 10, true), HalError::kInvalidArgument);
  FileFlash bad;
  EXPECT_EQ(bad.open(path_.c_str(), 1000, 300), HalError::kInvalidArgument);
  EXPECT_EQ(bad.open(path_.c_str(), 1000, 0), HalError::kInvalidArgument);
  EXPECT_EQ(bad.open((dir_.path() + "/no/such/dir").c_str()), HalError::kNotFound);
  FileFlash closed;
  EXPECT_EQ(closed.read(0, two), HalError::kInvalidArgument);
}

TEST(FlashSpec, Parses) {
  FlashSpec spec;
  ASSERT_EQ(parse_flash_spec("file:/var/lib/zenith/flash.bin", spec), HalError::kNone);
  EXPECT_EQ(spec.kind, FlashKind::kFile);
  EXPECT_EQ(spec.path, "/var/lib/zenith/flash.bin");
  EXPECT_EQ(spec.size_bytes, 0u);
  ASSERT_EQ(parse_flash_spec("file:/tmp/f.bin:256k:4096", spec), HalError::kNone);
  EXPECT_EQ(spec.path, "/tmp/f.bin");
  EXPECT_EQ(spec.size_bytes, 256u * 1024);
  EXPECT_EQ(spec.erase_block_bytes, 4096u);
  ASSERT_EQ(parse_flash_spec("file:/tmp/f.bin:1M:64K", spec), HalError::kNone);
  EXPECT_EQ(spec.size_bytes, 1024u * 1024);
  EXPECT_EQ(spec.erase_block_bytes, 64u * 1024);
  ASSERT_EQ(parse_flash_spec("mtd:/dev/mtd3", spec), HalError::kNone);
  EXPECT_EQ(spec.kind, FlashKind::kMtd);
  EXPECT_EQ(spec.path, "/dev/mtd3");
  for (const char* bad : {"", "file:", "mtd:", "/dev/mtd0", "file:/x:12",
                          "file:/x:1k:", "file:/x:0:4096", "file:/x:big:4096", "nand:/dev/mtd0"}) {
    EXPECT_EQ(parse_flash_spec(bad, spec), HalError::kInvalidArgument) << bad;
  }
}

}  // namespace
}  // namespace zenith::hal
