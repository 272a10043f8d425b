#include "calib/model.h"

#include <Eigen/LU>
#include <cmath>

namespace zenith::calib {

std::string_view to_string(CalibrationModel model) {
  switch (model) {
    case CalibrationModel::kSixParameter:
      return "6-parameter";
    case CalibrationModel::kFourteenParameter:
      return "14-parameter";
  }
  return "unknown model";
}

AxisDecomposition decompose(const ModelParams& p) {
  // atan2 keeps the quadrant (eq. 9 writes atan) and stays defined when 1 + a or 1 + e is 0.
  AxisDecomposition axes;
  axes.theta1_rad = std::atan2(p.d, 1.0 + p.a);
  axes.theta2_rad = std::atan2(-p.b, 1.0 + p.e);
  axes.m = std::hypot(1.0 + p.a, p.d);
  axes.n = std::hypot(1.0 + p.e, p.b);
  return axes;
}

ModelParams affine_from_decomposition(const AxisDecomposition& axes, double c_px, double f_px) {
  ModelParams p;
  p.a = axes.m * std::cos(axes.theta1_rad) - 1.0;
  p.b = -axes.n * std::sin(axes.theta2_rad);
  p.c = c_px;
  p.d = axes.m * std::sin(axes.theta1_rad);
  p.e = axes.n * std::cos(axes.theta2_rad) - 1.0;
  p.f = f_px;
  return p;
}

Eigen::Vector2d reference_from_measured(const ModelParams& p, const Eigen::Vector2d& measured_px) {
  const double x = measured_px.x(), y = measured_px.y();
  double dx = p.a * x + p.b * y + p.c;
  double dy = p.d * x + p.e * y + p.f;
  if (p.model == CalibrationModel::kFourteenParameter) {
    const double r2 = x * x + y * y;
    dx += p.k14 * x * x + p.k15 * x * y + p.k16 * y * y + p.k17 * x * r2;
    dy += p.k24 * x * x + p.k25 * x * y + p.k26 * y * y + p.k27 * y * r2;
  }
  return {x + dx, y + dy};
}

Eigen::Matrix2d reference_jacobian(const ModelParams& p, const Eigen::Vector2d& measured_px) {
  const double x = measured_px.x(), y = measured_px.y();
  Eigen::Matrix2d j;
  j << 1.0 + p.a, p.b, p.d, 1.0 + p.e;
  if (p.model == CalibrationModel::kFourteenParameter) {
    j(0, 0) += 2.0 * p.k14 * x + p.k15 * y + p.k17 * (3.0 * x * x + y * y);
    j(0, 1) += p.k15 * x + 2.0 * p.k16 * y + 2.0 * p.k17 * x * y;
    j(1, 0) += 2.0 * p.k24 * x + p.k25 * y + 2.0 * p.k27 * x * y;
    j(1, 1) += p.k25 * x + 2.0 * p.k26 * y + p.k27 * (x * x + 3.0 * y * y);
  }
  return j;
}

Result<Eigen::Vector2d, CalibError> measured_from_reference(const ModelParams& params,
                                                            const Eigen::Vector2d& reference_px) {
  constexpr int kMaxNewtonSteps = 20;
  constexpr double kTolerancePx = 1e-9;
  if (!reference_px.allFinite()) return CalibError::kNonFiniteInput;
  Eigen::Vector2d measured = reference_px;
  for (int step = 0; step < kMaxNewtonSteps; ++step) {
    const Eigen::Matrix2d j = reference_jacobian(params, measured);
    const double det = j.determinant();
    if (!(std::abs(det) > 1e-12)) return CalibError::kNotConverged;
    const Eigen::Vector2d mismatch = reference_from_measured(params, measured) - reference_px;
    const Eigen::Vector2d update = j.inverse() * mismatch;
    measured -= update;
    if (!measured.allFinite()) return CalibError::kNotConverged;
    if (update.norm() < kTolerancePx) return measured;
  }
  return CalibError::kNotConverged;
}

}  // namespace zenith::calib
