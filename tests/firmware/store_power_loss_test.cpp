// Power-loss sweep: for every store operation, cut the power at every step (each erase chunk
// and each programmed byte, the cut one torn), reboot, and require exactly the old or the new
// record; then require that the store still saves and loads.
#include <gtest/gtest.h>

#include <functional>
#include <optional>
#include <vector>

#include "firmware/protocol/sha256.h"
#include "firmware/store/calibration_store.h"
#include "tests/firmware/store_test_flash.h"

namespace zenith::firmware::store {
namespace {

using testing::make_record;
using testing::PowerCutFlash;

constexpr std::size_t kBlockBytes = 1024;

// The active record after a reboot, or nullopt when uncalibrated.
std::optional<std::vector<std::byte>> boot(PowerCutFlash& flash) {
  flash.power_on();
  CalibrationStore store(flash);
  EXPECT_TRUE(store.mount().ok());
  if (!store.calibrated()) return std::nullopt;
  std::vector<std::byte> out(kMaxCalibrationRecordBytes);
  const auto length = store.read_active(out);
  EXPECT_TRUE(length.ok());
  if (!length) return std::nullopt;
  out.resize(*length);
  return out;
}

using Operation = std::function<Status<StoreError>(CalibrationStore&)>;

struct SweepCounts {
  std::size_t steps = 0;
  std::size_t old_outcomes = 0;
  std::size_t new_outcomes = 0;
};

// Runs `setup` on a fresh flash, then `operation` with the power cut at every step.
SweepCounts sweep(const Operation& setup, const Operation& operation,
                  const std::optional<std::vector<std::byte>>& old_record,
                  const std::vector<std::byte>& new_record) {
  PowerCutFlash base(kSlotCount, kBlockBytes);
  {
    CalibrationStore store(base);
    EXPECT_TRUE(store.mount().ok());
    EXPECT_TRUE(setup(store).ok());
  }
  EXPECT_EQ(boot(base), old_record);

  SweepCounts counts;
  {
    PowerCutFlash flash = base;
    CalibrationStore store(flash);
    EXPECT_TRUE(store.mount().ok());
    flash.reset_step_count();
    EXPECT_TRUE(operation(store).ok());
    counts.steps = flash.steps();
    EXPECT_EQ(boot(flash), new_record);
  }

  const auto recovery = make_record(200, 333);
  for (std::size_t cut = 0; cut < counts.steps; ++cut) {
    PowerCutFlash flash = base;
    {
      CalibrationStore store(flash);
      EXPECT_TRUE(store.mount().ok());
      flash.cut_after(cut);
      EXPECT_FALSE(operation(store).ok()) << "cut at step " << cut;
    }
    const auto booted = boot(flash);
    if (booted == old_record) {
      ++counts.old_outcomes;
    } else if (booted == new_record) {
      ++counts.new_outcomes;
    } else {
      ADD_FAILURE() << "cut at step " << cut << " boots into neither the old nor the new record";
    }
    // The interrupted slot is reusable: a later save works and is what boots.
    CalibrationStore store(flash);
    EXPECT_TRUE(store.mount().ok());
    EXPECT_TRUE(store.save_self(recovery).ok()) << "cut at step " << cut;
    EXPECT_EQ(boot(flash), recovery) << "cut at step " << cut;
  }
  return counts;
}

Operation save_self_op(std::vector<std::byte> record) {
  return [record](CalibrationStore& s) { return s.save_self(record); };
}

Operation save_factory_op(std::vector<std::byte> record) {
  return [record](CalibrationStore& s) { return s.save_factory(record); };
}

// Erase chunks of one block plus every byte of a record: the sweep covered them all.
std::size_t expected_steps(std::size_t record_bytes) {
  return kBlockBytes / PowerCutFlash::kEraseChunkBytes + kRecordHeaderBytes + record_bytes +
         kRecordCrcBytes;
}

TEST(StorePowerLossTest, SelfSaveOverTwoFullSlots) {
  const auto factory = make_record(1, 120);
  const auto first = make_record(2, kMaxCalibrationRecordBytes);
  const auto second = make_record(3, kMaxCalibrationRecordBytes);
  const auto third = make_record(4, kMaxCalibrationRecordBytes);
  const Operation setup = [&](CalibrationStore& s) {
    if (auto r = s.save_factory(factory); !r) return r;
    if (auto r = s.save_self(first); !r) return r;
    return s.save_self(second);
  };
  const SweepCounts counts = sweep(setup, save_self_op(third), second, third);
  EXPECT_EQ(counts.steps, expected_steps(third.size()));
  EXPECT_GT(counts.old_outcomes, 0u);
  EXPECT_EQ(counts.old_outcomes + counts.new_outcomes, counts.steps);
}

TEST(StorePowerLossTest, FirstSaveOnErasedFlash) {
  const auto first = make_record(7, 250);
  const Operation nothing = [](CalibrationStore&) { return Status<StoreError>::success(); };
  const SweepCounts counts = sweep(nothing, save_self_op(first), std::nullopt, first);
  EXPECT_EQ(counts.steps, expected_steps(first.size()));
  EXPECT_GT(counts.old_outcomes, 0u);
}

TEST(StorePowerLossTest, FactorySave) {
  const auto factory1 = make_record(11, 200);
  const auto self = make_record(12, 210);
  const auto factory2 = make_record(13, 220);
  const Operation setup = [&](CalibrationStore& s) {
    if (auto r = s.save_factory(factory1); !r) return r;
    return s.save_self(self);
  };
  const SweepCounts counts = sweep(setup, save_factory_op(factory2), self, factory2);
  EXPECT_EQ(counts.steps, expected_steps(factory2.size()));
  EXPECT_GT(counts.old_outcomes, 0u);
}

TEST(StorePowerLossTest, Restore) {
  const auto factory = make_record(21, 100);
  const auto first = make_record(22, 300);
  const auto second = make_record(23, 310);
  const Operation setup = [&](CalibrationStore& s) {
    if (auto r = s.save_factory(factory); !r) return r;
    if (auto r = s.save_self(first); !r) return r;
    return s.save_self(second);
  };
  const Operation restore = [](CalibrationStore& s) { return s.restore_previous(); };
  const SweepCounts counts = sweep(setup, restore, second, first);
  EXPECT_EQ(counts.steps, expected_steps(first.size()));
  EXPECT_GT(counts.old_outcomes, 0u);
}

TEST(StorePowerLossTest, MaintenanceKeyIsOldOrNew) {
  std::array<std::byte, protocol::kMaintenanceSaltBytes> salt{};
  salt.fill(std::byte{0x3C});
  PowerCutFlash base(kSlotCount, kBlockBytes);
  {
    CalibrationStore store(base);
    ASSERT_TRUE(store.mount().ok());
    ASSERT_TRUE(store.save_maintenance_key(protocol::make_maintenance_key("old-code", salt)).ok());
  }
  const auto new_key = protocol::make_maintenance_key("new-code", salt);
  std::size_t steps = 0;
  {
    PowerCutFlash flash = base;
    CalibrationStore store(flash);
    ASSERT_TRUE(store.mount().ok());
    flash.reset_step_count();
    ASSERT_TRUE(store.save_maintenance_key(new_key).ok());
    steps = flash.steps();
  }
  ASSERT_GT(steps, 0u);
  for (std::size_t cut = 0; cut < steps; ++cut) {
    PowerCutFlash flash = base;
    {
      CalibrationStore store(flash);
      ASSERT_TRUE(store.mount().ok());
      flash.cut_after(cut);
      EXPECT_FALSE(store.save_maintenance_key(new_key).ok());
    }
    flash.power_on();
    CalibrationStore store(flash);
    ASSERT_TRUE(store.mount().ok());
    const auto key = store.load_maintenance_key();
    ASSERT_TRUE(key.ok()) << "cut at step " << cut;
    EXPECT_TRUE(protocol::maintenance_code_matches(*key, "old-code") ||
                protocol::maintenance_code_matches(*key, "new-code"))
        << "cut at step " << cut;
  }
}

}  // namespace
}  // namespace zenith::firmware::store
