#include "firmware/attitude/attitude_estimate.h"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <numbers>

namespace zenith::firmware {

const char* to_string(AttitudeError error) {
  switch (error) {
    case AttitudeError::kTooFewStars:
      return "fewer than two matched stars";
    case AttitudeError::kNonFiniteInput:
      return "a star direction or its sigma is not finite";
    case AttitudeError::kDegenerateGeometry:
      return "star directions are (nearly) parallel; attitude undetermined";
  }
  return "unknown attitude error";
}

namespace {

// Fisher information below this fraction of its largest eigenvalue means the rotation about
// some axis is not observable (stars on one line through the boresight, or one star).
constexpr double kMinInformationRatio = 1e-12;

double wrap_pi(double angle_rad) { return std::remainder(angle_rad, 2.0 * std::numbers::pi); }

// d(heading, pitch, roll) / d(small rotation about base axes), by central differences:
// R' = (I - [d]x) R for a base-frame rotation error d.
Eigen::Matrix3d hpr_jacobian(const Eigen::Matrix3d& r_base_from_ned) {
  constexpr double kStep = 1e-6;
  Eigen::Matrix3d jacobian;
  for (int axis = 0; axis < 3; ++axis) {
    const Eigen::Vector3d step = Eigen::Vector3d::Unit(axis) * kStep;
    const Eigen::Matrix3d plus =
        Eigen::AngleAxisd(step.norm(), step.normalized()).toRotationMatrix().transpose() *
        r_base_from_ned;
    const Eigen::Matrix3d minus =
        Eigen::AngleAxisd(step.norm(), step.normalized()).toRotationMatrix() * r_base_from_ned;
    const calib::BaseAttitude a = calib::base_attitude_from(plus);
    const calib::BaseAttitude b = calib::base_attitude_from(minus);
    jacobian(0, axis) = wrap_pi(a.heading_rad - b.heading_rad) / (2.0 * kStep);
    jacobian(1, axis) = wrap_pi(a.pitch_rad - b.pitch_rad) / (2.0 * kStep);
    jacobian(2, axis) = wrap_pi(a.roll_rad - b.roll_rad) / (2.0 * kStep);
  }
  return jacobian;
}

}  // namespace

Result<AttitudeEstimate, AttitudeError> estimate_attitude(std::span<const StarPair> stars,
                                                          bool scale_by_residuals) {
  if (stars.size() < 2) return AttitudeError::kTooFewStars;
  Eigen::Matrix3d attitude_profile = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d information = Eigen::Matrix3d::Zero();
  for (const StarPair& s : stars) {
    if (!s.dir_base.allFinite() || !s.dir_ned.allFinite() || !std::isfinite(s.sigma_rad) ||
        s.sigma_rad <= 0.0) {
      return AttitudeError::kNonFiniteInput;
    }
    const double w = 1.0 / (s.sigma_rad * s.sigma_rad);
    const Eigen::Vector3d b = s.dir_base.normalized();
    attitude_profile += w * b * s.dir_ned.normalized().transpose();
    information += w * (Eigen::Matrix3d::Identity() - b * b.transpose());
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> info_eigen(information);
  const Eigen::Vector3d info_values = info_eigen.eigenvalues();
  if (info_values(0) <= kMinInformationRatio * info_values(2)) {
    return AttitudeError::kDegenerateGeometry;
  }

  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(attitude_profile,
                                              Eigen::ComputeFullU | Eigen::ComputeFullV);
  const double sign = svd.matrixU().determinant() * svd.matrixV().determinant() < 0.0 ? -1.0 : 1.0;
  AttitudeEstimate out;
  out.r_base_from_ned =
      svd.matrixU() * Eigen::Vector3d(1.0, 1.0, sign).asDiagonal() * svd.matrixV().transpose();
  out.q_base_from_ned = Eigen::Quaterniond(out.r_base_from_ned);
  if (out.q_base_from_ned.w() < 0.0) out.q_base_from_ned.coeffs() *= -1.0;
  out.attitude = calib::base_attitude_from(out.r_base_from_ned);
  out.stars = stars.size();

  double chi2 = 0.0, sum_angle2 = 0.0;
  for (const StarPair& s : stars) {
    const Eigen::Vector3d predicted = out.r_base_from_ned * s.dir_ned.normalized();
    const double angle = std::atan2(s.dir_base.normalized().cross(predicted).norm(),
                                    s.dir_base.normalized().dot(predicted));
    sum_angle2 += angle * angle;
    chi2 += angle * angle / (s.sigma_rad * s.sigma_rad);
  }
  out.residual_rms_rad = std::sqrt(sum_angle2 / static_cast<double>(stars.size()));
  // Each star gives two angular measurements; the attitude takes three degrees of freedom.
  const double dof = 2.0 * static_cast<double>(stars.size()) - 3.0;
  const double variance_factor = scale_by_residuals && dof > 0.0 ? std::max(1.0, chi2 / dof) : 1.0;
  out.covariance_base_rad2 = information.inverse() * variance_factor;
  const Eigen::Matrix3d jacobian = hpr_jacobian(out.r_base_from_ned);
  const Eigen::Matrix3d covariance_hpr = jacobian * out.covariance_base_rad2 * jacobian.transpose();
  out.sigma_hpr_rad = covariance_hpr.diagonal().cwiseMax(0.0).cwiseSqrt();
  return out;
}

}  // namespace zenith::firmware
