// Reference frames of docs/frames.md as rotations: the base attitude (heading,
// pitch, roll; aerospace Z-Y-X) between `ned` and `base`, and the nominal camera mounting
// between `base` and `cam`. Rotations are named R_to_from_from: v_to = R_to_from_from * v_from.
#pragma once

#include <Eigen/Core>

namespace zenith::calib {

// Attitude of the base relative to the local level frame, in radians. Zero = level with the
// fiducial mark to true north.
struct BaseAttitude {
  double heading_rad = 0.0;  // about z_ned (down), positive from north toward east
  double pitch_rad = 0.0;    // about the once-rotated y, positive nose up
  double roll_rad = 0.0;     // about x_base, positive starboard down
};

// R_base_from_ned for the Z-Y-X sequence heading, pitch, roll.
Eigen::Matrix3d r_base_from_ned(const BaseAttitude& attitude);

// Inverse of r_base_from_ned; pitch in [-pi/2, pi/2], heading in [0, 2 pi), roll in (-pi, pi].
BaseAttitude base_attitude_from(const Eigen::Matrix3d& r_base_from_ned);

// Nominal mounting: x_cam = x_base, y_cam = -y_base, z_cam = -z_base (the camera looks up).
Eigen::Matrix3d r_cam_from_base_nominal();

}  // namespace zenith::calib
