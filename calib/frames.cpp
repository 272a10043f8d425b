#include "calib/frames.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace zenith::calib {

Eigen::Matrix3d r_base_from_ned(const BaseAttitude& attitude) {
  const double ch = std::cos(attitude.heading_rad), sh = std::sin(attitude.heading_rad);
  const double cp = std::cos(attitude.pitch_rad), sp = std::sin(attitude.pitch_rad);
  const double cr = std::cos(attitude.roll_rad), sr = std::sin(attitude.roll_rad);
  Eigen::Matrix3d r;
  r << cp * ch, cp * sh, -sp,                                   //
      sr * sp * ch - cr * sh, sr * sp * sh + cr * ch, sr * cp,  //
      cr * sp * ch + sr * sh, cr * sp * sh - sr * ch, cr * cp;
  return r;
}

BaseAttitude base_attitude_from(const Eigen::Matrix3d& r) {
  BaseAttitude attitude;
  attitude.pitch_rad = -std::asin(std::clamp(r(0, 2), -1.0, 1.0));
  attitude.heading_rad = std::atan2(r(0, 1), r(0, 0));
  if (attitude.heading_rad < 0.0) attitude.heading_rad += 2.0 * std::numbers::pi;
  attitude.roll_rad = std::atan2(r(1, 2), r(2, 2));
  return attitude;
}

Eigen::Matrix3d r_cam_from_base_nominal() { return Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal(); }

}  // namespace zenith::calib
