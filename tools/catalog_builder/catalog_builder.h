// The catalog builder: Stellarium star files + Hipparcos proper motions -> the on-board catalog
// image of catalog/FORMAT.md. Deterministic: the same input gives the same bytes. Host code
// (throws std::runtime_error on bad input); the core only ever reads the result.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "catalog/catalog_format.h"
#include "tools/catalog_builder/blend_rule.h"
#include "tools/catalog_builder/stellarium_reader.h"

namespace zenith::tools {

inline constexpr double kDefaultMagLimit = 10.5;
inline constexpr const char* kDefaultStellariumDir = "/usr/share/stellarium/stars/default";

// How far a build is: called before each input file is read and once before encoding.
struct BuildProgress {
  std::string file;             // the file about to be read; empty while encoding
  std::size_t files_read = 0;   // star files and hip_pm.dat read so far
  std::size_t files_total = 0;  // star files plus hip_pm.dat
  std::size_t stars_read = 0;   // stars read so far
};

struct BuildOptions {
  std::filesystem::path stellarium_dir = kDefaultStellariumDir;
  double mag_limit = kDefaultMagLimit;  // keep stars with V <= mag_limit
  std::uint32_t band_count = catalog::format::kDefaultBandCount;
  BlendRule blend;                                        // which stars get the blend flag
  std::function<void(const BuildProgress&)> on_progress;  // may be empty
};

// What the builder read and kept.
struct BuildReport {
  std::vector<StarFileInfo> files;
  std::size_t stars_read = 0;
  std::size_t hip_repeats_dropped = 0;  // extra components of one HIP number
  std::size_t fainter_dropped = 0;      // V > mag_limit
  std::size_t stars_written = 0;
  std::size_t hip_stars = 0;
  std::size_t with_proper_motion = 0;
  std::size_t with_parallax = 0;
  std::size_t blend_stars = 0;  // flagged blend (BlendRule)
};

// Writes the catalog image for already decoded stars (HIP repeats must be removed already).
// `motions` gives proper motions by HIP number. `blend_rule` sets the blend flags, counting as
// neighbours also the stars fainter than `mag_limit` and `companions` (stars not written: the
// other components of a HIP number).
std::vector<std::byte> encode_catalog(const std::vector<SourceStar>& stars,
                                      const std::map<std::uint32_t, ProperMotion>& motions,
                                      double mag_limit, std::uint32_t band_count,
                                      BuildReport& report, const BlendRule& blend_rule = {},
                                      const std::vector<SourceStar>& companions = {});

// Reads the four star files and hip_pm.dat of `options.stellarium_dir` and builds the image.
std::vector<std::byte> build_catalog(const BuildOptions& options, BuildReport& report);

// Writes `image` to `path` (through a temporary file, renamed at the end).
void write_catalog_file(const std::filesystem::path& path, const std::vector<std::byte>& image);

}  // namespace zenith::tools
