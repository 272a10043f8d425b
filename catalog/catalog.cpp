#include "catalog/catalog.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "calib/crc32c.h"
#include "catalog/catalog_format.h"

namespace zenith::catalog {

namespace fmt = format;

std::string_view to_string(CatalogError error) {
  switch (error) {
    case CatalogError::kTooSmall:
      return "catalog image shorter than its header";
    case CatalogError::kBadMagic:
      return "not a Zenith catalog (bad magic)";
    case CatalogError::kBadVersion:
      return "unsupported catalog format version";
    case CatalogError::kHeaderChecksum:
      return "catalog header CRC-32C mismatch";
    case CatalogError::kBadHeader:
      return "catalog header fields inconsistent";
    case CatalogError::kSizeMismatch:
      return "catalog image size differs from its header";
    case CatalogError::kPayloadChecksum:
      return "catalog payload CRC-32C mismatch";
    case CatalogError::kBadIndex:
      return "catalog sky-partition index corrupt";
    case CatalogError::kBadStar:
      return "catalog star record invalid or outside its cell";
    case CatalogError::kIndexOutOfRange:
      return "star id out of range";
    case CatalogError::kBadQuery:
      return "cone search direction or radius invalid";
  }
  return "unknown catalog error";
}

Eigen::Vector3d dir_icrs(const CatalogStar& star) {
  const double cos_dec = std::cos(star.dec_rad);
  return {cos_dec * std::cos(star.ra_rad), cos_dec * std::sin(star.ra_rad), std::sin(star.dec_rad)};
}

namespace {

// Upper bounds that keep every offset computation far from overflow and reject absurd headers.
constexpr std::uint32_t kMaxStars = 1u << 24;
constexpr std::uint32_t kMaxBands = 1u << 16;
constexpr std::uint32_t kMaxCells = 1u << 24;
constexpr std::int32_t kMinEpochMilliJyear = 1900000;
constexpr std::int32_t kMaxEpochMilliJyear = 2100000;

struct CellRange {
  std::uint32_t star_begin;
  std::uint32_t star_end;
  std::uint32_t ext_begin;
  std::uint32_t ext_count;
};

CellRange cell_range(const std::byte* cells, std::uint32_t cell) {
  const std::byte* entry = cells + std::size_t{cell} * fmt::kCellEntrySize;
  const std::uint32_t star_begin = fmt::load_u32(entry);
  const std::uint32_t ext_begin = fmt::load_u32(entry + 4);
  const std::uint32_t star_end = fmt::load_u32(entry + fmt::kCellEntrySize);
  const std::uint32_t ext_end = fmt::load_u32(entry + fmt::kCellEntrySize + 4);
  return {star_begin, star_end, ext_begin, ext_end - ext_begin};
}

Status<CatalogError> check_header(std::span<const std::byte> image, CatalogInfo& info) {
  if (image.size() < fmt::kHeaderSize) return CatalogError::kTooSmall;
  const std::byte* h = image.data();
  if (fmt::load_u32(h + fmt::kOffMagic) != fmt::kMagic) return CatalogError::kBadMagic;
  if (fmt::load_u16(h + fmt::kOffVersion) != fmt::kVersion) return CatalogError::kBadVersion;
  if (crc32c(image.first(fmt::kHeaderCrcOffset)) != fmt::load_u32(h + fmt::kHeaderCrcOffset)) {
    return CatalogError::kHeaderChecksum;
  }
  if (fmt::load_u16(h + fmt::kOffHeaderSize) != fmt::kHeaderSize) return CatalogError::kBadHeader;
  for (std::size_t i = fmt::kOffReserved; i < fmt::kHeaderCrcOffset; ++i) {
    if (h[i] != std::byte{0}) return CatalogError::kBadHeader;
  }
  info.version = fmt::kVersion;
  info.star_count = fmt::load_u32(h + fmt::kOffStarCount);
  info.extension_count = fmt::load_u32(h + fmt::kOffExtensionCount);
  info.cell_count = fmt::load_u32(h + fmt::kOffCellCount);
  info.band_count = fmt::load_u32(h + fmt::kOffBandCount);
  const std::int32_t epoch = fmt::load_i32(h + fmt::kOffEpochMilliJyear);
  const std::int32_t mag_limit = fmt::load_i32(h + fmt::kOffMagLimitMillimag);
  if (info.star_count > kMaxStars || info.extension_count > info.star_count ||
      info.band_count == 0 || info.band_count > kMaxBands || info.cell_count < info.band_count ||
      info.cell_count > kMaxCells || epoch < kMinEpochMilliJyear || epoch > kMaxEpochMilliJyear ||
      mag_limit < fmt::kVmagOffset * 1000.0 || mag_limit > fmt::kVmagMax * 1000.0) {
    return CatalogError::kBadHeader;
  }
  info.epoch_jyear = epoch / 1000.0;
  info.mag_limit = mag_limit / 1000.0;
  info.payload_crc32c = fmt::load_u32(h + fmt::kOffPayloadCrc);
  const std::uint64_t payload = std::uint64_t{info.band_count} * fmt::kBandEntrySize +
                                (std::uint64_t{info.cell_count} + 1) * fmt::kCellEntrySize +
                                std::uint64_t{info.star_count} * fmt::kStarSize +
                                std::uint64_t{info.extension_count} * fmt::kExtensionSize +
                                fmt::blend_table_size(info.star_count);
  if (fmt::load_u32(h + fmt::kOffPayloadSize) != payload) return CatalogError::kBadHeader;
  if (image.size() != fmt::kHeaderSize + payload) return CatalogError::kSizeMismatch;
  info.size_bytes = image.size();
  if (crc32c(image.subspan(fmt::kHeaderSize)) != info.payload_crc32c) {
    return CatalogError::kPayloadChecksum;
  }
  return Status<CatalogError>::success();
}

}  // namespace

Result<CatalogView, CatalogError> CatalogView::open(std::span<const std::byte> image) {
  CatalogView view;
  if (auto status = check_header(image, view.info_); !status) return status.error();
  const CatalogInfo& info = view.info_;
  view.bands_ = image.data() + fmt::kHeaderSize;
  view.cells_ = view.bands_ + std::size_t{info.band_count} * fmt::kBandEntrySize;
  view.stars_ = view.cells_ + (std::size_t{info.cell_count} + 1) * fmt::kCellEntrySize;
  view.extensions_ = view.stars_ + std::size_t{info.star_count} * fmt::kStarSize;
  view.blends_ = view.extensions_ + std::size_t{info.extension_count} * fmt::kExtensionSize;
  if (const std::uint32_t used = info.star_count % 8; used != 0) {
    const auto last = std::to_integer<unsigned>(view.blends_[info.star_count / 8]);
    if ((last >> used) != 0) return CatalogError::kBadStar;
  }

  std::uint64_t cells_total = 0;
  for (std::uint32_t b = 0; b < info.band_count; ++b) {
    const std::uint32_t cells = fmt::load_u32(view.bands_ + std::size_t{b} * fmt::kBandEntrySize);
    if (cells == 0) return CatalogError::kBadIndex;
    cells_total += cells;
  }
  if (cells_total != info.cell_count) return CatalogError::kBadIndex;

  const std::byte* first = view.cells_;
  const std::byte* last = view.cells_ + std::size_t{info.cell_count} * fmt::kCellEntrySize;
  if (fmt::load_u32(first) != 0 || fmt::load_u32(first + 4) != 0 ||
      fmt::load_u32(last) != info.star_count || fmt::load_u32(last + 4) != info.extension_count) {
    return CatalogError::kBadIndex;
  }
  for (std::uint32_t c = 0; c < info.cell_count; ++c) {
    const std::byte* entry = view.cells_ + std::size_t{c} * fmt::kCellEntrySize;
    const std::uint32_t star_begin = fmt::load_u32(entry);
    const std::uint32_t star_end = fmt::load_u32(entry + fmt::kCellEntrySize);
    const std::uint32_t ext_begin = fmt::load_u32(entry + 4);
    const std::uint32_t ext_end = fmt::load_u32(entry + fmt::kCellEntrySize + 4);
    if (star_end < star_begin || ext_end < ext_begin ||
        ext_end - ext_begin > star_end - star_begin) {
      return CatalogError::kBadIndex;
    }
  }

  // Every star must lie in the cell that indexes it, or cone searches would miss it.
  std::uint32_t cell = 0;
  for (std::uint32_t b = 0; b < info.band_count; ++b) {
    const std::uint32_t cells = fmt::load_u32(view.bands_ + std::size_t{b} * fmt::kBandEntrySize);
    for (std::uint32_t k = 0; k < cells; ++k, ++cell) {
      const CellRange range = cell_range(view.cells_, cell);
      for (std::uint32_t id = range.star_begin; id < range.star_end; ++id) {
        const std::byte* rec = view.stars_ + std::size_t{id} * fmt::kStarSize;
        const std::int32_t dec = fmt::load_i32(rec + 4);
        if (dec < -fmt::kDecUnitsQuarterTurn || dec > fmt::kDecUnitsQuarterTurn ||
            fmt::band_of(dec, info.band_count) != b ||
            fmt::ra_cell_of(fmt::load_u32(rec), cells) != k) {
          return CatalogError::kBadStar;
        }
      }
    }
  }
  for (std::uint32_t e = 0; e < info.extension_count; ++e) {
    const std::byte* rec = view.extensions_ + std::size_t{e} * fmt::kExtensionSize;
    const std::int32_t pm_ra = fmt::load_i24(rec + 3);
    const std::int32_t pm_dec = fmt::load_i24(rec + 6);
    if ((pm_ra == fmt::kNoProperMotion) != (pm_dec == fmt::kNoProperMotion)) {
      return CatalogError::kBadStar;
    }
  }
  return view;
}

std::uint32_t CatalogView::cell_of(std::uint32_t id) const {
  // The last cell whose first star is <= id and that is not empty.
  std::uint32_t lo = 0;
  std::uint32_t hi = info_.cell_count;  // invariant: star_begin(lo) <= id < star_begin(hi)
  while (hi - lo > 1) {
    const std::uint32_t mid = lo + (hi - lo) / 2;
    if (fmt::load_u32(cells_ + std::size_t{mid} * fmt::kCellEntrySize) <= id) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  return lo;
}

CatalogStar CatalogView::decode(std::uint32_t id, std::uint32_t cell) const {
  const std::byte* rec = stars_ + std::size_t{id} * fmt::kStarSize;
  CatalogStar star;
  star.id = id;
  star.ra_rad = fmt::load_u32(rec) * fmt::kRadPerUnit;
  star.dec_rad = fmt::load_i32(rec + 4) * fmt::kRadPerUnit;
  star.vmag = fmt::kVmagOffset + std::to_integer<int>(rec[8]) * fmt::kVmagStep;
  star.blend = ((std::to_integer<unsigned>(blends_[id / 8]) >> (id % 8)) & 1u) != 0;
  star.epoch_jyear = info_.epoch_jyear;
  const CellRange range = cell_range(cells_, cell);
  const std::uint32_t local = id - range.star_begin;
  if (local < range.ext_count) {
    const std::byte* ext = extensions_ + std::size_t{range.ext_begin + local} * fmt::kExtensionSize;
    star.hip = fmt::load_u24(ext);
    const std::int32_t pm_ra = fmt::load_i24(ext + 3);
    if (pm_ra != fmt::kNoProperMotion) {
      star.has_proper_motion = true;
      star.pm_ra_cosdec_mas_per_yr = pm_ra * fmt::kMasPerUnit;
      star.pm_dec_mas_per_yr = fmt::load_i24(ext + 6) * fmt::kMasPerUnit;
    }
    star.parallax_mas = fmt::load_i24(ext + 9) * fmt::kMasPerUnit;
  }
  return star;
}

Result<CatalogStar, CatalogError> CatalogView::star(std::uint32_t id) const {
  if (id >= info_.star_count) return CatalogError::kIndexOutOfRange;
  return decode(id, cell_of(id));
}

namespace {

// Brightest first, ties by id (as a heap: the faintest, then highest id, on top).
struct BrighterFirst {
  bool operator()(const CatalogStar& a, const CatalogStar& b) const {
    return a.vmag != b.vmag ? a.vmag < b.vmag : a.id < b.id;
  }
};

// sin and cos by their Taylor series to the x^9 / x^8 term: within 3e-15 of std::sin, cos for
// |x| <= 0.1, and several times faster.
double sin_small(double x) {
  const double x2 = x * x;
  return x * (1 - x2 / 6 * (1 - x2 / 20 * (1 - x2 / 42 * (1 - x2 / 72))));
}
double cos_small(double x) {
  const double x2 = x * x;
  return 1 - x2 / 2 * (1 - x2 / 12 * (1 - x2 / 30 * (1 - x2 / 56)));
}
// Cones this small (and not too close to a pole) take the series path of the exact test.
constexpr double kSmallAngleRad = 0.1;

// Angle in radians to angle units, rounded down.
std::int64_t to_units(double angle_rad) {
  return static_cast<std::int64_t>(std::floor(angle_rad / fmt::kRadPerUnit));
}

}  // namespace

Result<ConeSearchResult, CatalogError> CatalogView::cone_search(const Eigen::Vector3d& dir_icrs,
                                                                double radius_rad,
                                                                std::span<CatalogStar> out) const {
  const double norm = dir_icrs.norm();
  if (!std::isfinite(norm) || std::abs(norm - 1.0) > 1e-6 || !std::isfinite(radius_rad) ||
      radius_rad < 0.0 || radius_rad > std::numbers::pi / 2) {
    return CatalogError::kBadQuery;
  }
  ConeSearchResult result;
  if (info_.star_count == 0) return result;

  const Eigen::Vector3d dir = dir_icrs / norm;
  const double dec0 = std::asin(std::clamp(dir.z(), -1.0, 1.0));
  const double ra0 = std::atan2(dir.y(), dir.x());
  const double cos_dec0 = std::cos(dec0);
  // Haversine test, exact to rounding even for radii of a few mas (a cosine test is not).
  const double sin_half_radius = std::sin(radius_rad / 2);
  const double hav_radius = sin_half_radius * sin_half_radius;

  // Prefilter box in integer units, widened by a few units against rounding.
  constexpr std::int64_t kMargin = 4;
  const std::int64_t dec_lo =
      std::max(to_units(dec0 - radius_rad) - kMargin, -fmt::kDecUnitsQuarterTurn);
  const std::int64_t dec_hi =
      std::min(to_units(dec0 + radius_rad) + kMargin, fmt::kDecUnitsQuarterTurn);
  const bool covers_pole = dec0 + radius_rad >= std::numbers::pi / 2 ||
                           dec0 - radius_rad <= -std::numbers::pi / 2 ||
                           std::sin(radius_rad) >= cos_dec0;
  std::int64_t ra_half_units = std::int64_t{1} << 32;
  if (!covers_pole) {
    ra_half_units = to_units(std::asin(std::sin(radius_rad) / cos_dec0)) + kMargin;
  }
  const bool all_ra = ra_half_units >= (std::int64_t{1} << 31);
  const auto ra0_units = static_cast<std::uint32_t>(to_units(ra0) & 0xFFFFFFFF);
  // RA offsets are taken from the integer difference (wrapped) and this remainder.
  const double ra0_wrapped = ra0 < 0.0 ? ra0 + 2 * std::numbers::pi : ra0;
  const double ra0_rest = ra0_wrapped - ra0_units * fmt::kRadPerUnit;
  const bool small = !all_ra && radius_rad <= kSmallAngleRad &&
                     ra_half_units * fmt::kRadPerUnit <= 2 * kSmallAngleRad;
  const double sin_dec0 = std::sin(dec0);

  // Matches are appended while `out` has room (the usual case) and sorted once at the end;
  // only when it is full does it become a heap that keeps the brightest.
  const std::size_t capacity = out.size();
  std::size_t kept = 0;
  bool heap_mode = false;
  auto offer = [&](std::uint32_t id, std::uint32_t cell, double vmag) {
    ++result.matched;
    if (kept < capacity) {
      out[kept++] = decode(id, cell);
      return;
    }
    if (capacity == 0) return;
    if (!heap_mode) {
      std::make_heap(out.begin(), out.end(), BrighterFirst{});
      heap_mode = true;
    }
    const CatalogStar& worst = out[0];
    if (vmag > worst.vmag || (vmag == worst.vmag && id > worst.id)) return;
    std::pop_heap(out.begin(), out.end(), BrighterFirst{});
    out[capacity - 1] = decode(id, cell);
    std::push_heap(out.begin(), out.end(), BrighterFirst{});
  };

  const std::uint32_t band_lo = fmt::band_of(static_cast<std::int32_t>(dec_lo), info_.band_count);
  const std::uint32_t band_hi = fmt::band_of(static_cast<std::int32_t>(dec_hi), info_.band_count);
  std::uint32_t band_first_cell = 0;
  for (std::uint32_t b = 0; b < band_lo; ++b) {
    band_first_cell += fmt::load_u32(bands_ + std::size_t{b} * fmt::kBandEntrySize);
  }
  for (std::uint32_t b = band_lo; b <= band_hi; ++b) {
    const std::uint32_t cells = fmt::load_u32(bands_ + std::size_t{b} * fmt::kBandEntrySize);
    std::uint32_t k_first = 0;
    std::uint32_t k_count = cells;
    if (!all_ra) {
      const auto lo = static_cast<std::uint32_t>((ra0_units - ra_half_units) & 0xFFFFFFFF);
      const auto hi = static_cast<std::uint32_t>((ra0_units + ra_half_units) & 0xFFFFFFFF);
      k_first = fmt::ra_cell_of(lo, cells);
      const std::uint32_t k_last = fmt::ra_cell_of(hi, cells);
      k_count = (k_last >= k_first ? k_last - k_first : k_last + cells - k_first) + 1;
      k_count = std::min(k_count, cells);
    }
    for (std::uint32_t n = 0; n < k_count; ++n) {
      const std::uint32_t cell = band_first_cell + (k_first + n) % cells;
      const CellRange range = cell_range(cells_, cell);
      for (std::uint32_t id = range.star_begin; id < range.star_end; ++id) {
        const std::byte* rec = stars_ + std::size_t{id} * fmt::kStarSize;
        const std::int32_t dec_units = fmt::load_i32(rec + 4);
        if (dec_units < dec_lo || dec_units > dec_hi) continue;
        const std::uint32_t ra_units = fmt::load_u32(rec);
        if (!all_ra) {
          const auto d_ra = static_cast<std::int32_t>(ra_units - ra0_units);
          if (std::abs(std::int64_t{d_ra}) > ra_half_units) continue;
        }
        const double d_dec = dec_units * fmt::kRadPerUnit - dec0;
        const double d_ra =
            static_cast<std::int32_t>(ra_units - ra0_units) * fmt::kRadPerUnit - ra0_rest;
        double hav = 0.0;
        if (small) {
          const double sin_half_d_dec = sin_small(d_dec / 2);
          const double sin_half_d_ra = sin_small(d_ra / 2);
          const double cos_dec = cos_dec0 * cos_small(d_dec) - sin_dec0 * sin_small(d_dec);
          hav =
              sin_half_d_dec * sin_half_d_dec + cos_dec * cos_dec0 * sin_half_d_ra * sin_half_d_ra;
        } else {
          const double sin_half_d_dec = std::sin(d_dec / 2);
          const double sin_half_d_ra = std::sin(d_ra / 2);
          hav = sin_half_d_dec * sin_half_d_dec +
                std::cos(dec0 + d_dec) * cos_dec0 * sin_half_d_ra * sin_half_d_ra;
        }
        if (hav > hav_radius) continue;
        offer(id, cell, fmt::kVmagOffset + std::to_integer<int>(rec[8]) * fmt::kVmagStep);
      }
    }
    band_first_cell += cells;
  }
  if (heap_mode) {
    std::sort_heap(out.begin(), out.end(), BrighterFirst{});
  } else {
    std::sort(out.begin(), out.begin() + kept, BrighterFirst{});
  }
  result.count = kept;
  return result;
}

}  // namespace zenith::catalog
