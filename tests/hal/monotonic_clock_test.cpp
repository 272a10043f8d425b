#include "hal/clock/monotonic/monotonic_clock.h"

#include <gtest/gtest.h>
#include <time.h>

namespace zenith::hal {
namespace {

TEST(MonotonicClock, FollowsClockMonotonicAndNeverGoesBack) {
  const MonotonicClock clock;
  timespec before{};
  ::clock_gettime(CLOCK_MONOTONIC, &before);
  const std::int64_t first_ns = clock.monotonic_ns();
  timespec sleep{0, 20'000'000};
  ::nanosleep(&sleep, nullptr);
  const std::int64_t second_ns = clock.monotonic_ns();
  const std::int64_t before_ns = std::int64_t{before.tv_sec} * 1'000'000'000 + before.tv_nsec;
  EXPECT_GE(first_ns, before_ns);
  EXPECT_LT(first_ns - before_ns, 1'000'000'000);
  EXPECT_GE(second_ns - first_ns, 20'000'000);
  std::int64_t last_ns = second_ns;
  for (int i = 0; i < 1000; ++i) {
    const std::int64_t now_ns = clock.monotonic_ns();
    ASSERT_GE(now_ns, last_ns);
    last_ns = now_ns;
  }
}

}  // namespace
}  // namespace zenith::hal
