// Proves that solve_calibration, the calibration record and its mapping use no heap: this test
// binary replaces the global operator new (and, where the C library allows and no sanitizer
// owns malloc, malloc/calloc/realloc, which Eigen uses) with counting versions, and switches
// on Eigen's runtime no-malloc check around the calls.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <atomic>
#include <cstdlib>
#include <memory>
#include <new>
#include <random>
#include <vector>

#include "calib/calibration.h"
#include "calib/calibration_params.h"
#include "tests/calib/synthetic_sky.h"

namespace {

std::atomic<std::size_t> g_new_calls{0};
std::atomic<std::size_t> g_malloc_calls{0};

void* counted_new(std::size_t size) {
  g_new_calls.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}

void* counted_aligned_new(std::size_t size, std::align_val_t align) {
  g_new_calls.fetch_add(1, std::memory_order_relaxed);
  const auto alignment = static_cast<std::size_t>(align);
  const std::size_t rounded = (size + alignment - 1) / alignment * alignment;
  if (void* p = std::aligned_alloc(alignment, rounded == 0 ? alignment : rounded)) return p;
  throw std::bad_alloc();
}

}  // namespace

void* operator new(std::size_t size) { return counted_new(size); }
void* operator new[](std::size_t size) { return counted_new(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  g_new_calls.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(size == 0 ? 1 : size);
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  g_new_calls.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(size == 0 ? 1 : size);
}
void* operator new(std::size_t size, std::align_val_t align) {
  return counted_aligned_new(size, align);
}
void* operator new[](std::size_t size, std::align_val_t align) {
  return counted_aligned_new(size, align);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

#if defined(__SANITIZE_ADDRESS__)
#define ZENITH_COUNTS_MALLOC 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define ZENITH_COUNTS_MALLOC 0
#endif
#endif
#if !defined(ZENITH_COUNTS_MALLOC) && defined(__GLIBC__)
#define ZENITH_COUNTS_MALLOC 1
// glibc's own entry points: the replacements below count and forward to them, so blocks from
// either are freed by the same free().
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void* malloc(std::size_t size) {
  g_malloc_calls.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}
void* calloc(std::size_t count, std::size_t size) {
  g_malloc_calls.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(count, size);
}
void* realloc(void* p, std::size_t size) {
  g_malloc_calls.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, size);
}
}
#endif
#if !defined(ZENITH_COUNTS_MALLOC)
#define ZENITH_COUNTS_MALLOC 0
#endif

namespace zenith::calib {
namespace {

struct HeapCounts {
  std::size_t new_calls;
  std::size_t malloc_calls;
};
HeapCounts heap_counts() {
  return {g_new_calls.load(std::memory_order_relaxed),
          g_malloc_calls.load(std::memory_order_relaxed)};
}

TEST(NoAllocation, CountersSeeAllocations) {
  // The counters work: a vector and an Eigen dynamic matrix are counted.
  const HeapCounts before = heap_counts();
  auto vector = std::make_unique<std::vector<int>>(100, 1);
  EXPECT_GT(heap_counts().new_calls, before.new_calls);
  Eigen::MatrixXd m = Eigen::MatrixXd::Ones(30, 30);
  EXPECT_GT(heap_counts().new_calls + heap_counts().malloc_calls,
            before.new_calls + before.malloc_calls + 1);
  if (ZENITH_COUNTS_MALLOC) {
    EXPECT_GT(heap_counts().malloc_calls, before.malloc_calls);
  }
  EXPECT_EQ(m.sum(), 900.0);
  EXPECT_EQ(vector->size(), 100u);
}

TEST(NoAllocation, SolveRecordAndMappingUseNoHeap) {
  std::mt19937_64 rng(21);
  const testing::TruthCamera camera = testing::random_truth_camera(rng);
  std::vector<StarObservation> stars;
  std::vector<FrameObservation> frames(3);
  for (std::uint32_t f = 0; f < 3; ++f) {
    const auto frame_stars =
        testing::make_stars(camera, 70, f, Eigen::Matrix3d::Identity(), 0.05, rng, 100 * f);
    stars.insert(stars.end(), frame_stars.begin(), frame_stars.end());
  }
  stars[10].measured_px.x() += 5.0;  // an outlier, so the rejection passes run too
  frames[1].r_eq_from_ned = Eigen::Matrix3d::Identity();
  auto workspace = std::make_unique<CalibrationWorkspace>();
  auto solution = std::make_unique<CalibrationSolution>();
  std::array<std::byte, kCalibrationRecordSize> record{};

  for (const CalibrationModel model :
       {CalibrationModel::kSixParameter, CalibrationModel::kFourteenParameter}) {
    SolveOptions options;
    options.model = model;
    const HeapCounts before = heap_counts();
    Eigen::internal::set_is_malloc_allowed(false);
    const auto status = solve_calibration(stars, frames, options, *workspace, *solution);
    const CalibrationParams params = CalibrationParams::from_solution(*solution, options.optics);
    params.serialise(record);
    const auto parsed = CalibrationParams::parse(record);
    const Eigen::Vector3d dir_base = params.base_from_measured({120.0, -80.0});
    const auto back = params.measured_from_base(dir_base);
    const Eigen::Vector2d sigma = solution->predicted_sigma_px({383.5, 287.5});
    Eigen::internal::set_is_malloc_allowed(true);
    const HeapCounts after = heap_counts();

    ASSERT_TRUE(status.ok()) << to_string(status.error());
    EXPECT_GE(solution->quality.stars_rejected, 1u);
    ASSERT_TRUE(parsed.ok());
    ASSERT_TRUE(back.ok());
    EXPECT_NEAR((*back - Eigen::Vector2d(120.0, -80.0)).norm(), 0.0, 1e-8);
    EXPECT_GT(sigma.x(), 0.0);
    EXPECT_EQ(after.new_calls, before.new_calls) << to_string(model);
    EXPECT_EQ(after.malloc_calls, before.malloc_calls) << to_string(model);
  }
}

}  // namespace
}  // namespace zenith::calib
