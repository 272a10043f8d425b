#include "catalog/identification/sky_grid.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cassert>
#include <cmath>

namespace zenith::catalog {

bool SkyGrid::tangent(const Eigen::Vector3d& dir, double& xi, double& eta,
                      double& cos_centre) const {
  cos_centre = dir.dot(centre_);
  if (cos_centre < min_cos_) return false;
  xi = dir.dot(east_) / cos_centre;
  eta = dir.dot(north_) / cos_centre;
  return true;
}

void SkyGrid::build(const Eigen::Vector3d& centre_cat,
                    std::span<const CatalogCandidate> candidates) {
  assert(candidates.size() <= kMaxCandidates);
  candidates_ = candidates;
  min_cos_ = std::cos(kMaxRadiusRad);
  centre_ = centre_cat.normalized();
  // Any axis not along the centre gives a tangent basis.
  const Eigen::Vector3d helper =
      std::abs(centre_.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
  east_ = helper.cross(centre_).normalized();
  north_ = centre_.cross(east_);

  // The grid spans the candidates' bounding box on the tangent plane.
  const double limit = std::tan(kMaxRadiusRad);
  double max_xi = -limit, max_eta = -limit;
  min_xi_ = limit;
  min_eta_ = limit;
  for (const CatalogCandidate& c : candidates) {
    double xi = 0.0, eta = 0.0, cos_centre = 0.0;
    if (!tangent(c.dir_cat, xi, eta, cos_centre)) continue;
    min_xi_ = std::min(min_xi_, xi);
    min_eta_ = std::min(min_eta_, eta);
    max_xi = std::max(max_xi, xi);
    max_eta = std::max(max_eta, eta);
  }
  const double span = std::max({max_xi - min_xi_, max_eta - min_eta_, 1e-6});
  inv_cell_ = static_cast<double>(kCellsPerAxis) / (span * (1.0 + 1e-9) + 1e-12);

  // Counting sort of the candidates into cells (CSR layout).
  constexpr std::uint16_t kOutside = 0xffff;
  std::array<std::uint16_t, kCells + 1> counts{};
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    double xi = 0.0, eta = 0.0, cos_centre = 0.0;
    if (!tangent(candidates[i].dir_cat, xi, eta, cos_centre)) {
      cell_of_[i] = kOutside;
      continue;
    }
    const auto cx =
        std::min(static_cast<std::size_t>((xi - min_xi_) * inv_cell_), kCellsPerAxis - 1);
    const auto cy =
        std::min(static_cast<std::size_t>((eta - min_eta_) * inv_cell_), kCellsPerAxis - 1);
    cell_of_[i] = static_cast<std::uint16_t>(cy * kCellsPerAxis + cx);
    ++counts[cell_of_[i] + 1];
  }
  cell_start_[0] = 0;
  for (std::size_t c = 0; c < kCells; ++c) {
    cell_start_[c + 1] = static_cast<std::uint16_t>(cell_start_[c] + counts[c + 1]);
  }
  std::array<std::uint16_t, kCells> fill{};
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    if (cell_of_[i] == kOutside) continue;
    const std::size_t slot = cell_start_[cell_of_[i]] + fill[cell_of_[i]]++;
    const Eigen::Vector3d& d = candidates[i].dir_cat;
    items_[slot] = {static_cast<float>(d.x()), static_cast<float>(d.y()), static_cast<float>(d.z()),
                    static_cast<std::uint16_t>(i)};
  }
}

int SkyGrid::nearest(const Eigen::Vector3d& dir_cat, double tolerance_rad) const {
  double xi = 0.0, eta = 0.0, cos_centre = 0.0;
  if (!tangent(dir_cat, xi, eta, cos_centre)) return -1;
  // The gnomonic plane stretches distances by at most 1 / cos^2 of the angle off centre.
  const double reach = tolerance_rad / (cos_centre * cos_centre) * inv_cell_;
  const double gx = (xi - min_xi_) * inv_cell_;
  const double gy = (eta - min_eta_) * inv_cell_;
  const double last = static_cast<double>(kCellsPerAxis - 1);
  if (gx + reach < 0.0 || gy + reach < 0.0 || gx - reach > last + 1.0 || gy - reach > last + 1.0) {
    return -1;
  }
  const auto x0 = static_cast<std::size_t>(std::clamp(gx - reach, 0.0, last));
  const auto x1 = static_cast<std::size_t>(std::clamp(gx + reach, 0.0, last));
  const auto y0 = static_cast<std::size_t>(std::clamp(gy - reach, 0.0, last));
  const auto y1 = static_cast<std::size_t>(std::clamp(gy + reach, 0.0, last));
  // Compare squared chords: |a - b| = 2 sin(angle / 2), the angle to 1e-7 below a degree.
  double best = tolerance_rad * tolerance_rad;
  int best_index = -1;
  for (std::size_t cy = y0; cy <= y1; ++cy) {
    for (std::size_t cx = x0; cx <= x1; ++cx) {
      const std::size_t cell = cy * kCellsPerAxis + cx;
      for (std::size_t k = cell_start_[cell]; k < cell_start_[cell + 1]; ++k) {
        const Item& item = items_[k];
        const double dx = static_cast<double>(item.x) - dir_cat.x();
        const double dy = static_cast<double>(item.y) - dir_cat.y();
        const double dz = static_cast<double>(item.z) - dir_cat.z();
        const double chord2 = dx * dx + dy * dy + dz * dz;
        if (chord2 <= best) {
          best = chord2;
          best_index = item.index;
        }
      }
    }
  }
  return best_index;
}

std::size_t SkyGrid::count_within(const Eigen::Vector3d& dir_cat, double radius_rad) const {
  const double min_cos = std::cos(radius_rad);
  std::size_t count = 0;
  for (const CatalogCandidate& c : candidates_) {
    if (c.dir_cat.dot(dir_cat) >= min_cos) ++count;
  }
  return count;
}

}  // namespace zenith::catalog
