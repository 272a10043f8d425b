#include "calib/least_squares.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

namespace zenith::calib {
namespace {

constexpr SystemLayout kFourteen{6, true};
constexpr SystemLayout kSix{3, false};

// Regressors of the 14-parameter model at (x, y) in whatever units x, y are given.
Eigen::Matrix<double, 1, 8> regressor_row(double x, double y) {
  const double r2 = x * x + y * y;
  Eigen::Matrix<double, 1, 8> row;
  row << x, y, 1.0, x * x, x * y, y * y, x * r2, y * r2;
  return row;
}

// The full design matrix of one axis (shared columns and that axis's own column).
Eigen::MatrixXd axis_design(const Eigen::MatrixXd& system, const SystemLayout& layout, int axis) {
  const int s = layout.shared_columns;
  Eigen::MatrixXd a(system.rows(), layout.unknowns_per_axis());
  a.leftCols(s) = system.leftCols(s);
  if (layout.axis_columns) a.col(s) = system.col(s + axis);
  return a;
}

double condition_number(const Eigen::MatrixXd& a) {
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(a);
  return svd.singularValues()(0) / svd.singularValues()(svd.singularValues().size() - 1);
}

// Stars uniformly over the frame in scaled coordinates (|u| <= 1, |v| <= 0.75) with noisy
// right-hand sides from a smooth mapping.
Eigen::MatrixXd random_system(const SystemLayout& layout, int rows, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> ux(-1.0, 1.0), uy(-0.75, 0.75);
  std::normal_distribution<double> noise(0.0, 0.05);
  Eigen::MatrixXd system(rows, layout.total_columns());
  for (int i = 0; i < rows; ++i) {
    const double u = ux(rng), v = uy(rng);
    const auto row = regressor_row(u, v);
    system.row(i).head(layout.total_columns() - 2) = row.head(layout.total_columns() - 2);
    system(i, layout.rhs_x_column()) =
        3.0 + 2.5 * u - 30.0 * v + 0.4 * u * u + 0.3 * row(6) + noise(rng);
    system(i, layout.rhs_y_column()) =
        -1.0 + 30.0 * u + 1.5 * v - 0.2 * u * v + 0.3 * row(7) + noise(rng);
  }
  return system;
}

void expect_relative_near(const Eigen::VectorXd& got, const Eigen::VectorXd& want, double tol) {
  ASSERT_EQ(got.size(), want.size());
  EXPECT_LE((got - want).norm(), tol * want.norm())
      << "got " << got.transpose() << "\nwant " << want.transpose();
}

TEST(LeastSquares, AgreesWithColPivHouseholderQrAndLongDoubleNormalEquations) {
  std::mt19937_64 rng(11);
  for (const SystemLayout& layout : {kSix, kFourteen}) {
    for (int rows : {20, 200, 2000}) {
      Eigen::MatrixXd system = random_system(layout, rows, rng);
      const Eigen::MatrixXd original = system;
      AxisFit fit_x, fit_y;
      ASSERT_TRUE(solve_two_axis_qr(system, layout, 1e8, fit_x, fit_y).ok());
      for (int axis = 0; axis < 2; ++axis) {
        const Eigen::MatrixXd a = axis_design(original, layout, axis);
        const Eigen::VectorXd b = original.col(layout.rhs_x_column() + axis);
        const Eigen::VectorXd want = a.colPivHouseholderQr().solve(b);
        const AxisFit& fit = axis == 0 ? fit_x : fit_y;
        expect_relative_near(fit.coefficients, want, 1e-9);

        using MatrixL = Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>;
        const MatrixL al = a.cast<long double>();
        const MatrixL normal = al.transpose() * al;
        const Eigen::Matrix<long double, Eigen::Dynamic, 1> rhs =
            al.transpose() * b.cast<long double>();
        const Eigen::VectorXd reference = normal.ldlt().solve(rhs).cast<double>();
        expect_relative_near(fit.coefficients, reference, 1e-9);

        // R^-1 R^-T is (A^T A)^-1.
        const Eigen::MatrixXd cov = fit.r_inverse * fit.r_inverse.transpose();
        const Eigen::MatrixXd want_cov = (a.transpose() * a).inverse();
        EXPECT_LE((cov - want_cov).norm(), 1e-9 * want_cov.norm());
        EXPECT_NEAR(fit.residual_sum_squares, (a * want - b).squaredNorm(),
                    1e-9 * (a * want - b).squaredNorm());
        // Frobenius condition number of the equilibrated design: ||A||_F = sqrt(p) (unit
        // columns) times ||A^+||_F = sqrt(trace((A^T A)^-1)); at least the 2-norm one.
        const Eigen::MatrixXd equilibrated = a * a.colwise().norm().cwiseInverse().asDiagonal();
        const double cond_f =
            std::sqrt(static_cast<double>(a.cols()) *
                      (equilibrated.transpose() * equilibrated).inverse().trace());
        EXPECT_NEAR(fit.condition_number, cond_f, 1e-9 * cond_f);
        EXPECT_GE(fit.condition_number, condition_number(equilibrated) * (1.0 - 1e-12));
      }
    }
  }
}

TEST(LeastSquares, StaysAccurateWhereRawPixelNormalEquationsFail) {
  // A 14-parameter mapping with 0.05 px noise at 200 stars in a square of side `width` px in
  // one corner of the frame. Normal equations on raw pixel indices (0..767) square the
  // condition number; the solver works in centred coordinates scaled to [-1, 1] with
  // equilibrated columns. Reference: Eigen's ColPivHouseholderQR in long double. Compared:
  // the fitted mapping at the four frame corners. Over the full frame both are fine (the
  // pivoted LDLT is scale-invariant); as the stars cover less of the frame the normal
  // equations lose digits with cond^2, the QR only with cond.
  const double scale_px = 384.0;
  Eigen::VectorXd truth(7);
  truth << 2e-3, -0.05, 12.0, 3e-7, -2e-7, 1e-7, -4e-9;
  const auto phi = [](double x, double y) {
    const auto row = regressor_row(x, y);
    Eigen::VectorXd v(7);
    v << row.head(6).transpose(), row(6);
    return v;
  };
  std::printf(
      "width px | cond raw | cond raw^2 | cond_F scaled+equilibrated | corner error: "
      "normal eq. raw px | in-place QR\n");
  for (const double width : {767.0, 300.0, 150.0, 80.0}) {
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> ux(383.5 - width, 383.5);
    std::uniform_real_distribution<double> uy(287.5 - 0.75 * width, 287.5);
    std::normal_distribution<double> noise(0.0, 0.05);
    const int rows = 200;
    Eigen::MatrixXd raw(rows, 7);
    Eigen::MatrixXd scaled(rows, kFourteen.total_columns());
    Eigen::VectorXd b(rows);
    for (int i = 0; i < rows; ++i) {
      const double x = ux(rng), y = uy(rng);
      b(i) = phi(x, y).dot(truth) + noise(rng);
      raw.row(i) = phi(x + 383.5, y + 287.5).transpose();
      scaled.row(i).head(8) = regressor_row(x / scale_px, y / scale_px);
      scaled(i, kFourteen.rhs_x_column()) = b(i);
      scaled(i, kFourteen.rhs_y_column()) = b(i);
    }
    using MatrixL = Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>;
    const MatrixL design_l = axis_design(scaled, kFourteen, 0).cast<long double>();
    const Eigen::VectorXd reference =
        design_l.colPivHouseholderQr().solve(b.cast<long double>()).cast<double>();
    const Eigen::VectorXd normal_raw = (raw.transpose() * raw).ldlt().solve(raw.transpose() * b);
    const double cond_raw = condition_number(raw);
    AxisFit fit_x, fit_y;
    ASSERT_TRUE(solve_two_axis_qr(scaled, kFourteen, 1e12, fit_x, fit_y).ok());

    double error_qr = 0.0, error_normal = 0.0;
    for (const double cx : {-383.5, 383.5}) {
      for (const double cy : {-287.5, 287.5}) {
        const Eigen::VectorXd at = phi(cx / scale_px, cy / scale_px);
        const double want = at.dot(reference);
        error_qr = std::max(error_qr, std::abs(at.dot(fit_x.coefficients) - want));
        error_normal =
            std::max(error_normal, std::abs(phi(cx + 383.5, cy + 287.5).dot(normal_raw) - want));
      }
    }
    std::printf("%8.0f | %8.3g | %10.3g | %24.3g | %17.3g px | %.3g px\n", width, cond_raw,
                cond_raw * cond_raw, fit_x.condition_number, error_normal, error_qr);
    EXPECT_LT(error_qr, 1e-9) << width;
    if (width == 80.0) {
      EXPECT_GT(cond_raw * cond_raw, 1e20);
      EXPECT_GT(error_normal, 1e-4);  // unusable for a 0.01 px calibration
      EXPECT_GT(error_normal, 1e5 * error_qr);
    }
  }
}

TEST(LeastSquares, BothAxesShareTheFactorisationOfTheSixParameterModel) {
  // Same design, two right-hand sides: one R, so the two axes' R^-1 are identical.
  std::mt19937_64 rng(3);
  Eigen::MatrixXd system = random_system(kSix, 30, rng);
  AxisFit fit_x, fit_y;
  ASSERT_TRUE(solve_two_axis_qr(system, kSix, 1e8, fit_x, fit_y).ok());
  EXPECT_EQ(fit_x.r_inverse, fit_y.r_inverse);
}

TEST(LeastSquares, RankDeficientAndTooFewRows) {
  std::mt19937_64 rng(4);
  Eigen::MatrixXd collinear = random_system(kFourteen, 40, rng);
  collinear.col(1) = 0.5 * collinear.col(0);  // v = u / 2: stars on a line
  for (int i = 0; i < 40; ++i) {
    const auto row = regressor_row(collinear(i, 0), collinear(i, 1));
    collinear.row(i).head(8) = row;
  }
  AxisFit fit_x, fit_y;
  const auto rank = solve_two_axis_qr(collinear, kFourteen, 1e8, fit_x, fit_y);
  ASSERT_FALSE(rank.ok());
  EXPECT_EQ(rank.error(), CalibError::kRankDeficient);

  Eigen::MatrixXd few = random_system(kFourteen, 6, rng);
  const auto too_few = solve_two_axis_qr(few, kFourteen, 1e8, fit_x, fit_y);
  ASSERT_FALSE(too_few.ok());
  EXPECT_EQ(too_few.error(), CalibError::kTooFewStars);

  Eigen::MatrixXd zero_column = random_system(kSix, 10, rng);
  zero_column.col(0).setZero();
  const auto zero = solve_two_axis_qr(zero_column, kSix, 1e8, fit_x, fit_y);
  ASSERT_FALSE(zero.ok());
  EXPECT_EQ(zero.error(), CalibError::kRankDeficient);
}

TEST(LeastSquares, ConditionNumberAboveTheLimitIsRefused) {
  // Stars in a 20 x 20 px patch of one corner: the system is solvable but badly conditioned;
  // a limit below its condition number refuses it, one above accepts it.
  std::mt19937_64 rng(6);
  std::uniform_real_distribution<double> patch(0.9, 0.95);
  Eigen::MatrixXd corner(40, kFourteen.total_columns());
  for (int i = 0; i < 40; ++i) {
    corner.row(i).head(8) = regressor_row(patch(rng), patch(rng) - 0.2);
    corner(i, 8) = patch(rng);
    corner(i, 9) = patch(rng);
  }
  Eigen::MatrixXd copy = corner;
  AxisFit fit_x, fit_y;
  ASSERT_TRUE(solve_two_axis_qr(copy, kFourteen, 1e12, fit_x, fit_y).ok());
  std::printf("condition number of a 20 px corner patch, 14 parameters: %.3g\n",
              fit_x.condition_number);
  EXPECT_GT(fit_x.condition_number, 1e4);
  const auto status =
      solve_two_axis_qr(corner, kFourteen, 0.5 * fit_x.condition_number, fit_x, fit_y);
  ASSERT_FALSE(status.ok());
  EXPECT_EQ(status.error(), CalibError::kIllConditioned);
}

}  // namespace
}  // namespace zenith::calib
