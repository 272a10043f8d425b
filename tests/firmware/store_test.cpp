// CalibrationStore on the in-memory NOR flash: slots, boot selection, factory protection,
// restore, corruption and read-back verification, and calibration records of both versions.
#include <gtest/gtest.h>

#include <cstddef>
#include <span>
#include <vector>

#include "calib/calibration_params.h"
#include "firmware/protocol/sha256.h"
#include "firmware/store/calibration_store.h"
#include "tests/calib/version_one_record.h"
#include "tests/firmware/store_test_flash.h"

namespace zenith::firmware::store {
namespace {

using testing::make_record;
using testing::PowerCutFlash;

constexpr std::size_t kBlocks = kSlotCount;
constexpr std::size_t kBlockBytes = 1024;

std::vector<std::byte> active_record(CalibrationStore& store) {
  std::vector<std::byte> out(kMaxCalibrationRecordBytes);
  const auto length = store.read_active(out);
  if (!length) return {};
  out.resize(*length);
  return out;
}

class StoreTest : public ::testing::Test {
 protected:
  PowerCutFlash flash_{kBlocks, kBlockBytes};
  CalibrationStore store_{flash_};

  // A reboot: power back, a fresh store object on the same memory.
  std::vector<std::byte> reboot_and_read() {
    flash_.power_on();
    CalibrationStore fresh(flash_);
    EXPECT_TRUE(fresh.mount().ok());
    return active_record(fresh);
  }
};

TEST_F(StoreTest, ErasedFlashIsUncalibrated) {
  ASSERT_TRUE(store_.mount().ok());
  EXPECT_FALSE(store_.calibrated());
  EXPECT_EQ(store_.active().origin, CalibrationOrigin::kNone);
  std::vector<std::byte> out(kMaxCalibrationRecordBytes);
  const auto read = store_.read_active(out);
  ASSERT_FALSE(read.ok());
  EXPECT_EQ(read.error(), StoreError::kNoCalibration);
  const auto key = store_.load_maintenance_key();
  ASSERT_FALSE(key.ok());
  EXPECT_EQ(key.error(), StoreError::kNoMaintenanceKey);
}

TEST_F(StoreTest, SavedSelfCalibrationIsLoadedAfterReboot) {
  ASSERT_TRUE(store_.mount().ok());
  const auto record = make_record(1, 300);
  ASSERT_TRUE(store_.save_self(record).ok());
  EXPECT_EQ(store_.active().origin, CalibrationOrigin::kSelf);
  EXPECT_EQ(store_.active().sequence, 1u);
  EXPECT_EQ(active_record(store_), record);
  EXPECT_EQ(reboot_and_read(), record);
}

TEST_F(StoreTest, SavesAlternateSlotsAndBootLoadsTheNewest) {
  ASSERT_TRUE(store_.mount().ok());
  Slot previous_slot = Slot::kKeyA;
  for (unsigned i = 1; i <= 5; ++i) {
    const auto record = make_record(i, 100 + i);
    ASSERT_TRUE(store_.save_self(record).ok());
    EXPECT_NE(store_.active().slot, previous_slot);
    previous_slot = store_.active().slot;
    EXPECT_EQ(store_.active().sequence, i);
    EXPECT_EQ(reboot_and_read(), record);
  }
}

TEST_F(StoreTest, FactoryAndKeyRegionsAreLockedAfterMount) {
  ASSERT_TRUE(store_.mount().ok());
  for (Slot slot : {Slot::kFactoryA, Slot::kFactoryB, Slot::kKeyA, Slot::kKeyB}) {
    EXPECT_TRUE(flash_.block_locked(static_cast<std::size_t>(slot)));
  }
  EXPECT_FALSE(flash_.block_locked(static_cast<std::size_t>(Slot::kSelfA)));
  EXPECT_FALSE(flash_.block_locked(static_cast<std::size_t>(Slot::kSelfB)));
  ASSERT_TRUE(store_.save_factory(make_record(9, 64)).ok());
  EXPECT_TRUE(flash_.block_locked(static_cast<std::size_t>(Slot::kFactoryA)));
  EXPECT_TRUE(flash_.block_locked(static_cast<std::size_t>(Slot::kFactoryB)));
}

TEST_F(StoreTest, SelfCalibrationsNeverChangeTheFactoryRegion) {
  ASSERT_TRUE(store_.mount().ok());
  const auto factory = make_record(42, 512);
  ASSERT_TRUE(store_.save_factory(factory).ok());
  const std::vector<std::byte> factory_blocks(flash_.memory().begin(),
                                              flash_.memory().begin() + 2 * kBlockBytes);
  for (unsigned i = 0; i < 6; ++i) ASSERT_TRUE(store_.save_self(make_record(i, 200)).ok());
  ASSERT_TRUE(store_.restore_previous().ok());
  EXPECT_TRUE(std::equal(factory_blocks.begin(), factory_blocks.end(), flash_.memory().begin()));
}

TEST_F(StoreTest, NewestRecordWinsAcrossFactoryAndSelf) {
  ASSERT_TRUE(store_.mount().ok());
  const auto factory1 = make_record(1, 80);
  const auto self = make_record(2, 90);
  const auto factory2 = make_record(3, 70);
  ASSERT_TRUE(store_.save_factory(factory1).ok());
  ASSERT_TRUE(store_.save_self(self).ok());
  EXPECT_EQ(reboot_and_read(), self);
  ASSERT_TRUE(store_.save_factory(factory2).ok());
  EXPECT_EQ(store_.active().origin, CalibrationOrigin::kFactory);
  EXPECT_EQ(reboot_and_read(), factory2);
}

// The store keeps calibration records of both versions as they are: a version-1 factory record
// (bytes the version-1 firmware wrote) and a version-2 self-calibration over it; the newest is
// active, RESTORE goes back to the version-1 one, and each reads as its version says.
TEST_F(StoreTest, KeepsCalibrationRecordsOfVersionOneAndTwo) {
  ASSERT_TRUE(store_.mount().ok());
  const std::vector<std::byte> v1 = calib::testing::version_one_record();
  ASSERT_EQ(v1.size(), calib::kCalibrationRecordSize);
  ASSERT_TRUE(store_.save_factory(v1).ok());
  auto self = calib::CalibrationParams::parse(v1);
  ASSERT_TRUE(self.ok());
  self->stars_used = 120;
  self->axis_rms = calib::AxisResidualRms{0.93, 0.74, 0.071, 0.058};
  std::vector<std::byte> v2(calib::kCalibrationRecordSize);
  self->serialise(std::span<std::byte, calib::kCalibrationRecordSize>(v2));
  ASSERT_TRUE(store_.save_self(v2).ok());

  const std::vector<std::byte> active = reboot_and_read();
  EXPECT_EQ(active, v2);
  const auto newest = calib::CalibrationParams::parse(active);
  ASSERT_TRUE(newest.ok());
  EXPECT_EQ(*newest, *self);
  ASSERT_TRUE(newest->axis_rms.has_value());
  EXPECT_EQ(newest->axis_rms->dec_arcsec, 0.74);

  ASSERT_TRUE(store_.restore_previous().ok());
  const std::vector<std::byte> restored = reboot_and_read();
  EXPECT_EQ(restored, v1);
  const auto old = calib::CalibrationParams::parse(restored);
  ASSERT_TRUE(old.ok());
  EXPECT_FALSE(old->axis_rms.has_value());
  EXPECT_EQ(old->stars_used, 242u);
}

TEST_F(StoreTest, RestoreGoesBackOneRecordAndTwiceReturns) {
  ASSERT_TRUE(store_.mount().ok());
  const auto factory = make_record(1, 60);
  const auto first = make_record(2, 61);
  const auto second = make_record(3, 62);
  ASSERT_TRUE(store_.save_factory(factory).ok());
  ASSERT_TRUE(store_.save_self(first).ok());
  ASSERT_TRUE(store_.save_self(second).ok());

  ASSERT_TRUE(store_.restore_previous().ok());
  EXPECT_EQ(active_record(store_), first);
  EXPECT_EQ(store_.active().sequence, 4u);
  EXPECT_EQ(store_.active().origin_sequence, 2u);
  EXPECT_EQ(reboot_and_read(), first);

  ASSERT_TRUE(store_.restore_previous().ok());
  EXPECT_EQ(active_record(store_), second);
  EXPECT_EQ(store_.active().origin_sequence, 3u);
}

TEST_F(StoreTest, RestoreFromTheOnlySelfCalibrationGoesBackToFactory) {
  ASSERT_TRUE(store_.mount().ok());
  const auto factory = make_record(5, 100);
  ASSERT_TRUE(store_.save_factory(factory).ok());
  ASSERT_TRUE(store_.save_self(make_record(6, 100)).ok());
  ASSERT_TRUE(store_.restore_previous().ok());
  EXPECT_EQ(active_record(store_), factory);
  EXPECT_EQ(store_.active().origin, CalibrationOrigin::kFactory);
  EXPECT_EQ(store_.active().origin_sequence, 1u);
  EXPECT_EQ(reboot_and_read(), factory);
}

TEST_F(StoreTest, RestoreNeedsAnEarlierRecord) {
  ASSERT_TRUE(store_.mount().ok());
  auto restored = store_.restore_previous();
  ASSERT_FALSE(restored.ok());
  EXPECT_EQ(restored.error(), StoreError::kNoCalibration);
  ASSERT_TRUE(store_.save_self(make_record(1, 10)).ok());
  restored = store_.restore_previous();
  ASSERT_FALSE(restored.ok());
  EXPECT_EQ(restored.error(), StoreError::kNoPrevious);
}

// A bit flip anywhere in the newest record (header, payload, CRC) makes boot use the other.
TEST_F(StoreTest, CorruptedNewestSlotIsDetectedAndTheOtherUsed) {
  constexpr std::size_t kLength = 200;
  const std::size_t offsets[] = {0,
                                 5,
                                 6,
                                 9,
                                 13,
                                 17,
                                 kRecordHeaderBytes,
                                 kRecordHeaderBytes + kLength - 1,
                                 kRecordHeaderBytes + kLength,
                                 kRecordHeaderBytes + kLength + 3};
  for (std::size_t offset : offsets) {
    PowerCutFlash flash(kBlocks, kBlockBytes);
    CalibrationStore store(flash);
    ASSERT_TRUE(store.mount().ok());
    const auto older = make_record(1, kLength);
    const auto newer = make_record(2, kLength);
    ASSERT_TRUE(store.save_self(older).ok());
    ASSERT_TRUE(store.save_self(newer).ok());
    const std::size_t slot_start = static_cast<std::size_t>(store.active().slot) * kBlockBytes;
    flash.memory()[slot_start + offset] ^= std::byte{0x10};
    CalibrationStore rebooted(flash);
    ASSERT_TRUE(rebooted.mount().ok());
    EXPECT_EQ(active_record(rebooted), older) << "bit flip at record offset " << offset;
    EXPECT_EQ(rebooted.active().sequence, 1u);
  }
}

TEST_F(StoreTest, ReadBackVerificationRejectsAWrongWrite) {
  ASSERT_TRUE(store_.mount().ok());
  const auto good = make_record(1, 100);
  ASSERT_TRUE(store_.save_self(good).ok());
  // The next save goes to self B; a worn cell there keeps one bit set.
  const std::size_t self_b = static_cast<std::size_t>(Slot::kSelfB) * kBlockBytes;
  flash_.set_stuck_bit(self_b + kRecordHeaderBytes + 10, std::byte{0x01});
  auto bad = make_record(2, 100);
  bad[10] = std::byte{0x00};
  const auto saved = store_.save_self(bad);
  ASSERT_FALSE(saved.ok());
  EXPECT_EQ(saved.error(), StoreError::kVerifyFailed);
  EXPECT_EQ(active_record(store_), good);
  EXPECT_EQ(reboot_and_read(), good);
}

TEST_F(StoreTest, RejectsEmptyAndOversizedRecords) {
  ASSERT_TRUE(store_.mount().ok());
  auto saved = store_.save_self({});
  ASSERT_FALSE(saved.ok());
  EXPECT_EQ(saved.error(), StoreError::kEmptyRecord);
  saved = store_.save_self(make_record(1, kMaxCalibrationRecordBytes + 1));
  ASSERT_FALSE(saved.ok());
  EXPECT_EQ(saved.error(), StoreError::kRecordTooLarge);
  EXPECT_TRUE(store_.save_self(make_record(1, kMaxCalibrationRecordBytes)).ok());
}

TEST_F(StoreTest, ReadActiveNeedsARoomyBuffer) {
  ASSERT_TRUE(store_.mount().ok());
  ASSERT_TRUE(store_.save_self(make_record(1, 100)).ok());
  std::vector<std::byte> small(99);
  const auto read = store_.read_active(small);
  ASSERT_FALSE(read.ok());
  EXPECT_EQ(read.error(), StoreError::kBufferTooSmall);
}

TEST(StoreGeometryTest, RefusesFlashWithoutRoomForAllSlots) {
  PowerCutFlash few_blocks(kSlotCount - 1, kBlockBytes);
  CalibrationStore a(few_blocks);
  auto mounted = a.mount();
  ASSERT_FALSE(mounted.ok());
  EXPECT_EQ(mounted.error(), StoreError::kFlashTooSmall);
  PowerCutFlash small_blocks(kSlotCount, 256);
  CalibrationStore b(small_blocks);
  mounted = b.mount();
  ASSERT_FALSE(mounted.ok());
  EXPECT_EQ(mounted.error(), StoreError::kBlockTooSmall);
}

TEST_F(StoreTest, MaintenanceKeySurvivesRebootAndChecksTheCode) {
  ASSERT_TRUE(store_.mount().ok());
  std::array<std::byte, protocol::kMaintenanceSaltBytes> salt{};
  for (std::size_t i = 0; i < salt.size(); ++i) salt[i] = static_cast<std::byte>(i * 17);
  ASSERT_TRUE(
      store_.save_maintenance_key(protocol::make_maintenance_key("open-sesame", salt)).ok());
  EXPECT_TRUE(flash_.block_locked(static_cast<std::size_t>(Slot::kKeyA)));
  EXPECT_FALSE(store_.calibrated());  // a key is not a calibration
  flash_.power_on();
  CalibrationStore rebooted(flash_);
  ASSERT_TRUE(rebooted.mount().ok());
  const auto key = rebooted.load_maintenance_key();
  ASSERT_TRUE(key.ok());
  EXPECT_TRUE(protocol::maintenance_code_matches(*key, "open-sesame"));
  EXPECT_FALSE(protocol::maintenance_code_matches(*key, "open-sesamE"));
}

// A backend without write protection (kUnsupported) still stores and loads calibrations.
class UnlockableFlash : public PowerCutFlash {
 public:
  using PowerCutFlash::PowerCutFlash;
  hal::HalError set_locked(std::size_t, std::size_t, bool) override {
    return hal::HalError::kUnsupported;
  }
};

TEST(StoreWithoutLocksTest, WorksWhenTheFlashCannotLock) {
  UnlockableFlash flash(kBlocks, kBlockBytes);
  CalibrationStore store(flash);
  ASSERT_TRUE(store.mount().ok());
  const auto factory = make_record(3, 90);
  ASSERT_TRUE(store.save_factory(factory).ok());
  CalibrationStore rebooted(flash);
  ASSERT_TRUE(rebooted.mount().ok());
  EXPECT_EQ(active_record(rebooted), factory);
}

TEST_F(StoreTest, FlashErrorsAreReported) {
  ASSERT_TRUE(store_.mount().ok());
  const auto good = make_record(1, 50);
  ASSERT_TRUE(store_.save_self(good).ok());
  flash_.cut_after(0);
  const auto saved = store_.save_self(make_record(2, 50));
  ASSERT_FALSE(saved.ok());
  EXPECT_EQ(saved.error(), StoreError::kFlash);
  EXPECT_EQ(store_.last_flash_error(), hal::HalError::kIo);
  EXPECT_EQ(reboot_and_read(), good);
}

}  // namespace
}  // namespace zenith::firmware::store
