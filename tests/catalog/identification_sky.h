// Test support for star identification: frames of detections simulated from a star field (a
// uniform random field with a realistic magnitude distribution, or the real catalog's cone
// search) through a truth camera with mounting error, random roll, focal-length error,
// radial distortion, principal-point offset, centroid noise, missing and spurious stars.
#pragma once

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <iterator>
#include <numbers>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "catalog/catalog.h"
#include "catalog/identification/star_identifier.h"

namespace zenith::catalog::testing {

inline constexpr double kDeg = std::numbers::pi / 180.0;
inline constexpr double kArcsec = kDeg / 3600.0;

// The catalog cone around a direction: candidates as the identifier takes them.
using ConeSource =
    std::function<std::vector<CatalogCandidate>(const Eigen::Vector3d& centre, double radius_rad)>;

inline Eigen::Vector3d random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
}

inline Eigen::Vector3d random_perpendicular(const Eigen::Vector3d& axis, std::mt19937_64& rng) {
  return (random_unit(rng).cross(axis)).normalized();
}

// A uniform random star field of `density_per_deg2` stars to V `vmag_limit`, with the star
// counts of the Hipparcos/Tycho sky (star-data.md): N(< V) grows by 10^0.5 per magnitude.
inline ConeSource uniform_star_field(std::uint64_t seed, double density_per_deg2 = 15.0,
                                     double vmag_limit = 10.5) {
  return [=, rng = std::mt19937_64(seed)](const Eigen::Vector3d& centre,
                                          double radius_rad) mutable {
    const double area_deg2 = 2.0 * std::numbers::pi * (1.0 - std::cos(radius_rad)) / (kDeg * kDeg);
    const int count = std::poisson_distribution<int>(density_per_deg2 * area_deg2)(rng);
    const Eigen::Vector3d e1 = random_perpendicular(centre, rng);
    const Eigen::Vector3d e2 = centre.cross(e1);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<CatalogCandidate> stars;
    for (int i = 0; i < count; ++i) {
      const double cos_t = 1.0 - u(rng) * (1.0 - std::cos(radius_rad));
      const double sin_t = std::sqrt(1.0 - cos_t * cos_t);
      const double phi = 2.0 * std::numbers::pi * u(rng);
      const Eigen::Vector3d dir =
          cos_t * centre + sin_t * (std::cos(phi) * e1 + std::sin(phi) * e2);
      const double vmag = std::max(-1.0, vmag_limit + 2.0 * std::log10(1.0 - u(rng)));
      stars.push_back({static_cast<std::uint32_t>(i), dir.normalized(), static_cast<float>(vmag)});
    }
    return stars;
  };
}

// The catalog image the build makes (ZENITH_CATALOG_FILE, else the ZENITH_DEFAULT_CATALOG the
// test binary was built with), or nothing when it is absent.
inline std::optional<std::vector<std::byte>> load_default_catalog() {
  const char* env = std::getenv("ZENITH_CATALOG_FILE");
#ifdef ZENITH_DEFAULT_CATALOG
  const std::string path = env != nullptr ? env : ZENITH_DEFAULT_CATALOG;
#else
  if (env == nullptr) return std::nullopt;
  const std::string path = env;
#endif
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<std::byte> image(bytes.size());
  std::transform(bytes.begin(), bytes.end(), image.begin(),
                 [](char c) { return static_cast<std::byte>(c); });
  return image;
}

// Cone search of the real catalog (ICRS at the catalog epoch), brightest kMaxCandidates kept.
inline ConeSource catalog_star_field(const CatalogView& view) {
  return [&view](const Eigen::Vector3d& centre, double radius_rad) {
    std::vector<CatalogStar> found(kMaxCandidates);
    std::vector<CatalogCandidate> stars;
    const auto result = view.cone_search(centre, radius_rad, found);
    if (!result) return stars;
    for (std::size_t i = 0; i < result->count; ++i) {
      stars.push_back({found[i].id, dir_icrs(found[i]), static_cast<float>(found[i].vmag)});
    }
    return stars;
  };
}

