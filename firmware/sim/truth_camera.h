// TruthCamera: the physical camera the simulator images through — its pose in the base, focal
// length per axis, principal point and Brown-Conrady radial/tangential distortion. It is the
// "truth" a calibration has to recover; the firmware never knows it.
#pragma once

#include <Eigen/Core>

#include "calib/optics.h"
#include "calib/result.h"

namespace zenith::firmware {

enum class SimError : unsigned char {
  kBehindCamera,    // direction not in front of the lens
  kBadCamera,       // non-finite or non-positive camera values
  kCatalogQuery,    // the cone search around the boresight failed
  kAstrometry,      // the frame's observing conditions were rejected
  kBufferTooSmall,  // more stars in the field than the output holds
};

const char* to_string(SimError error);

struct TruthCamera {
  // v_cam = r_cam_from_base * v_base; nominal mounting of frames.md by default.
  Eigen::Matrix3d r_cam_from_base = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  double focal_length_x_px = calib::Optics{}.focal_length_x_px();
  double focal_length_y_px = calib::Optics{}.focal_length_y_px();
  Eigen::Vector2d principal_point_px = Eigen::Vector2d::Zero();  // centred coordinates
  // Distortion in normalised coordinates (x_n = s_x / s_z): radial k1 r^2 + k2 r^4,
  // tangential p1, p2 (Brown 1971 / Conrady form).
  double k1 = 0.0, k2 = 0.0, p1 = 0.0, p2 = 0.0;
  int width_px = 768;
  int height_px = 576;

  // Mounting from small angles: rotation about the boresight (z_cam), then tilt about x_cam and
  // y_cam, applied after the nominal mounting.
  static Eigen::Matrix3d mounting(double boresight_rotation_rad, double tilt_x_rad,
                                  double tilt_y_rad);

  // Centred image coordinates (frames.md) where a direction in `base` images.
  Result<Eigen::Vector2d, SimError> centred_from_base(const Eigen::Vector3d& dir_base) const;

  bool valid() const;
};

}  // namespace zenith::firmware
