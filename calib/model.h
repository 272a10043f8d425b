// The seed's calibration models between measured centred image coordinates (x, y) and
// reference coordinates (x', y'), both in px: eq. 7 (6 parameters) and eq. 8 (14 parameters),
// their decomposition (eq. 9), and the forward and inverse mappings.
//   x' - x = a x + b y + c [+ k14 x^2 + k15 x y + k16 y^2 + k17 x (x^2 + y^2)]
//   y' - y = d x + e y + f [+ k24 x^2 + k25 x y + k26 y^2 + k27 y (x^2 + y^2)]
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string_view>

#include "calib/calib_error.h"
#include "calib/result.h"

namespace zenith::calib {

enum class CalibrationModel : std::uint8_t {
  kSixParameter = 6,        // eq. 7: affine
  kFourteenParameter = 14,  // eq. 8: affine + tilt (quadratic) + third-order radial
};

std::string_view to_string(CalibrationModel model);

// Parameters in the seed's names and units: a, b, d, e dimensionless; c, f in px; k14, k15,
// k16, k24, k25, k26 in 1/px; k17, k27 in 1/px^2. The distortion terms are zero (and ignored)
// for the 6-parameter model.
struct ModelParams {
  CalibrationModel model = CalibrationModel::kSixParameter;
  double a = 0.0, b = 0.0, c = 0.0, d = 0.0, e = 0.0, f = 0.0;
  double k14 = 0.0, k15 = 0.0, k16 = 0.0, k17 = 0.0;
  double k24 = 0.0, k25 = 0.0, k26 = 0.0, k27 = 0.0;

  bool operator==(const ModelParams&) const = default;
};

// Eq. 9: axis rotations theta1, theta2 (rad) and axis scales m, n of the affine part.
struct AxisDecomposition {
  double theta1_rad = 0.0;
  double theta2_rad = 0.0;
  double m = 1.0;
  double n = 1.0;
};
AxisDecomposition decompose(const ModelParams& params);

// The identity model plus the affine part built from a decomposition (inverse of decompose,
// with offsets c, f in px): a = m cos t1 - 1, b = -n sin t2, d = m sin t1, e = n cos t2 - 1.
ModelParams affine_from_decomposition(const AxisDecomposition& axes, double c_px, double f_px);

// Forward mapping: measured (x, y) -> reference (x', y'), px.
Eigen::Vector2d reference_from_measured(const ModelParams& params,
                                        const Eigen::Vector2d& measured_px);

// d(x', y') / d(x, y) of the forward mapping at `measured_px`.
Eigen::Matrix2d reference_jacobian(const ModelParams& params, const Eigen::Vector2d& measured_px);

// Inverse mapping: reference (x', y') -> measured (x, y) by Newton steps from (x', y'),
// converged to 1e-9 px; kNotConverged when the model is singular there or does not converge.
Result<Eigen::Vector2d, CalibError> measured_from_reference(const ModelParams& params,
                                                            const Eigen::Vector2d& reference_px);

}  // namespace zenith::calib