struct FrameSpec {
  double mounting_error_max_rad = 2.0 * kDeg;  // true boresight from the prior, uniform in a disc
  double focal_error_max = 0.02;               // true / nominal focal length - 1, uniform
  double centroid_sigma_px = 0.1;
  double missing_fraction = 0.1;
  int spurious_count = 3;                 // hot pixels, cosmic rays, unlisted stars
  double distortion_corner_px = 1.0;      // radial distortion at the frame corner
  double principal_offset_max_px = 10.0;  // per axis, uniform
  double flux_scatter_mag = 0.3;          // detected brightness vs catalog V (colour, noise)
  std::size_t max_real_stars = 100000;    // clouds: keep at most this many real stars
};

struct SyntheticFrame {
  IdentificationPrior prior;
  std::vector<CatalogCandidate> candidates;
  std::vector<Detection> detections;
  std::vector<int> truth;                 // per detection: index of its candidate, -1 when spurious
  std::vector<Eigen::Vector2d> truth_px;  // per candidate: true image position (if in front)
  Eigen::Matrix3d r_cam_from_cat = Eigen::Matrix3d::Identity();
  double focal_scale = 1.0;
  Eigen::Vector2d principal_px = Eigen::Vector2d::Zero();
  double k1 = 0.0;             // radial distortion, 1/px^2
  std::size_t real_stars = 0;  // detections of catalog stars
};

// Stars closer than this in the image blend into one detection (the brighter one's).
inline constexpr double kBlendPx = 3.0;

inline SyntheticFrame make_frame(const ConeSource& sky, const FrameSpec& spec,
                                 const IdentificationCamera& camera, const IdentifierConfig& config,
                                 std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  SyntheticFrame frame;
  frame.prior.boresight_cat = random_unit(rng);
  const double error_rad = spec.mounting_error_max_rad * std::sqrt(u(rng));
  const Eigen::Vector3d boresight =
      (std::cos(error_rad) * frame.prior.boresight_cat +
       std::sin(error_rad) * random_perpendicular(frame.prior.boresight_cat, rng))
          .normalized();
  const Eigen::Vector3d x_cam = random_perpendicular(boresight, rng);
  frame.r_cam_from_cat.row(0) = x_cam.transpose();
  frame.r_cam_from_cat.row(1) = boresight.cross(x_cam).transpose();
  frame.r_cam_from_cat.row(2) = boresight.transpose();
  frame.focal_scale = 1.0 + spec.focal_error_max * (2.0 * u(rng) - 1.0);
  frame.principal_px = {spec.principal_offset_max_px * (2.0 * u(rng) - 1.0),
                        spec.principal_offset_max_px * (2.0 * u(rng) - 1.0)};
  const double corner_px = 0.5 * std::hypot(camera.width_px, camera.height_px);
  frame.k1 = spec.distortion_corner_px / (corner_px * corner_px * corner_px);

  frame.candidates = sky(frame.prior.boresight_cat,
                         StarIdentifier::candidate_cone_radius_rad(camera, frame.prior, config));
  // Candidates brightest first, so that blends keep the brighter star.
  std::vector<std::size_t> order(frame.candidates.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return frame.candidates[a].vmag < frame.candidates[b].vmag;
  });
  frame.truth_px.assign(frame.candidates.size(), Eigen::Vector2d::Constant(1e9));
  std::vector<Eigen::Vector2d> placed;
  for (std::size_t i : order) {
    const Eigen::Vector3d c = frame.r_cam_from_cat * frame.candidates[i].dir_cat;
    if (c.z() <= 0.0) continue;
    const Eigen::Vector2d ideal(frame.focal_scale * camera.focal_x_px * c.x() / c.z(),
                                frame.focal_scale * camera.focal_y_px * c.y() / c.z());
    frame.truth_px[i] = ideal;
    const Eigen::Vector2d xy = ideal * (1.0 + frame.k1 * ideal.squaredNorm()) + frame.principal_px;
    if (std::abs(xy.x()) > 0.5 * (camera.width_px - 1) ||
        std::abs(xy.y()) > 0.5 * (camera.height_px - 1)) {
      continue;
    }
    const auto blended = std::find_if(placed.begin(), placed.end(), [&](const Eigen::Vector2d& p) {
      return (p - xy).norm() < kBlendPx;
    });
    if (blended != placed.end()) continue;
    placed.push_back(xy);
    if (u(rng) < spec.missing_fraction) continue;
    const double flux = std::pow(10.0, -0.4 * (static_cast<double>(frame.candidates[i].vmag) +
                                               spec.flux_scatter_mag * gauss(rng)));
    frame.detections.push_back({xy.x() + spec.centroid_sigma_px * gauss(rng),
                                xy.y() + spec.centroid_sigma_px * gauss(rng), flux});
    frame.truth.push_back(static_cast<int>(i));
  }
  // Clouds: a random subset of the real stars survives.
  while (frame.detections.size() > spec.max_real_stars) {
    const auto k = static_cast<std::size_t>(u(rng) * static_cast<double>(frame.detections.size()));
    frame.detections.erase(frame.detections.begin() + static_cast<std::ptrdiff_t>(k));
    frame.truth.erase(frame.truth.begin() + static_cast<std::ptrdiff_t>(k));
  }
  frame.real_stars = frame.detections.size();
  for (int s = 0; s < spec.spurious_count; ++s) {
    const double vmag = 6.0 + 5.0 * u(rng);
    frame.detections.push_back({(u(rng) - 0.5) * (camera.width_px - 1),
                                (u(rng) - 0.5) * (camera.height_px - 1),
                                std::pow(10.0, -0.4 * vmag)});
    frame.truth.push_back(-1);
  }
  // Detections in no particular order, as a centroider reports them.
  std::vector<std::size_t> shuffle(frame.detections.size());
  for (std::size_t i = 0; i < shuffle.size(); ++i) shuffle[i] = i;
  std::shuffle(shuffle.begin(), shuffle.end(), rng);
  SyntheticFrame out = frame;
  for (std::size_t i = 0; i < shuffle.size(); ++i) {
    out.detections[i] = frame.detections[shuffle[i]];
    out.truth[i] = frame.truth[shuffle[i]];
  }
  return out;
}

