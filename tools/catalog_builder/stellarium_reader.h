// Reader of the Stellarium 0.22 star files (stars_*.cat, hip_pm.dat), written from the format
// description in docs/star-data.md. Host code: errors are thrown as
// std::runtime_error with the file name.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace zenith::tools {

// One record of a Stellarium star file, decoded to ICRS at epoch J2000.
struct SourceStar {
  std::uint32_t hip = 0;  // 0 for Tycho-2 stars
  std::uint32_t component = 0;
  double ra_rad = 0.0;  // [0, 2 pi)
  double dec_rad = 0.0;
  double vmag = 0.0;
  double parallax_mas = 0.0;  // Star1 only; 0 where absent
};

// Facts of one star file's header.
struct StarFileInfo {
  std::string name;
  std::uint32_t type = 0;  // 0 Star1, 1 Star2, 2 Star3
  std::uint32_t level = 0;
  std::uint32_t zones = 0;
  std::uint32_t stars = 0;
  double vmag_min = 0.0;
  double vmag_max = 0.0;
};

// Reads one stars_*.cat file (Star1 or Star2 records) and appends its stars to `out`.
StarFileInfo read_star_file(const std::filesystem::path& path, std::vector<SourceStar>& out);

// Hipparcos proper motions of hip_pm.dat: HIP -> (pmRA * cos(Dec), pmDec) in mas/yr.
struct ProperMotion {
  double pm_ra_cosdec_mas_per_yr = 0.0;
  double pm_dec_mas_per_yr = 0.0;
};
std::map<std::uint32_t, ProperMotion> read_hip_proper_motions(const std::filesystem::path& path);

// The names of the four star files of Debian's stellarium-data, brightest first.
const std::vector<std::string>& default_star_file_names();

}  // namespace zenith::tools
