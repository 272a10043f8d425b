#include "calib/least_squares.h"

#include <Eigen/Householder>
#include <array>

namespace zenith::calib {
namespace {

// Applies H = I - tau [1; v] [1; v]^T, v the essential part of the reflector stored in column
// `k` below row `row`, to rows row.. of the columns in [first, last): a dot product and an
// update per column. Eigen's applyHouseholderOnTheLeft evaluates tau * v into a temporary
// (alloca on Linux, the heap on bare metal); this needs no memory.
void apply_reflector(Eigen::Ref<Eigen::MatrixXd>& system, int k, int row, double tau, int first,
                     int last) {
  const int n = static_cast<int>(system.rows()) - row - 1;
  const auto v = system.col(k).segment(row + 1, n);
  for (int j = first; j < last; ++j) {
    auto column = system.col(j).segment(row, n + 1);
    const double s = tau * (column(0) + v.dot(column.tail(n)));
    column(0) -= s;
    column.tail(n) -= s * v;
  }
}

// Makes the reflector that zeroes column `k` below row `row` and applies it to the columns in
// [first, last).
void reflect(Eigen::Ref<Eigen::MatrixXd>& system, int k, int row, int first, int last,
             double& diagonal) {
  const int m = static_cast<int>(system.rows());
  double tau = 0.0;
  system.col(k).segment(row, m - row).makeHouseholderInPlace(tau, diagonal);
  apply_reflector(system, k, row, tau, first, last);
}

// Finishes one axis from the factorised system: R (with `extra_column` as its last column, or
// none when < 0), the right-hand side in `rhs_column`, and the column norms for un-scaling.
Status<CalibError> finish_axis(const Eigen::Ref<Eigen::MatrixXd>& system, int shared,
                               int extra_column, double extra_diagonal, int rhs_column,
                               const std::array<double, kMaxSystemColumns>& column_norm,
                               const std::array<double, kMaxSystemColumns>& shared_diagonal,
                               double max_condition_number, AxisFit& fit) {
  const int p = shared + (extra_column >= 0 ? 1 : 0);
  const int m = static_cast<int>(system.rows());
  AxisMatrix r = AxisMatrix::Zero(p, p);
  for (int j = 0; j < shared; ++j) {
    for (int i = 0; i < j; ++i) r(i, j) = system(i, j);
    r(j, j) = shared_diagonal[j];
  }
  if (extra_column >= 0) {
    for (int i = 0; i < shared; ++i) r(i, shared) = system(i, extra_column);
    r(shared, shared) = extra_diagonal;
  }

  // Frobenius-norm condition number ||R||_F ||R^-1||_F of the equilibrated matrix (an upper
  // bound of the 2-norm one within a factor p; an SVD of R would cost more than the QR).
  const auto upper = r.triangularView<Eigen::Upper>();
  const double min_diagonal = r.diagonal().cwiseAbs().minCoeff();
  if (!(min_diagonal > kRankTolerance * r.diagonal().cwiseAbs().maxCoeff())) {
    return CalibError::kRankDeficient;
  }
  fit.r_inverse = upper.solve(AxisMatrix::Identity(p, p));
  fit.condition_number = r.norm() * fit.r_inverse.norm();
  if (!(fit.condition_number < 1.0 / kRankTolerance)) return CalibError::kRankDeficient;
  if (!(fit.condition_number <= max_condition_number)) return CalibError::kIllConditioned;

  const AxisVector qtb = system.col(rhs_column).head(p);
  fit.coefficients = upper.solve(qtb);
  // The equilibrated system solved for D x; undo the column scaling D.
  for (int j = 0; j < p; ++j) {
    const double norm = column_norm[j < shared ? j : extra_column];
    fit.coefficients(j) /= norm;
    fit.r_inverse.row(j) /= norm;
  }
  fit.residual_sum_squares = system.col(rhs_column).tail(m - p).squaredNorm();
  return Status<CalibError>::success();
}

}  // namespace

Status<CalibError> solve_two_axis_qr(Eigen::Ref<Eigen::MatrixXd> system, const SystemLayout& layout,
                                     double max_condition_number, AxisFit& fit_x, AxisFit& fit_y) {
  const int m = static_cast<int>(system.rows());
  const int shared = layout.shared_columns;
  const int p = layout.unknowns_per_axis();
  const int regressors = layout.total_columns() - 2;
  const int total = layout.total_columns();
  if (system.cols() != total || shared < 1 || p > kMaxAxisUnknowns) {
    return CalibError::kInvalidInput;
  }
  if (m < p) return CalibError::kTooFewStars;

  std::array<double, kMaxSystemColumns> column_norm{};
  for (int j = 0; j < regressors; ++j) {
    column_norm[j] = system.col(j).norm();
    if (!(column_norm[j] > 0.0)) return CalibError::kRankDeficient;
    system.col(j) /= column_norm[j];
  }

  // The shared columns once for both axes, then each axis's own last column.
  std::array<double, kMaxSystemColumns> shared_diagonal{};
  for (int k = 0; k < shared; ++k) {
    reflect(system, k, k, k + 1, total, shared_diagonal[k]);
  }
  double diagonal_x = 0.0, diagonal_y = 0.0;
  if (layout.axis_columns) {
    const int rhs_x = layout.rhs_x_column();
    const int rhs_y = layout.rhs_y_column();
    if (m <= shared) return CalibError::kTooFewStars;
    // Only the matching right-hand side sees each axis's reflector.
    reflect(system, shared, shared, rhs_x, rhs_x + 1, diagonal_x);
    reflect(system, shared + 1, shared, rhs_y, rhs_y + 1, diagonal_y);
  }
  const int extra_x = layout.axis_columns ? shared : -1;
  const int extra_y = layout.axis_columns ? shared + 1 : -1;
  const auto status_x = finish_axis(system, shared, extra_x, diagonal_x, layout.rhs_x_column(),
                                    column_norm, shared_diagonal, max_condition_number, fit_x);
  if (!status_x) return status_x;
  return finish_axis(system, shared, extra_y, diagonal_y, layout.rhs_y_column(), column_norm,
                     shared_diagonal, max_condition_number, fit_y);
}

}  // namespace zenith::calib
