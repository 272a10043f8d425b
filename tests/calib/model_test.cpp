#include "calib/model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace zenith::calib {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

ModelParams fourteen_parameter_example() {
  ModelParams p = affine_from_decomposition({3.0 * kDeg, 3.2 * kDeg, 1.004, 0.997}, 12.5, -7.25);
  p.model = CalibrationModel::kFourteenParameter;
  p.k14 = 2e-7, p.k15 = -1e-7, p.k16 = 3e-7, p.k17 = -3e-9;
  p.k24 = -2e-7, p.k25 = 1.5e-7, p.k26 = -1e-7, p.k27 = 2.5e-9;
  return p;
}

TEST(Model, DecompositionInvertsTheAffineParameters) {
  const AxisDecomposition in{-4.0 * kDeg, 6.5 * kDeg, 0.995, 1.012};
  const AxisDecomposition out = decompose(affine_from_decomposition(in, 1.0, 2.0));
  EXPECT_NEAR(out.theta1_rad, in.theta1_rad, 1e-15);
  EXPECT_NEAR(out.theta2_rad, in.theta2_rad, 1e-15);
  EXPECT_NEAR(out.m, in.m, 1e-15);
  EXPECT_NEAR(out.n, in.n, 1e-15);
}

TEST(Model, SixParameterIsEquationSeven) {
  ModelParams p;
  p.a = 0.001, p.b = -0.002, p.c = 3.0, p.d = 0.0015, p.e = -0.0005, p.f = -1.0;
  p.k17 = 1.0;  // ignored by the 6-parameter model
  const Eigen::Vector2d r = reference_from_measured(p, {100.0, -50.0});
  EXPECT_NEAR(r.x(), 100.0 + 0.1 + 0.1 + 3.0, 1e-12);
  EXPECT_NEAR(r.y(), -50.0 + 0.15 + 0.025 - 1.0, 1e-12);
}

TEST(Model, FourteenParameterIsEquationEight) {
  const ModelParams p = fourteen_parameter_example();
  const double x = 200.0, y = -150.0, r2 = x * x + y * y;
  const Eigen::Vector2d r = reference_from_measured(p, {x, y});
  EXPECT_NEAR(
      r.x() - x,
      p.a * x + p.b * y + p.c + p.k14 * x * x + p.k15 * x * y + p.k16 * y * y + p.k17 * x * r2,
      1e-12);
  EXPECT_NEAR(
      r.y() - y,
      p.d * x + p.e * y + p.f + p.k24 * x * x + p.k25 * x * y + p.k26 * y * y + p.k27 * y * r2,
      1e-12);
}

TEST(Model, JacobianMatchesFiniteDifferences) {
  const ModelParams p = fourteen_parameter_example();
  const Eigen::Vector2d m(-310.0, 240.0);
  const Eigen::Matrix2d j = reference_jacobian(p, m);
  constexpr double h = 1e-4;
  for (int axis = 0; axis < 2; ++axis) {
    Eigen::Vector2d step = Eigen::Vector2d::Zero();
    step(axis) = h;
    const Eigen::Vector2d numeric =
        (reference_from_measured(p, m + step) - reference_from_measured(p, m - step)) / (2 * h);
    EXPECT_NEAR((j.col(axis) - numeric).norm(), 0.0, 1e-8);
  }
}

TEST(Model, NewtonInverseRoundTripsOverTheFrame) {
  const ModelParams p = fourteen_parameter_example();
  for (double x = -383.5; x <= 383.5; x += 767.0 / 8) {
    for (double y = -287.5; y <= 287.5; y += 575.0 / 6) {
      const Eigen::Vector2d m(x, y);
      const auto back = measured_from_reference(p, reference_from_measured(p, m));
      ASSERT_TRUE(back.ok());
      EXPECT_NEAR((*back - m).norm(), 0.0, 1e-8);
    }
  }
}

TEST(Model, SingularModelDoesNotConverge) {
  ModelParams p;
  p.a = -1.0;  // x' no longer depends on x
  p.b = 0.0;
  const auto back = measured_from_reference(p, {10.0, 10.0});
  ASSERT_FALSE(back.ok());
  EXPECT_EQ(back.error(), CalibError::kNotConverged);
}

}  // namespace
}  // namespace zenith::calib
