#include "catalog/identification/attitude_fit.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <cassert>
#include <cmath>
#include <limits>

namespace zenith::catalog {

Eigen::Vector3d dir_cam_of(const Detection& detection, const IdentificationCamera& camera,
                           double focal_scale) {
  return Eigen::Vector3d(detection.x_px / (focal_scale * camera.focal_x_px),
                         detection.y_px / (focal_scale * camera.focal_y_px), 1.0)
      .normalized();
}

bool project_px(const Eigen::Matrix3d& r_cam_from_cat, double focal_scale,
                const IdentificationCamera& camera, const Eigen::Vector3d& dir_cat,
                Eigen::Vector2d& xy_px) {
  const Eigen::Vector3d c = r_cam_from_cat * dir_cat;
  if (c.z() <= 0.0) return false;
  xy_px = {focal_scale * camera.focal_x_px * c.x() / c.z(),
           focal_scale * camera.focal_y_px * c.y() / c.z()};
  return true;
}

Eigen::Matrix3d r_cam_from_cat_two_stars(const Eigen::Vector3d& u1_cam,
                                         const Eigen::Vector3d& u2_cam,
                                         const Eigen::Vector3d& v1_cat,
                                         const Eigen::Vector3d& v2_cat) {
  const auto basis = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    Eigen::Matrix3d m;
    m.col(0) = (a + b).normalized();
    m.col(1) = a.cross(b).normalized();
    m.col(2) = m.col(0).cross(m.col(1));
    return m;
  };
  return basis(u1_cam, u2_cam) * basis(v1_cat, v2_cat).transpose();
}

AttitudeFit fit_attitude_and_scale(std::span<const StarMatch> matches,
                                   std::span<const Detection> detections,
                                   std::span<const CatalogCandidate> candidates,
                                   const IdentificationCamera& camera, double initial_scale) {
  assert(matches.size() >= 2);
  AttitudeFit fit;
  fit.focal_scale = initial_scale;
  // The scale barely couples to the rotation over a 2 deg field: a few alternations converge.
  constexpr int kIterations = 4;
  for (int iteration = 0; iteration < kIterations; ++iteration) {
    Eigen::Matrix3d b = Eigen::Matrix3d::Zero();
    for (const StarMatch& m : matches) {
      b += dir_cam_of(detections[m.detection], camera, fit.focal_scale) *
           candidates[m.candidate].dir_cat.transpose();
    }
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(b, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
    d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0 ? -1.0 : 1.0;
    fit.r_cam_from_cat = svd.matrixU() * d * svd.matrixV().transpose();

    double num = 0.0, den = 0.0;
    for (const StarMatch& m : matches) {
      Eigen::Vector2d p;
      if (!project_px(fit.r_cam_from_cat, 1.0, camera, candidates[m.candidate].dir_cat, p)) {
        continue;
      }
      const Detection& det = detections[m.detection];
      num += det.x_px * p.x() + det.y_px * p.y();
      den += p.squaredNorm();
    }
    // Stars all at the centre do not constrain the scale: keep it.
    if (den > 1.0 && num > 0.0) fit.focal_scale = num / den;
  }
  double sum2 = 0.0;
  for (const StarMatch& m : matches) {
    Eigen::Vector2d p;
    const Detection& det = detections[m.detection];
    if (!project_px(fit.r_cam_from_cat, fit.focal_scale, camera, candidates[m.candidate].dir_cat,
                    p)) {
      sum2 += std::numeric_limits<double>::infinity();
      continue;
    }
    sum2 += (Eigen::Vector2d(det.x_px, det.y_px) - p).squaredNorm();
  }
  fit.residual_rms_px = std::sqrt(sum2 / static_cast<double>(matches.size()));
  return fit;
}

double log10_binomial_tail(std::size_t successes, std::size_t trials, double p) {
  assert(p > 0.0 && p < 1.0);
  if (successes == 0) return 0.0;
  if (successes > trials) return -std::numeric_limits<double>::infinity();
  const auto k = static_cast<double>(successes);
  const auto n = static_cast<double>(trials);
  // ln of the first term C(n, k) p^k (1-p)^(n-k), then the later terms by their ratios.
  const double ln_first = std::lgamma(n + 1.0) - std::lgamma(k + 1.0) - std::lgamma(n - k + 1.0) +
                          k * std::log(p) + (n - k) * std::log1p(-p);
  double sum = 1.0, term = 1.0;
  for (std::size_t x = successes; x < trials; ++x) {
    term *= static_cast<double>(trials - x) / static_cast<double>(x + 1) * p / (1.0 - p);
    sum += term;
  }
  return (ln_first + std::log(sum)) / std::log(10.0);
}

}  // namespace zenith::catalog
