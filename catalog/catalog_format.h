// The on-board catalog file format (FORMAT.md) as constants and integer codecs, shared by the
// reader (catalog.cpp) and the builder (tools/catalog_builder). All multi-byte fields are
// little-endian; every mapping between angles and cells is integer arithmetic so that the
// builder on the host and the reader on the target agree bit for bit.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <numbers>

namespace zenith::catalog::format {

inline constexpr std::uint32_t kMagic = 0x5441435A;  // "ZCAT"
inline constexpr std::uint16_t kVersion = 2;         // 2: the blend table
inline constexpr std::size_t kHeaderSize = 64;
inline constexpr std::size_t kHeaderCrcOffset = 60;
inline constexpr std::size_t kBandEntrySize = 4;   // u32 cells in the band
inline constexpr std::size_t kCellEntrySize = 8;   // u32 first star, u32 first extension
inline constexpr std::size_t kStarSize = 9;        // u32 ra, i32 dec, u8 vmag
inline constexpr std::size_t kExtensionSize = 12;  // u24 hip, i24 pm_ra*, i24 pm_dec, i24 plx

// Header field offsets.
inline constexpr std::size_t kOffMagic = 0;
inline constexpr std::size_t kOffVersion = 4;     // u16
inline constexpr std::size_t kOffHeaderSize = 6;  // u16
inline constexpr std::size_t kOffStarCount = 8;
inline constexpr std::size_t kOffExtensionCount = 12;
inline constexpr std::size_t kOffCellCount = 16;
inline constexpr std::size_t kOffBandCount = 20;
inline constexpr std::size_t kOffEpochMilliJyear = 24;   // i32, Julian epoch * 1000 (TT)
inline constexpr std::size_t kOffMagLimitMillimag = 28;  // i32
inline constexpr std::size_t kOffPayloadSize = 32;
inline constexpr std::size_t kOffPayloadCrc = 36;
inline constexpr std::size_t kOffReserved = 40;  // 20 zero bytes up to the header CRC

// Angles: one turn is 2^32 units (0.302 mas). RA as u32 in [0, 2^32), Dec as i32 in
// [-2^30, 2^30].
inline constexpr double kRadPerUnit = 2.0 * std::numbers::pi / 4294967296.0;
inline constexpr std::int64_t kDecUnitsQuarterTurn = std::int64_t{1} << 30;

// V magnitude: vmag = kVmagOffset + q * kVmagStep, q in 0..255.
inline constexpr double kVmagOffset = -2.0;
inline constexpr double kVmagStep = 0.05;
inline constexpr double kVmagMax = kVmagOffset + 255 * kVmagStep;

// Blend table: one bit per star (star id's bit id % 8 of byte id / 8) set when a neighbour can
// shift its centroid (FORMAT.md); the bits past the last star are zero.
inline constexpr std::size_t blend_table_size(std::uint64_t star_count) {
  return static_cast<std::size_t>((star_count + 7) / 8);
}

// Extension fields: 24-bit signed, proper motion in 0.01 mas/yr, parallax in 0.01 mas.
inline constexpr std::int32_t kInt24Min = -(1 << 23);
inline constexpr std::int32_t kInt24Max = (1 << 23) - 1;
inline constexpr std::int32_t kNoProperMotion = kInt24Min;  // pm_ra field: motion unknown
inline constexpr double kMasPerUnit = 0.01;

// Default sky partition: declination bands of 1.5 deg, each cut into RA cells about as wide.
inline constexpr std::uint32_t kDefaultBandCount = 120;

inline std::uint32_t load_u32(const std::byte* p) {
  std::uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = (v << 8) | static_cast<std::uint32_t>(p[i]);
  return v;
}
inline std::uint16_t load_u16(const std::byte* p) {
  return static_cast<std::uint16_t>(static_cast<std::uint32_t>(p[0]) |
                                    (static_cast<std::uint32_t>(p[1]) << 8));
}
inline std::int32_t load_i32(const std::byte* p) { return static_cast<std::int32_t>(load_u32(p)); }
inline std::int32_t load_i24(const std::byte* p) {
  const std::uint32_t raw = static_cast<std::uint32_t>(p[0]) |
                            (static_cast<std::uint32_t>(p[1]) << 8) |
                            (static_cast<std::uint32_t>(p[2]) << 16);
  return static_cast<std::int32_t>(raw << 8) >> 8;
}
inline std::uint32_t load_u24(const std::byte* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16);
}
inline void store_u32(std::byte* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::byte>((v >> (8 * i)) & 0xFF);
}
inline void store_u16(std::byte* p, std::uint16_t v) {
  p[0] = static_cast<std::byte>(v & 0xFF);
  p[1] = static_cast<std::byte>(v >> 8);
}
inline void store_i24(std::byte* p, std::int32_t v) {
  const auto u = static_cast<std::uint32_t>(v);
  for (int i = 0; i < 3; ++i) p[i] = static_cast<std::byte>((u >> (8 * i)) & 0xFF);
}

// Declination band of a Dec in units: floor((dec + 2^30) * bands / 2^31), the north pole
// folded into the last band.
inline std::uint32_t band_of(std::int32_t dec_units, std::uint32_t band_count) {
  const std::int64_t shifted = std::int64_t{dec_units} + kDecUnitsQuarterTurn;
  const std::int64_t band = (shifted * band_count) >> 31;
  return band >= band_count ? band_count - 1 : static_cast<std::uint32_t>(band);
}

// RA cell within a band of `cells` cells: floor(ra * cells / 2^32).
inline std::uint32_t ra_cell_of(std::uint32_t ra_units, std::uint32_t cells) {
  return static_cast<std::uint32_t>((std::uint64_t{ra_units} * cells) >> 32);
}

// Cells per band the builder uses: the band's widest circle cut into cells no wider than the
// band is high (at least one). Stored in the file, so the reader never recomputes it.
inline std::uint32_t default_cells_in_band(std::uint32_t band, std::uint32_t band_count) {
  const double height_rad = std::numbers::pi / band_count;
  const double dec_low = -std::numbers::pi / 2 + band * height_rad;
  const double dec_high = dec_low + height_rad;
  const double widest =
      (dec_low <= 0.0 && dec_high >= 0.0) ? 1.0 : std::fmax(std::cos(dec_low), std::cos(dec_high));
  const double cells = std::ceil(2.0 * std::numbers::pi * widest / height_rad);
  return cells < 1.0 ? 1u : static_cast<std::uint32_t>(cells);
}

}  // namespace zenith::catalog::format
