// PowerCutFlash: an in-memory NOR flash for the store tests (the hal::Flash seam). Erase sets
// 0xFF, program can only clear bits, locked blocks refuse both. It can lose power at any
// step: each programmed byte is a step, and so is each kEraseChunkBytes piece of an erase.
// The step at which power goes is torn (a byte gets only some of its bits cleared; an erase
// chunk gets some bits set), and every later call fails with kIo until power_on().
// make_record() gives the tests distinct record contents.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "hal/flash.h"

namespace zenith::firmware::store::testing {

class PowerCutFlash : public hal::Flash {
 public:
  static constexpr std::size_t kEraseChunkBytes = 64;

  PowerCutFlash(std::size_t blocks, std::size_t block_bytes)
      : block_bytes_(block_bytes),
        memory_(blocks * block_bytes, std::byte{0xFF}),
        locked_(blocks, false) {}

  std::size_t size_bytes() const override { return memory_.size(); }
  std::size_t erase_block_bytes() const override { return block_bytes_; }

  hal::HalError read(std::size_t offset, std::span<std::byte> out) override {
    if (!powered_) return hal::HalError::kIo;
    if (offset > memory_.size() || out.size() > memory_.size() - offset) {
      return hal::HalError::kInvalidArgument;
    }
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = memory_[offset + i];
    return hal::HalError::kNone;
  }

  hal::HalError erase(std::size_t offset, std::size_t length) override {
    if (!powered_) return hal::HalError::kIo;
    if (offset % block_bytes_ != 0 || length % block_bytes_ != 0 ||
        offset + length > memory_.size()) {
      return hal::HalError::kInvalidArgument;
    }
    if (any_locked(offset, length)) return hal::HalError::kPermission;
    for (std::size_t chunk = offset; chunk < offset + length; chunk += kEraseChunkBytes) {
      if (cut_now()) {
        // An interrupted erase leaves the chunk half way: some bits set, some not.
        for (std::size_t i = chunk; i < chunk + kEraseChunkBytes; ++i) {
          memory_[i] |= std::byte{static_cast<unsigned char>(0x5A ^ (i & 0xFF))};
        }
        return hal::HalError::kIo;
      }
      for (std::size_t i = chunk; i < chunk + kEraseChunkBytes; ++i) memory_[i] = std::byte{0xFF};
    }
    return hal::HalError::kNone;
  }

  hal::HalError program(std::size_t offset, std::span<const std::byte> data) override {
    if (!powered_) return hal::HalError::kIo;
    if (offset > memory_.size() || data.size() > memory_.size() - offset) {
      return hal::HalError::kInvalidArgument;
    }
    if (any_locked(offset, data.size())) return hal::HalError::kPermission;
    for (std::size_t i = 0; i < data.size(); ++i) {
      std::byte& cell = memory_[offset + i];
      const std::byte target = cell & data[i] & ~stuck_bits_at(offset + i);
      if (cut_now()) {
        // A torn byte: only the low half of the bits to clear got cleared.
        const std::byte to_clear = cell & ~target;
        cell &= ~(to_clear & std::byte{0x0F});
        return hal::HalError::kIo;
      }
      cell = target | (cell & stuck_bits_at(offset + i));
    }
    return hal::HalError::kNone;
  }

  hal::HalError set_locked(std::size_t offset, std::size_t length, bool locked) override {
    if (!powered_) return hal::HalError::kIo;
    if (offset % block_bytes_ != 0 || length % block_bytes_ != 0 ||
        offset + length > memory_.size()) {
      return hal::HalError::kInvalidArgument;
    }
    for (std::size_t b = offset / block_bytes_; b < (offset + length) / block_bytes_; ++b) {
      locked_[b] = locked;
    }
    return hal::HalError::kNone;
  }

  // Power goes at the `steps`-th step from now (0: the very next one); nullopt: never.
  void cut_after(std::optional<std::size_t> steps) { steps_left_ = steps; }
  bool powered() const { return powered_; }
  // Restores power (a reboot): the memory is kept, locks are released as at power-up.
  void power_on() {
    powered_ = true;
    steps_left_.reset();
    locked_.assign(locked_.size(), false);
  }
  // Steps done since reset_step_count().
  std::size_t steps() const { return steps_; }
  void reset_step_count() { steps_ = 0; }

  bool block_locked(std::size_t block) const { return locked_[block]; }
  // A bit that program() can no longer clear (a worn cell), for read-back verification.
  void set_stuck_bit(std::size_t offset, std::byte mask) {
    stuck_offset_ = offset;
    stuck_mask_ = mask;
  }
  std::vector<std::byte>& memory() { return memory_; }

 private:
  bool cut_now() {
    ++steps_;
    if (!steps_left_) return false;
    if (*steps_left_ == 0) {
      powered_ = false;
      return true;
    }
    --*steps_left_;
    return false;
  }

  bool any_locked(std::size_t offset, std::size_t length) const {
    if (length == 0) return false;
    for (std::size_t b = offset / block_bytes_; b <= (offset + length - 1) / block_bytes_; ++b) {
      if (locked_[b]) return true;
    }
    return false;
  }

  std::byte stuck_bits_at(std::size_t offset) const {
    return offset == stuck_offset_ ? stuck_mask_ : std::byte{0};
  }

  std::size_t block_bytes_;
  std::vector<std::byte> memory_;
  std::vector<bool> locked_;
  bool powered_ = true;
  std::optional<std::size_t> steps_left_;
  std::size_t steps_ = 0;
  std::size_t stuck_offset_ = SIZE_MAX;
  std::byte stuck_mask_{0};
};

// A record of `length` bytes whose contents depend on `seed`.
inline std::vector<std::byte> make_record(unsigned seed, std::size_t length) {
  std::vector<std::byte> record(length);
  for (std::size_t i = 0; i < length; ++i) {
    record[i] = static_cast<std::byte>((seed * 131 + i * 7 + (i >> 3)) & 0xFF);
  }
  return record;
}

}  // namespace zenith::firmware::store::testing
