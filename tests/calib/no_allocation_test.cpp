// Proves that solve_calibration, the calibration record and its mapping use no heap: the test
// binary counts every operator new and C allocation call (tests/support/heap_counter.h, in
// every build type), and Eigen's runtime no-malloc check is on around the calls too (it stops
// at the first Eigen allocation in builds with assertions).
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <memory>
#include <random>
#include <vector>

#include "calib/calibration.h"
#include "calib/calibration_params.h"
#include "tests/calib/synthetic_sky.h"
#include "tests/support/heap_counter.h"

namespace zenith::calib {
namespace {

TEST(NoAllocation, CounterSeesAllocations) {
  // The counter works: a vector and an Eigen dynamic matrix are counted.
  EXPECT_TRUE(test_heap::counts_allocations());
  const std::size_t before = test_heap::allocation_count();
  auto vector = std::make_unique<std::vector<int>>(100, 1);
  const std::size_t after_vector = test_heap::allocation_count();
  EXPECT_GE(after_vector, before + 2);
  Eigen::MatrixXd m = Eigen::MatrixXd::Ones(30, 30);
  EXPECT_GT(test_heap::allocation_count(), after_vector);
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
    const std::size_t before = test_heap::allocation_count();
    Eigen::internal::set_is_malloc_allowed(false);
    const auto status = solve_calibration(stars, frames, options, *workspace, *solution);
    const CalibrationParams params = CalibrationParams::from_solution(*solution, options.optics);
    params.serialise(record);
    const auto parsed = CalibrationParams::parse(record);
    const Eigen::Vector3d dir_base = params.base_from_measured({120.0, -80.0});
    const auto back = params.measured_from_base(dir_base);
    const Eigen::Vector2d sigma = solution->predicted_sigma_px({383.5, 287.5});
    Eigen::internal::set_is_malloc_allowed(true);
    const std::size_t after = test_heap::allocation_count();

    ASSERT_TRUE(status.ok()) << to_string(status.error());
    EXPECT_GE(solution->quality.stars_rejected, 1u);
    ASSERT_TRUE(parsed.ok());
    ASSERT_TRUE(back.ok());
    EXPECT_NEAR((*back - Eigen::Vector2d(120.0, -80.0)).norm(), 0.0, 1e-8);
    EXPECT_GT(sigma.x(), 0.0);
    EXPECT_EQ(after, before) << to_string(model);
  }
}

}  // namespace
}  // namespace zenith::calib
