// FileFlash: the `file:PATH` flash for the host. A file of fixed size that follows the NOR
// rules of hal/flash.h: erase sets whole blocks to 0xFF, programming ANDs the new bytes into
// the old ones, locked blocks refuse erase and program. The lock state lives in memory until
// close(), like chips whose block protection resets at power-up (the store locks at boot).
#pragma once

#include <bitset>
#include <cstddef>

#include "hal/flash.h"
#include "hal/posix_file.h"

namespace zenith::hal {

class FileFlash final : public Flash {
 public:
  // Most erase blocks one file flash has (the lock bitmap's fixed size).
  static constexpr std::size_t kMaxBlocks = 4096;
  static constexpr std::size_t kDefaultSizeBytes = 256 * 1024;
  static constexpr std::size_t kDefaultEraseBlockBytes = 64 * 1024;

  FileFlash() = default;

  // Opens `path`, creating it fully erased (0xFF) when it does not exist. An existing file
  // must be exactly size_bytes long. kInvalidArgument when the block size is 0, does not
  // divide size_bytes, or there would be more than kMaxBlocks blocks.
  HalError open(const char* path, std::size_t size_bytes = kDefaultSizeBytes,
                std::size_t erase_block_bytes = kDefaultEraseBlockBytes);
  HalError close();

  std::size_t size_bytes() const override { return size_bytes_; }
  std::size_t erase_block_bytes() const override { return erase_block_bytes_; }
  // Bounds are checked against size_bytes(): kInvalidArgument outside. A locked block makes
  // erase and program fail with kPermission before anything changes.
  HalError read(std::size_t offset, std::span<std::byte> out) override;
  HalError erase(std::size_t offset, std::size_t length) override;
  HalError program(std::size_t offset, std::span<const std::byte> data) override;
  HalError set_locked(std::size_t offset, std::size_t length, bool locked) override;
  bool is_locked(std::size_t offset) const;

 private:
  bool in_range(std::size_t offset, std::size_t length) const;
  bool block_aligned(std::size_t offset, std::size_t length) const;
  bool any_locked(std::size_t offset, std::size_t length) const;

  PosixFile file_;
  std::size_t size_bytes_ = 0;
  std::size_t erase_block_bytes_ = 0;
  std::bitset<kMaxBlocks> locked_;
};

}  // namespace zenith::hal
