// SkyGrid: a fixed-capacity spatial index of the catalog candidates of one cone, for
// nearest-neighbour queries within a small angle. Candidates are binned by their gnomonic
// coordinates on the plane tangent at the cone's centre; a query visits the cells its
// tolerance box touches and compares unit vectors exactly.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "catalog/identification/identification_types.h"

namespace zenith::catalog {

class SkyGrid {
 public:
  static constexpr std::size_t kCellsPerAxis = 64;
  static constexpr std::size_t kCells = kCellsPerAxis * kCellsPerAxis;
  // Candidates further than this from the centre are left out (the tangent plane stretches).
  static constexpr double kMaxRadiusRad = 0.5;

  // Indexes `candidates` (at most kMaxCandidates, unit vectors) around the unit vector
  // `centre_cat`. The span must outlive the grid's use.
  void build(const Eigen::Vector3d& centre_cat, std::span<const CatalogCandidate> candidates);

  // Index into the candidates of the one nearest to the unit vector `dir_cat` within
  // `tolerance_rad` (small: under a degree), or -1 when there is none.
  int nearest(const Eigen::Vector3d& dir_cat, double tolerance_rad) const;

  // Number of candidates within `radius_rad` of the unit vector `dir_cat` (a full scan).
  std::size_t count_within(const Eigen::Vector3d& dir_cat, double radius_rad) const;

 private:
  struct Item {
    float x, y, z;
    std::uint16_t index;
  };

  bool tangent(const Eigen::Vector3d& dir, double& xi, double& eta, double& cos_centre) const;

  std::span<const CatalogCandidate> candidates_;
  Eigen::Vector3d centre_ = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d east_ = Eigen::Vector3d::UnitX();
  Eigen::Vector3d north_ = Eigen::Vector3d::UnitY();
  double min_cos_ = 0.0;  // cos(kMaxRadiusRad)
  double min_xi_ = 0.0;
  double min_eta_ = 0.0;
  double inv_cell_ = 1.0;
  std::array<std::uint16_t, kCells + 1> cell_start_{};
  std::array<Item, kMaxCandidates> items_{};
  std::array<std::uint16_t, kMaxCandidates> cell_of_{};
};

}  // namespace zenith::catalog
