// Shared helpers of the catalog tests: the default catalog built at build time, files read
// into memory, and angles between directions.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <cstddef>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

#include "catalog/catalog.h"

namespace zenith::catalog::test {

inline constexpr double kRadPerDeg = std::numbers::pi / 180.0;
inline constexpr double kMasPerRad = 180.0 / std::numbers::pi * 3600.0 * 1000.0;

inline std::vector<std::byte> read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  EXPECT_TRUE(in.good()) << path;
  std::vector<std::byte> bytes(in.good() ? static_cast<std::size_t>(in.tellg()) : 0);
  in.seekg(0);
  in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  return bytes;
}

// The default catalog (V <= 10.5) that the build made, held for the whole test binary.
inline const std::vector<std::byte>& default_catalog_image() {
  static const std::vector<std::byte> image = read_file(ZENITH_DEFAULT_CATALOG);
  return image;
}

inline CatalogView default_catalog() {
  auto view = CatalogView::open(default_catalog_image());
  EXPECT_TRUE(view.ok());
  return view.ok() ? *view : CatalogView{};
}

inline Eigen::Vector3d unit_from_ra_dec(double ra_rad, double dec_rad) {
  return {std::cos(dec_rad) * std::cos(ra_rad), std::cos(dec_rad) * std::sin(ra_rad),
          std::sin(dec_rad)};
}

// Angle between two directions, robust for tiny angles (atan2 of cross and dot).
inline double angle_rad(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

}  // namespace zenith::catalog::test
