#include "firmware/sim/truth_camera.h"

#include <Eigen/Geometry>
#include <cmath>

namespace zenith::firmware {

const char* to_string(SimError error) {
  switch (error) {
    case SimError::kBehindCamera:
      return "direction is behind the camera";
    case SimError::kBadCamera:
      return "truth camera has non-finite or non-positive values";
    case SimError::kCatalogQuery:
      return "catalog cone search around the boresight failed";
    case SimError::kAstrometry:
      return "observing conditions rejected by the astrometry";
    case SimError::kBufferTooSmall:
      return "more stars in the field than the buffer holds";
  }
  return "unknown simulator error";
}

Eigen::Matrix3d TruthCamera::mounting(double boresight_rotation_rad, double tilt_x_rad,
                                      double tilt_y_rad) {
  const Eigen::Matrix3d nominal = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  const Eigen::Matrix3d tilt = (Eigen::AngleAxisd(tilt_y_rad, Eigen::Vector3d::UnitY()) *
                                Eigen::AngleAxisd(tilt_x_rad, Eigen::Vector3d::UnitX()) *
                                Eigen::AngleAxisd(boresight_rotation_rad, Eigen::Vector3d::UnitZ()))
                                   .toRotationMatrix();
  return tilt * nominal;
}

Result<Eigen::Vector2d, SimError> TruthCamera::centred_from_base(
    const Eigen::Vector3d& dir_base) const {
  const Eigen::Vector3d s = r_cam_from_base * dir_base;
  if (!(s.z() > 0.0)) return SimError::kBehindCamera;
  const double xn = s.x() / s.z();
  const double yn = s.y() / s.z();
  const double r2 = xn * xn + yn * yn;
  const double radial = 1.0 + k1 * r2 + k2 * r2 * r2;
  const double xd = xn * radial + 2.0 * p1 * xn * yn + p2 * (r2 + 2.0 * xn * xn);
  const double yd = yn * radial + p1 * (r2 + 2.0 * yn * yn) + 2.0 * p2 * xn * yn;
  return Eigen::Vector2d(Eigen::Vector2d(focal_length_x_px * xd, focal_length_y_px * yd) +
                         principal_point_px);
}

bool TruthCamera::valid() const {
  return r_cam_from_base.allFinite() && std::isfinite(focal_length_x_px) &&
         focal_length_x_px > 0.0 && std::isfinite(focal_length_y_px) && focal_length_y_px > 0.0 &&
         principal_point_px.allFinite() && std::isfinite(k1) && std::isfinite(k2) &&
         std::isfinite(p1) && std::isfinite(p2) && width_px > 0 && height_px > 0;
}

}  // namespace zenith::firmware
