// The on-board star catalog: a zero-copy, validating reader of the catalog image (FORMAT.md)
// and the cone search. The reader works in place on a memory-mapped file or a flash-resident
// image; it never copies, allocates or reads outside the span it was given.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "calib/result.h"

namespace zenith::catalog {

enum class CatalogError {
  kTooSmall,         // image shorter than the header
  kBadMagic,         // not a Zenith catalog
  kBadVersion,       // a format version this reader does not know
  kHeaderChecksum,   // header CRC-32C mismatch
  kBadHeader,        // header fields inconsistent (reserved bytes, counts, epoch, limit)
  kSizeMismatch,     // image size differs from the size the header announces
  kPayloadChecksum,  // payload CRC-32C mismatch
  kBadIndex,         // sky-partition index not monotonic or not covering the star table
  kBadStar,          // a star record outside its cell or with an invalid field
  kIndexOutOfRange,  // star id >= star count
  kBadQuery,         // cone search with a non-unit direction or a bad radius
};

std::string_view to_string(CatalogError error);

// One catalog star as decoded from the image. Positions are ICRS at the catalog epoch.
struct CatalogStar {
  std::uint32_t id = 0;   // index of the star in this catalog image (stable for one image)
  std::uint32_t hip = 0;  // Hipparcos number; 0 for Tycho-2 stars without one
  double ra_rad = 0.0;
  double dec_rad = 0.0;
  double vmag = 0.0;                     // Johnson V, quantised to 0.05 mag
  bool blend = false;                    // a neighbour can pull its centroid (FORMAT.md)
  bool has_proper_motion = false;        // false: pm fields are 0 and unknown
  double pm_ra_cosdec_mas_per_yr = 0.0;  // mu_alpha * cos(delta)
  double pm_dec_mas_per_yr = 0.0;
  double parallax_mas = 0.0;    // 0 where the source has none
  double epoch_jyear = 2000.0;  // Julian epoch of ra_rad, dec_rad (TT)
};

// ICRS unit vector of the star at the catalog epoch.
Eigen::Vector3d dir_icrs(const CatalogStar& star);

// Header facts of an opened catalog.
struct CatalogInfo {
  std::uint32_t version = 0;
  std::uint32_t star_count = 0;
  std::uint32_t extension_count = 0;  // stars with a HIP number, proper motion or parallax
  std::uint32_t band_count = 0;       // declination bands of the sky-partition index
  std::uint32_t cell_count = 0;       // cells of the sky-partition index
  double epoch_jyear = 0.0;
  double mag_limit = 0.0;
  std::uint32_t payload_crc32c = 0;
  std::size_t size_bytes = 0;  // whole image
};

// Outcome of a cone search: `count` stars were written, `matched` stars lie in the cone.
struct ConeSearchResult {
  std::size_t count = 0;
  std::size_t matched = 0;
  bool truncated() const { return matched > count; }
};

// A validated view of a catalog image. Default-constructed views are empty (no stars).
class CatalogView {
 public:
  CatalogView() = default;

  // Validates the whole image (magic, version, header CRC, sizes, payload CRC, index, every
  // star record) and returns a view on it. The image must outlive the view.
  static Result<CatalogView, CatalogError> open(std::span<const std::byte> image);

  const CatalogInfo& info() const { return info_; }
  std::uint32_t size() const { return info_.star_count; }

  // The star with catalog id `id`; kIndexOutOfRange when id >= size().
  Result<CatalogStar, CatalogError> star(std::uint32_t id) const;

  // All stars within `radius_rad` of the ICRS unit vector `dir_icrs` (positions at the
  // catalog epoch), brightest first (ties by id), written to `out`. When more stars match
  // than `out` holds, the brightest ones are kept and the result reports the truncation.
  // kBadQuery when |dir_icrs| is not 1 within 1e-6, or the radius is not in [0, pi/2].
  Result<ConeSearchResult, CatalogError> cone_search(const Eigen::Vector3d& dir_icrs,
                                                     double radius_rad,
                                                     std::span<CatalogStar> out) const;

 private:
  CatalogStar decode(std::uint32_t id, std::uint32_t cell) const;
  std::uint32_t cell_of(std::uint32_t id) const;

  CatalogInfo info_{};
  const std::byte* bands_ = nullptr;
  const std::byte* cells_ = nullptr;
  const std::byte* stars_ = nullptr;
  const std::byte* extensions_ = nullptr;
  const std::byte* blends_ = nullptr;
};

}  // namespace zenith::catalog
