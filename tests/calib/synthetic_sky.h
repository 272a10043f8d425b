// Test support for the calibration tests: a "truth" camera (rotation about the boresight, tilt,
// focal-length and pixel-scale errors, principal point offset, radial and tangential
// distortion) mounted on the base, and star sets seen through it with centroid noise.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <vector>

#include "calib/calibration.h"
#include "calib/frames.h"
#include "calib/projection.h"

namespace zenith::calib::testing {

inline constexpr double kDeg = std::numbers::pi / 180.0;

struct TruthCamera {
  Optics optics;                        // nominal optics (as the calibration assumes)
  double boresight_rotation_rad = 0.0;  // about z_cam
  double tilt_x_rad = 0.0;              // of the camera about x_cam0
  double tilt_y_rad = 0.0;              // of the camera about y_cam0
  double focal_scale_x = 1.0;           // true F_x / nominal F_x
  double focal_scale_y = 1.0;           // true F_y / nominal F_y
  Eigen::Vector2d principal_point_px = Eigen::Vector2d::Zero();  // centred px
  double radial_k1 = 0.0;      // 1/px^2: ideal = d (1 + k1 r^2), r about the principal point
  double tangential_p1 = 0.0;  // 1/px (Brown)
  double tangential_p2 = 0.0;  // 1/px

  Eigen::Matrix3d r_cam_from_base() const {
    const Eigen::Matrix3d tilt = (Eigen::AngleAxisd(tilt_x_rad, Eigen::Vector3d::UnitX()) *
                                  Eigen::AngleAxisd(tilt_y_rad, Eigen::Vector3d::UnitY()))
                                     .toRotationMatrix();
    const Eigen::Matrix3d spin =
        Eigen::AngleAxisd(boresight_rotation_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    return tilt * spin * r_cam_from_base_nominal();
  }

  // Ideal (undistorted) image point in true pixels for a measured centred centroid.
  Eigen::Vector2d ideal_from_measured(const Eigen::Vector2d& measured_px) const {
    const Eigen::Vector2d d = measured_px - principal_point_px;
    const double r2 = d.squaredNorm();
    return {d.x() * (1.0 + radial_k1 * r2) + 2.0 * tangential_p1 * d.x() * d.y() +
                tangential_p2 * (r2 + 2.0 * d.x() * d.x()),
            d.y() * (1.0 + radial_k1 * r2) + tangential_p1 * (r2 + 2.0 * d.y() * d.y()) +
                2.0 * tangential_p2 * d.x() * d.y()};
  }

  // Unit direction in base of the star imaged at `measured_px` (no noise).
  Eigen::Vector3d base_from_measured(const Eigen::Vector2d& measured_px) const {
    const Eigen::Vector2d ideal = ideal_from_measured(measured_px);
    const Eigen::Vector3d s_cam(ideal.x() / (focal_scale_x * optics.focal_length_x_px()),
                                ideal.y() / (focal_scale_y * optics.focal_length_y_px()), 1.0);
    return r_cam_from_base().transpose() * s_cam.normalized();
  }

  // The true calibration mapping: measured centred px -> reference (x', y') px.
  Eigen::Vector2d reference_from_measured(const Eigen::Vector2d& measured_px) const {
    return *reference_from_base(base_from_measured(measured_px), optics);
  }

  // Measured centred px of a direction in base (Newton on reference_from_measured).
  Eigen::Vector2d measured_from_base(const Eigen::Vector3d& dir_base) const {
    const Eigen::Vector2d target = *reference_from_base(dir_base, optics);
    Eigen::Vector2d m = Eigen::Vector2d::Zero();
    for (int step = 0; step < 30; ++step) {
      const Eigen::Vector2d f = reference_from_measured(m) - target;
      constexpr double h = 1e-3;
      Eigen::Matrix2d j;
      j.col(0) = (reference_from_measured(m + Eigen::Vector2d(h, 0)) - f - target) / h;
      j.col(1) = (reference_from_measured(m + Eigen::Vector2d(0, h)) - f - target) / h;
      m -= j.inverse() * f;
      if (f.norm() < 1e-10) break;
    }
    return m;
  }
};

// A camera with every error the "Done when" list names, drawn uniformly within its bounds:
// rotation about the boresight up to +-10 deg, tilt up to 1 deg, focal length off by up to
// 1 %, pixel aspect off by up to 0.5 %, principal point up to +-5 px, radial distortion up to
// 0.5 px and tangential up to 0.3 px at the frame corners.
inline TruthCamera random_truth_camera(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  TruthCamera camera;
  camera.boresight_rotation_rad = 10.0 * kDeg * unit(rng);
  camera.tilt_x_rad = 0.7 * kDeg * unit(rng);
  camera.tilt_y_rad = 0.7 * kDeg * unit(rng);
  camera.focal_scale_x = 1.0 + 0.01 * unit(rng);
  camera.focal_scale_y = camera.focal_scale_x * (1.0 + 0.005 * unit(rng));
  camera.principal_point_px = Eigen::Vector2d(5.0 * unit(rng), 5.0 * unit(rng));
  const double corner_r_px = std::hypot(383.5, 287.5);
  camera.radial_k1 = 0.5 * unit(rng) / std::pow(corner_r_px, 3);
  camera.tangential_p1 = 0.1 * unit(rng) / (corner_r_px * corner_r_px);
  camera.tangential_p2 = 0.1 * unit(rng) / (corner_r_px * corner_r_px);
  return camera;
}

// `count` stars spread uniformly over the frame of `camera` (5 px margin), seen from a base
// with attitude r_base_from_ned, measured with Gaussian centroid noise sigma_px per axis.
inline std::vector<StarObservation> make_stars(const TruthCamera& camera, int count,
                                               std::uint32_t frame_index,
                                               const Eigen::Matrix3d& r_base_from_ned,
                                               double sigma_px, std::mt19937_64& rng,
                                               std::uint32_t first_id = 1) {
  const double hx = 0.5 * (camera.optics.width_px - 1) - 5.0;
  const double hy = 0.5 * (camera.optics.height_px - 1) - 5.0;
  std::uniform_real_distribution<double> ux(-hx, hx), uy(-hy, hy);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<StarObservation> stars;
  for (int k = 0; k < count; ++k) {
    const Eigen::Vector2d true_px(ux(rng), uy(rng));
    StarObservation star;
    star.frame_index = frame_index;
    star.star_id = first_id + static_cast<std::uint32_t>(k);
    star.dir_ned = r_base_from_ned.transpose() * camera.base_from_measured(true_px);
    star.measured_px = true_px + sigma_px * Eigen::Vector2d(noise(rng), noise(rng));
    stars.push_back(star);
  }
  return stars;
}

// RMS over a 17 x 13 grid covering the frame of |fitted - true| mapping error, px.
inline double mapping_rms_error_px(const ModelParams& params, const TruthCamera& camera) {
  const Eigen::Matrix<double, 2, 4> corners = camera.optics.corners_centred_px();
  double sum = 0.0;
  int count = 0;
  for (int i = 0; i <= 16; ++i) {
    for (int j = 0; j <= 12; ++j) {
      const Eigen::Vector2d m(corners(0, 0) + (corners(0, 1) - corners(0, 0)) * i / 16.0,
                              corners(1, 0) + (corners(1, 2) - corners(1, 0)) * j / 12.0);
      sum += (reference_from_measured(params, m) - camera.reference_from_measured(m)).squaredNorm();
      ++count;
    }
  }
  return std::sqrt(sum / count);
}

}  // namespace zenith::calib::testing
