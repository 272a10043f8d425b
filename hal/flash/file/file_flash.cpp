#include "hal/flash/file/file_flash.h"

#include <array>

namespace zenith::hal {
namespace {

// Erase and program go through this much stack at a time.
constexpr std::size_t kChunkBytes = 4096;

}  // namespace

HalError FileFlash::open(const char* path, std::size_t size_bytes, std::size_t erase_block_bytes) {
  close();
  if (erase_block_bytes == 0 || size_bytes == 0 || size_bytes % erase_block_bytes != 0 ||
      size_bytes / erase_block_bytes > kMaxBlocks) {
    return HalError::kInvalidArgument;
  }
  if (const HalError error = file_.open_read_write(path, true); error != HalError::kNone) {
    return error;
  }
  std::size_t existing_bytes = 0;
  if (const HalError error = file_.size_bytes(existing_bytes); error != HalError::kNone) {
    file_.close();
    return error;
  }
  size_bytes_ = size_bytes;
  erase_block_bytes_ = erase_block_bytes;
  locked_.reset();
  if (existing_bytes == 0) {
    if (const HalError error = erase(0, size_bytes); error != HalError::kNone) {
      close();
      return error;
    }
  } else if (existing_bytes != size_bytes) {
    close();
    return HalError::kInvalidArgument;
  }
  return HalError::kNone;
}

HalError FileFlash::close() {
  size_bytes_ = 0;
  erase_block_bytes_ = 0;
  locked_.reset();
  return file_.close();
}

bool FileFlash::in_range(std::size_t offset, std::size_t length) const {
  return file_.is_open() && offset <= size_bytes_ && length <= size_bytes_ - offset;
}

bool FileFlash::block_aligned(std::size_t offset, std::size_t length) const {
  return offset % erase_block_bytes_ == 0 && length % erase_block_bytes_ == 0;
}

bool FileFlash::any_locked(std::size_t offset, std::size_t length) const {
  if (length == 0) return false;
  const std::size_t last = (offset + length - 1) / erase_block_bytes_;
  for (std::size_t block = offset / erase_block_bytes_; block <= last; ++block) {
    if (locked_[block]) return true;
  }
  return false;
}

bool FileFlash::is_locked(std::size_t offset) const {
  return in_range(offset, 1) && locked_[offset / erase_block_bytes_];
}

HalError FileFlash::read(std::size_t offset, std::span<std::byte> out) {
  if (!in_range(offset, out.size())) return HalError::kInvalidArgument;
  return file_.read_at(offset, out);
}

HalError FileFlash::erase(std::size_t offset, std::size_t length) {
  if (!in_range(offset, length) || !block_aligned(offset, length)) {
    return HalError::kInvalidArgument;
  }
  if (any_locked(offset, length)) return HalError::kPermission;
  std::array<std::byte, kChunkBytes> erased;
  erased.fill(std::byte{0xFF});
  for (std::size_t done = 0; done < length; done += erased.size()) {
    const std::size_t n = length - done < erased.size() ? length - done : erased.size();
    if (const HalError error = file_.write_at(offset + done, std::span(erased).first(n));
        error != HalError::kNone) {
      return error;
    }
  }
  return HalError::kNone;
}

HalError FileFlash::program(std::size_t offset, std::span<const std::byte> data) {
  if (!in_range(offset, data.size())) return HalError::kInvalidArgument;
  if (any_locked(offset, data.size())) return HalError::kPermission;
  // NOR programming can only clear bits: the cell ends up as old AND new.
  std::array<std::byte, kChunkBytes> cells;
  for (std::size_t done = 0; done < data.size(); done += cells.size()) {
    const std::size_t n = data.size() - done < cells.size() ? data.size() - done : cells.size();
    const std::span<std::byte> chunk = std::span(cells).first(n);
    if (const HalError error = file_.read_at(offset + done, chunk); error != HalError::kNone) {
      return error;
    }
    for (std::size_t i = 0; i < n; ++i) chunk[i] &= data[done + i];
    if (const HalError error = file_.write_at(offset + done, chunk); error != HalError::kNone) {
      return error;
    }
  }
  return HalError::kNone;
}

HalError FileFlash::set_locked(std::size_t offset, std::size_t length, bool locked) {
  if (!in_range(offset, length) || !block_aligned(offset, length)) {
    return HalError::kInvalidArgument;
  }
  for (std::size_t block = offset / erase_block_bytes_;
       block < (offset + length) / erase_block_bytes_; ++block) {
    locked_[block] = locked;
  }
  return HalError::kNone;
}

}  // namespace zenith::hal
