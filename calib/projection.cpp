#include "calib/projection.h"

#include <cmath>

#include "calib/frames.h"

namespace zenith::calib {

Result<Eigen::Vector2d, CalibError> reference_from_base(const Eigen::Vector3d& dir_base,
                                                        const Optics& optics) {
  if (!dir_base.allFinite()) return CalibError::kNonFiniteInput;
  const Eigen::Vector3d s_cam0 = r_cam_from_base_nominal() * dir_base;
  // A direction at or below the tangent plane has no gnomonic image; the guard is relative so
  // that non-unit inputs behave the same.
  if (!(s_cam0.z() > 1e-12 * s_cam0.norm())) return CalibError::kBelowHorizon;
  return Eigen::Vector2d(optics.focal_length_x_px() * s_cam0.x() / s_cam0.z(),
                         optics.focal_length_y_px() * s_cam0.y() / s_cam0.z());
}

Result<Eigen::Vector2d, CalibError> reference_from_ned(const Eigen::Vector3d& dir_ned,
                                                       const Eigen::Matrix3d& r_base_from_ned,
                                                       const Optics& optics) {
  if (!r_base_from_ned.allFinite()) return CalibError::kNonFiniteInput;
  return reference_from_base(r_base_from_ned * dir_ned, optics);
}

Eigen::Vector3d base_from_reference(const Eigen::Vector2d& reference_px, const Optics& optics) {
  const Eigen::Vector3d s_cam0(reference_px.x() / optics.focal_length_x_px(),
                               reference_px.y() / optics.focal_length_y_px(), 1.0);
  return r_cam_from_base_nominal().transpose() * s_cam0.normalized();
}

Result<StandardCoordinates, CalibError> zenith_standard_coordinates(double alpha_rad,
                                                                    double delta_rad,
                                                                    double alpha0_rad,
                                                                    double delta0_rad) {
  if (!std::isfinite(alpha_rad) || !std::isfinite(delta_rad) || !std::isfinite(alpha0_rad) ||
      !std::isfinite(delta0_rad)) {
    return CalibError::kNonFiniteInput;
  }
  const double dalpha = alpha_rad - alpha0_rad;
  const double denominator = std::sin(delta0_rad) * std::sin(delta_rad) +
                             std::cos(delta0_rad) * std::cos(delta_rad) * std::cos(dalpha);
  if (!(denominator > 1e-12)) return CalibError::kBelowHorizon;
  StandardCoordinates standard;
  standard.mu = std::cos(delta_rad) * std::sin(dalpha) / denominator;
  standard.nu = (std::cos(delta0_rad) * std::sin(delta_rad) -
                 std::sin(delta0_rad) * std::cos(delta_rad) * std::cos(dalpha)) /
                denominator;
  return standard;
}

Result<Eigen::Vector2d, CalibError> zenith_reference(double alpha_rad, double delta_rad,
                                                     double alpha0_rad, double delta0_rad,
                                                     const Optics& optics) {
  const auto standard = zenith_standard_coordinates(alpha_rad, delta_rad, alpha0_rad, delta0_rad);
  if (!standard) return standard.error();
  return Eigen::Vector2d(optics.focal_length_x_px() * standard->nu,
                         -optics.focal_length_y_px() * standard->mu);
}

}  // namespace zenith::calib
