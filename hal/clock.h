// Clock: the monotonic time base that frame timestamps and timeouts use.
#pragma once

#include <time.h>

#include <cstdint>

namespace zenith::hal {

// ns since the clock's epoch of a clock_gettime() reading. time_t is 64-bit on every target
// (hal/linux_syscalls.cpp asserts it), so CLOCK_REALTIME past 2038-01-19 does not wrap.
inline std::int64_t timespec_ns(const timespec& time) {
  return std::int64_t{time.tv_sec} * 1'000'000'000 + time.tv_nsec;
}

class Clock {
 public:
  virtual ~Clock() = default;
  virtual std::int64_t monotonic_ns() const = 0;
};

}  // namespace zenith::hal
