// libFuzzer target: arbitrary bytes as the flash image under the calibration store (flash is
// outside input too: it can be corrupted or written by another firmware). Checks that mount
// never fails on content, that an active record reads back with its length and CRC, and that
// a save after any image is what the next mount loads.
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "firmware/store/calibration_store.h"

namespace {

using namespace zenith;
using namespace zenith::firmware::store;

void check(bool condition) {
  if (!condition) __builtin_trap();
}

constexpr std::size_t kBlockBytes = 1024;

// A RAM NOR flash: erase to 0xFF, program clears bits, locks refuse both.
class RamFlash : public hal::Flash {
 public:
  std::size_t size_bytes() const override { return memory_.size(); }
  std::size_t erase_block_bytes() const override { return kBlockBytes; }
  hal::HalError read(std::size_t offset, std::span<std::byte> out) override {
    if (offset > memory_.size() || out.size() > memory_.size() - offset) {
      return hal::HalError::kInvalidArgument;
    }
    std::memcpy(out.data(), memory_.data() + offset, out.size());
    return hal::HalError::kNone;
  }
  hal::HalError erase(std::size_t offset, std::size_t length) override {
    if (offset % kBlockBytes != 0 || length % kBlockBytes != 0 ||
        offset + length > memory_.size()) {
      return hal::HalError::kInvalidArgument;
    }
    if (locked(offset, length)) return hal::HalError::kPermission;
    std::memset(memory_.data() + offset, 0xFF, length);
    return hal::HalError::kNone;
  }
  hal::HalError program(std::size_t offset, std::span<const std::byte> data) override {
    if (offset > memory_.size() || data.size() > memory_.size() - offset) {
      return hal::HalError::kInvalidArgument;
    }
    if (locked(offset, data.size())) return hal::HalError::kPermission;
    for (std::size_t i = 0; i < data.size(); ++i) memory_[offset + i] &= data[i];
    return hal::HalError::kNone;
  }
  hal::HalError set_locked(std::size_t offset, std::size_t length, bool lock) override {
    for (std::size_t b = offset / kBlockBytes; b < (offset + length) / kBlockBytes; ++b) {
      locked_[b] = lock;
    }
    return hal::HalError::kNone;
  }
  std::array<std::byte, kSlotCount * kBlockBytes> memory_{};

 private:
  bool locked(std::size_t offset, std::size_t length) const {
    for (std::size_t b = offset / kBlockBytes;
         b < (offset + length + kBlockBytes - 1) / kBlockBytes; ++b) {
      if (locked_[b]) return true;
    }
    return false;
  }
  std::array<bool, kSlotCount> locked_{};
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static RamFlash flash;
  flash.memory_.fill(std::byte{0xFF});
  // The input is spread over the blocks so that short inputs reach every slot's header.
  const std::size_t per_block = size / kSlotCount;
  for (std::size_t b = 0; b < kSlotCount; ++b) {
    const std::size_t n = per_block < kBlockBytes ? per_block : kBlockBytes;
    std::memcpy(flash.memory_.data() + b * kBlockBytes, data + b * per_block, n);
  }
  CalibrationStore store(flash);
  check(store.mount().ok());
  std::array<std::byte, kMaxCalibrationRecordBytes> record{};
  if (store.calibrated()) {
    const auto read = store.read_active(record);
    check(read.ok() && *read == store.active().length_bytes);
    (void)store.restore_previous();
  }
  (void)store.load_maintenance_key();
  const std::array<std::byte, 3> fresh{std::byte{1}, std::byte{2}, std::byte{3}};
  const auto saved = store.save_self(fresh);
  if (!saved) {
    check(saved.error() == StoreError::kSequenceExhausted);
    return 0;
  }
  CalibrationStore rebooted(flash);
  check(rebooted.mount().ok());
  const auto read = rebooted.read_active(record);
  check(read.ok() && *read == fresh.size() && record[2] == std::byte{3});
  return 0;
}
