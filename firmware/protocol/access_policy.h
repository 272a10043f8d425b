// AccessPolicy: which commands need an UNLOCK with the maintenance code, how long an unlock
// lasts, and the growing delay after failed UNLOCKs. Pure policy: the caller passes the
// monotonic time (hal::Clock::monotonic_ns) and the stored MaintenanceKey.
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>

#include "calib/result.h"
#include "firmware/protocol/command.h"
#include "firmware/protocol/sha256.h"

namespace zenith::firmware::protocol {

class AccessPolicy {
 public:
  // An UNLOCK lasts this long after it succeeded.
  static constexpr std::int64_t kUnlockValidityNs = 10LL * 60 * 1'000'000'000;
  // After the n-th failed UNLOCK in a row, further UNLOCKs are refused for
  // kFirstLockoutNs * 2^(n-1), at most kMaxLockoutNs.
  static constexpr std::int64_t kFirstLockoutNs = 1'000'000'000;
  static constexpr std::int64_t kMaxLockoutNs = 5LL * 60 * 1'000'000'000;

  // True for the commands that need a valid UNLOCK: CAL.FACTORY, CAL.RESTORE, SET.OPTICS.
  static bool needs_unlock(CommandId id);

  // The key UNLOCK checks against; without one every UNLOCK is refused.
  void set_key(const std::optional<MaintenanceKey>& key) { key_ = key; }

  // May `id` run now? kLocked when it needs an unlock that is absent or expired.
  Status<NakCode> authorize(CommandId id, std::int64_t now_ns) const;

  // Checks `code`: success unlocks until now_ns + kUnlockValidityNs and clears the failure
  // count; kBadCode counts a failure and starts the lockout; kRateLimited (during a lockout,
  // the code is not even checked) and kNoMaintenanceCode change nothing.
  Status<NakCode> unlock(std::string_view code, std::int64_t now_ns);

  // Ends an unlock early (e.g. after the factory calibration it allowed).
  void lock() { unlocked_until_ns_.reset(); }

  bool unlocked(std::int64_t now_ns) const;
  std::uint32_t failed_attempts() const { return failed_attempts_; }
  // Time until an UNLOCK will be checked again (0 when it would be now).
  std::int64_t lockout_remaining_ns(std::int64_t now_ns) const;

 private:
  std::optional<MaintenanceKey> key_;
  std::optional<std::int64_t> unlocked_until_ns_;
  std::optional<std::int64_t> locked_out_until_ns_;
  std::uint32_t failed_attempts_ = 0;
};

}  // namespace zenith::firmware::protocol
