// libFuzzer target: arbitrary bytes as the flash image under the calibration store (flash is
// outside input too: it can be corrupted or written by another firmware). Checks that mount
// never fails on content, that an active record reads back with its length and CRC, that the
// calibration record reader takes any active record safely (a version-2 one with its per-axis
// RMS, a version-1 one without, and writes each back as the same version), and that a save
// (a version-2 calibration record) after any image is what the next mount loads.
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "calib/calibration_params.h"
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

using RecordBytes = std::array<std::byte, calib::kCalibrationRecordSize>;

std::uint16_t version_of(const RecordBytes& record) {
  return static_cast<std::uint16_t>(std::uint16_t(record[4]) | std::uint16_t(record[5]) << 8);
}

// Whatever the record reader accepts it writes back as the version it read, and what it writes
// it reads again to the same bytes (compared as bytes: the fields may hold NaNs).
void check_record(std::span<const std::byte> bytes) {
  const auto parsed = calib::CalibrationParams::parse(bytes);
  if (!parsed.ok()) return;
  const std::uint16_t version =
      static_cast<std::uint16_t>(std::uint16_t(bytes[4]) | std::uint16_t(bytes[5]) << 8);
  check(parsed->axis_rms.has_value() == (version == 2));
  RecordBytes written;
  parsed->serialise(written);
  check(version_of(written) == version);
  const auto again = calib::CalibrationParams::parse(written);
  check(again.ok() && again->axis_rms.has_value() == parsed->axis_rms.has_value());
  RecordBytes rewritten;
  again->serialise(rewritten);
  check(written == rewritten);
}

// The record a save writes: a version-2 calibration record.
const RecordBytes& fresh_record() {
  static const RecordBytes bytes = [] {
    calib::CalibrationParams params;
    params.model.c = 384.0;
    params.model.f = 288.0;
    params.stars_used = 40;
    params.rms_px = 0.09;
    params.axis_rms = calib::AxisResidualRms{0.81, 0.66, 0.071, 0.058};
    RecordBytes out;
    params.serialise(out);
    return out;
  }();
  return bytes;
}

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
    check_record(std::span(record).first(*read));
    (void)store.restore_previous();
  }
  (void)store.load_maintenance_key();
  const RecordBytes& fresh = fresh_record();
  const auto saved = store.save_self(fresh);
  if (!saved) {
    check(saved.error() == StoreError::kSequenceExhausted);
    return 0;
  }
  CalibrationStore rebooted(flash);
  check(rebooted.mount().ok());
  const auto read = rebooted.read_active(record);
  check(read.ok() && *read == fresh.size());
  check(std::memcmp(record.data(), fresh.data(), fresh.size()) == 0);
  const auto loaded = calib::CalibrationParams::parse(std::span(record).first(*read));
  check(loaded.ok() && loaded->axis_rms.has_value() && loaded->axis_rms->dec_arcsec == 0.66);
  return 0;
}
