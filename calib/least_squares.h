// In-place Householder QR least squares for the two axes of a calibration model: one design
// matrix of shared regressor columns, optionally one extra column per axis, and the two
// right-hand sides, all in a caller-owned fixed-capacity matrix. Columns are equilibrated
// (scaled to unit norm) before the factorisation; rank and conditioning are checked. The
// shared columns are factorised once for both axes. No heap allocation.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>

#include "calib/calib_error.h"
#include "calib/result.h"

namespace zenith::calib {

// Rows (stars) the solver holds at most: 2048 rows of 10 doubles are 160 kB.
inline constexpr int kMaxLeastSquaresRows = 2048;
// Unknowns per axis at most (the 14-parameter model has 7 per axis).
inline constexpr int kMaxAxisUnknowns = 7;
// Shared columns + one extra column per axis + two right-hand sides.
inline constexpr int kMaxSystemColumns = kMaxAxisUnknowns - 1 + 2 + 2;

// Caller-owned storage of a system (too large for Eigen's bounded stack types); view() maps
// its first rows x cols doubles as a column-major matrix.
struct SystemStorage {
  std::array<double, static_cast<std::size_t>(kMaxLeastSquaresRows) * kMaxSystemColumns> data;

  Eigen::Map<Eigen::MatrixXd> view(int rows, int cols) {
    return Eigen::Map<Eigen::MatrixXd>(data.data(), rows, cols);
  }
};
using AxisVector = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxAxisUnknowns, 1>;
using AxisMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor,
                                 kMaxAxisUnknowns, kMaxAxisUnknowns>;

// Column layout of a system: [0, shared_columns) regressors common to both axes; if
// axis_columns, then one column used only by x and one used only by y; then rhs_x, rhs_y.
struct SystemLayout {
  int shared_columns = 3;
  bool axis_columns = false;

  int unknowns_per_axis() const { return shared_columns + (axis_columns ? 1 : 0); }
  int total_columns() const { return shared_columns + (axis_columns ? 2 : 0) + 2; }
  int rhs_x_column() const { return total_columns() - 2; }
  int rhs_y_column() const { return total_columns() - 1; }
};

// The solution of one axis.
struct AxisFit {
  AxisVector coefficients;  // in the units of the system's columns
  AxisMatrix r_inverse;     // R^-1 in the same units: covariance = sigma^2 R^-1 R^-T
  double residual_sum_squares = 0.0;
  double condition_number = 0.0;  // of the column-equilibrated design (Frobenius norm)
};

// A diagonal element of R below this times the largest, or a condition number above its
// inverse, makes the system rank deficient.
inline constexpr double kRankTolerance = 1e-10;

// Solves both axes of `system` (one row per star, laid out as `layout`), destroying it.
// kTooFewStars when rows < unknowns, kRankDeficient when a column is zero or the equilibrated
// matrix is rank deficient to kRankTolerance, kIllConditioned when its (Frobenius) condition
// number exceeds max_condition_number.
Status<CalibError> solve_two_axis_qr(Eigen::Ref<Eigen::MatrixXd> system, const SystemLayout& layout,
                                     double max_condition_number, AxisFit& fit_x, AxisFit& fit_y);

}  // namespace zenith::calib
