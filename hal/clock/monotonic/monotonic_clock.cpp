#include "hal/clock/monotonic/monotonic_clock.h"

#include <time.h>

namespace zenith::hal {

std::int64_t MonotonicClock::monotonic_ns() const {
  timespec now{};
  // CLOCK_MONOTONIC cannot fail with a valid timespec pointer.
  ::clock_gettime(CLOCK_MONOTONIC, &now);
  return timespec_ns(now);
}

}  // namespace zenith::hal
