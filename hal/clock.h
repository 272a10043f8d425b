// Clock: the monotonic time base that frame timestamps and timeouts use.
#pragma once

#include <cstdint>

namespace zenith::hal {

class Clock {
 public:
  virtual ~Clock() = default;
  virtual std::int64_t monotonic_ns() const = 0;
};

}  // namespace zenith::hal
