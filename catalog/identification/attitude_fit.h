// Camera geometry of identification and the fit of an attitude and a focal-length scale to
// hypothesised star matches: Wahba's problem solved by SVD, alternated with the linear
// least-squares focal scale of the gnomonic projection x = s F_x c_x / c_z, y = s F_y c_y / c_z.
#pragma once

#include <Eigen/Core>
#include <span>

#include "catalog/identification/identification_types.h"

namespace zenith::catalog {

// Unit vector in `cam` of a detection, for focal lengths focal_scale * (F_x, F_y).
Eigen::Vector3d dir_cam_of(const Detection& detection, const IdentificationCamera& camera,
                           double focal_scale);

// Centred image coordinates (px) of the `cat` direction under the attitude and focal scale;
// false when the direction is not in front of the camera.
bool project_px(const Eigen::Matrix3d& r_cam_from_cat, double focal_scale,
                const IdentificationCamera& camera, const Eigen::Vector3d& dir_cat,
                Eigen::Vector2d& xy_px);

// Rotation from two direction pairs (u1, u2 in `cam` for v1, v2 in `cat`), splitting the
// error between both stars (bisector and normal as the first two axes).
Eigen::Matrix3d r_cam_from_cat_two_stars(const Eigen::Vector3d& u1_cam,
                                         const Eigen::Vector3d& u2_cam,
                                         const Eigen::Vector3d& v1_cat,
                                         const Eigen::Vector3d& v2_cat);

struct AttitudeFit {
  Eigen::Matrix3d r_cam_from_cat = Eigen::Matrix3d::Identity();
  double focal_scale = 1.0;
  double residual_rms_px = 0.0;
};

// Least-squares attitude and focal scale for the matches (at least two, not all the same
// star), starting from `initial_scale`. Residuals are measured in the image, in pixels.
AttitudeFit fit_attitude_and_scale(std::span<const StarMatch> matches,
                                   std::span<const Detection> detections,
                                   std::span<const CatalogCandidate> candidates,
                                   const IdentificationCamera& camera, double initial_scale);

// log10 of P(X >= successes) for X ~ Binomial(trials, p), 0 < p < 1; -infinity when
// successes > trials.
double log10_binomial_tail(std::size_t successes, std::size_t trials, double p);

}  // namespace zenith::catalog
