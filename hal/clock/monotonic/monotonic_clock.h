// MonotonicClock: the Clock backend on Linux CLOCK_MONOTONIC, the time base V4L2 buffer
// timestamps and poll timeouts use (not affected by setting the wall clock).
#pragma once

#include <cstdint>

#include "hal/clock.h"

namespace zenith::hal {

class MonotonicClock final : public Clock {
 public:
  // ns since an arbitrary start (boot); never goes backwards.
  std::int64_t monotonic_ns() const override;
};

}  // namespace zenith::hal