// Angle of the rotation between two attitudes.
inline double attitude_error_rad(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a * b.transpose()).angle();
}

// Largest distance, over a grid of points of the frame, between where the identified attitude
// and focal scale put a direction and where the truth camera images it. A wrong attitude
// is off by far more than the uncalibrated distortion (distortion_corner_px).
inline double mapping_error_px(const Identification& id, const SyntheticFrame& frame,
                               const IdentificationCamera& camera) {
  double worst = 0.0;
  for (int i = -2; i <= 2; ++i) {
    for (int j = -2; j <= 2; ++j) {
      const Eigen::Vector2d ideal(0.25 * i * (camera.width_px - 1),
                                  0.25 * j * (camera.height_px - 1));
      const Eigen::Vector3d dir_cat =
          frame.r_cam_from_cat.transpose() *
          Eigen::Vector3d(ideal.x() / (frame.focal_scale * camera.focal_x_px),
                          ideal.y() / (frame.focal_scale * camera.focal_y_px), 1.0)
              .normalized();
      const Eigen::Vector2d truth_px =
          ideal * (1.0 + frame.k1 * ideal.squaredNorm()) + frame.principal_px;
      Eigen::Vector2d fitted_px;
      if (!project_px(id.r_cam_from_cat, id.focal_scale, camera, dir_cat, fitted_px)) return 1e9;
      worst = std::max(worst, (fitted_px - truth_px).norm());
    }
  }
  return worst;
}

struct MatchAudit {
  std::size_t correct = 0;
  std::size_t wrong = 0;             // a real star matched to another catalog star
  std::size_t spurious_matched = 0;  // a spurious detection matched to a catalog star
};

// A match is correct when its catalog star images where the detection's true star does
// (the same star, or a component of its blend).
inline MatchAudit audit_matches(const Identification& id, const SyntheticFrame& frame) {
  MatchAudit audit;
  for (const StarMatch& m : id.matches) {
    const int truth = frame.truth[m.detection];
    if (truth < 0) {
      ++audit.spurious_matched;
    } else if (static_cast<int>(m.candidate) == truth ||
               (frame.truth_px[m.candidate] - frame.truth_px[static_cast<std::size_t>(truth)])
                       .norm() < kBlendPx) {
      ++audit.correct;
    } else {
      ++audit.wrong;
    }
  }
  return audit;
}

}  // namespace zenith::catalog::testing
