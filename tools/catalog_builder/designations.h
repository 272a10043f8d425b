// Star designations for people: the host-side designation file that the catalog builder writes
// beside the on-board catalog (catalog/FORMAT.md, "Designation file") and the names the tools
// show instead of a star's catalog index ("HIP 7572", a proper name where Stellarium's western
// sky culture has one, the J2000 place for a Tycho-2 star without a HIP number). The on-board
// format does not carry any of it. Host code: errors are thrown as std::runtime_error.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <span>
#include <string>
#include <string_view>

#include "catalog/catalog.h"

namespace zenith::tools {

// Proper names by HIP number from a Stellarium `star_names.fab` (`HIP|_("Name") refs` lines):
// the first name listed for a HIP number, the one Stellarium shows.
std::map<std::uint32_t, std::string> read_star_names(const std::filesystem::path& path);

// The western sky culture's star_names.fab of the Stellarium installation whose star files are
// in `stellarium_stars_dir` (.../stars/default -> .../skycultures/western/star_names.fab).
std::filesystem::path default_star_names_path(const std::filesystem::path& stellarium_stars_dir);

// The designation file that belongs to a catalog file: stars.zcat -> stars.designations.tsv in
// the same folder.
std::filesystem::path designation_path_for(const std::filesystem::path& catalog_path);

// Writes the designation file of `catalog`: every star with a HIP number, with its name from
// `names` where there is one (through a temporary file, renamed at the end). Returns the
// number of named stars.
std::size_t write_designation_file(const std::filesystem::path& path,
                                   const catalog::CatalogView& catalog,
                                   const std::map<std::uint32_t, std::string>& names);

// What write_designations_beside wrote.
struct DesignationReport {
  std::filesystem::path path;        // the designation file
  std::filesystem::path names_file;  // star_names.fab read
  bool names_found = false;          // false: names_file missing, no proper names written
  std::size_t named = 0;             // stars with a proper name
};

// Writes the designation file of the catalog image `image` (just written to `catalog_path`)
// beside it, with the proper names of `names_file` when that file exists.
DesignationReport write_designations_beside(const std::filesystem::path& catalog_path,
                                            std::span<const std::byte> image,
                                            const std::filesystem::path& names_file);

// "HIP 7572" for a Hipparcos star; "J013332.2+383056" (ICRS place at the catalog epoch,
// truncated as IAU coordinate designations are) for a Tycho-2 star without a HIP number.
std::string designation_of(const catalog::CatalogStar& star);

// The names of one catalog's designation file, by catalog id.
class StarDesignations {
 public:
  StarDesignations() = default;

  // Reads `path` and checks it against `catalog`: the payload CRC in its header and the HIP
  // number of every line. Throws with the file, the line and what is wrong.
  static StarDesignations read(const std::filesystem::path& path,
                               const catalog::CatalogView& catalog);

  // The proper name of the star with catalog id `id`, or "" where it has none (or no file was
  // read).
  std::string_view name_of(std::uint32_t id) const;

 private:
  std::map<std::uint32_t, std::string> names_;
};

}  // namespace zenith::tools
