#include "tools/catalog_builder/catalog_builder.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <span>
#include <stdexcept>
#include <tuple>

#include "calib/crc32c.h"
#include "catalog/catalog.h"

namespace zenith::tools {

namespace fmt = catalog::format;

namespace {

// The Stellarium positions are ICRS at epoch J2000.0.
constexpr std::int32_t kEpochMilliJyear = 2000000;

struct Entry {
  std::uint32_t cell = 0;
  bool has_extension = false;
  std::uint8_t vmag_q = 0;
  std::uint32_t ra_units = 0;
  std::int32_t dec_units = 0;
  std::uint32_t hip = 0;
  std::int32_t pm_ra_q = fmt::kNoProperMotion;
  std::int32_t pm_dec_q = fmt::kNoProperMotion;
  std::int32_t parallax_q = 0;
  bool blend = false;

  auto order_key() const {
    return std::make_tuple(cell, !has_extension, vmag_q, ra_units, dec_units, hip);
  }
};

std::int32_t to_int24(double value, const char* what) {
  const double q = std::round(value / fmt::kMasPerUnit);
  if (!(q > fmt::kInt24Min && q <= fmt::kInt24Max)) {
    throw std::runtime_error(std::string(what) + " out of the 24-bit range of the format");
  }
  return static_cast<std::int32_t>(q);
}

void store_i32(std::byte* p, std::int32_t v) { fmt::store_u32(p, static_cast<std::uint32_t>(v)); }

}  // namespace

std::vector<std::byte> encode_catalog(const std::vector<SourceStar>& stars,
                                      const std::map<std::uint32_t, ProperMotion>& motions,
                                      double mag_limit, std::uint32_t band_count,
                                      BuildReport& report, const BlendRule& blend_rule,
                                      const std::vector<SourceStar>& companions) {
  if (!(mag_limit >= fmt::kVmagOffset && mag_limit <= fmt::kVmagMax)) {
    throw std::runtime_error("magnitude limit outside " + std::to_string(fmt::kVmagOffset) +
                             " .. " + std::to_string(fmt::kVmagMax));
  }
  if (band_count == 0 || band_count > 65536) throw std::runtime_error("bad band count");

  std::vector<std::uint32_t> cells_in_band(band_count);
  std::vector<std::uint32_t> first_cell(band_count);
  std::uint32_t cell_count = 0;
  for (std::uint32_t b = 0; b < band_count; ++b) {
    cells_in_band[b] = fmt::default_cells_in_band(b, band_count);
    first_cell[b] = cell_count;
    cell_count += cells_in_band[b];
  }

  std::vector<Entry> entries;
  entries.reserve(stars.size());
  for (const SourceStar& s : stars) {
    if (s.vmag > mag_limit) {
      ++report.fainter_dropped;
      continue;
    }
    Entry e;
    e.ra_units = static_cast<std::uint32_t>(std::llround(s.ra_rad / fmt::kRadPerUnit) & 0xFFFFFFFF);
    e.dec_units = static_cast<std::int32_t>(
        std::clamp<long long>(std::llround(s.dec_rad / fmt::kRadPerUnit),
                              -fmt::kDecUnitsQuarterTurn, fmt::kDecUnitsQuarterTurn));
    e.vmag_q = static_cast<std::uint8_t>(
        std::clamp<long>(std::lround((s.vmag - fmt::kVmagOffset) / fmt::kVmagStep), 0, 255));
    const std::uint32_t band = fmt::band_of(e.dec_units, band_count);
    e.cell = first_cell[band] + fmt::ra_cell_of(e.ra_units, cells_in_band[band]);
    e.hip = s.hip;
    if (s.hip != 0) {
      if (s.hip >= (1u << 24)) throw std::runtime_error("HIP number beyond 24 bits");
      ++report.hip_stars;
      if (const auto it = motions.find(s.hip); it != motions.end()) {
        e.pm_ra_q = to_int24(it->second.pm_ra_cosdec_mas_per_yr, "proper motion");
        e.pm_dec_q = to_int24(it->second.pm_dec_mas_per_yr, "proper motion");
        ++report.with_proper_motion;
      }
    }
    e.parallax_q = to_int24(s.parallax_mas, "parallax");
    if (e.parallax_q != 0) ++report.with_parallax;
    e.has_extension = e.hip != 0 || e.parallax_q != 0 || e.pm_ra_q != fmt::kNoProperMotion;
    entries.push_back(e);
  }
  // Every star of the sky pulls centroids, also those not written (fainter than the limit,
  // the other components of a HIP number).
  std::vector<BlendCandidate> positions(entries.size());
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const double ra = entries[i].ra_units * fmt::kRadPerUnit;
    const double dec = entries[i].dec_units * fmt::kRadPerUnit;
    positions[i] = {std::cos(dec) * std::cos(ra), std::cos(dec) * std::sin(ra), std::sin(dec),
                    fmt::kVmagOffset + entries[i].vmag_q * fmt::kVmagStep};
  }
  const auto add_unwritten = [&positions](const SourceStar& s) {
    positions.push_back({std::cos(s.dec_rad) * std::cos(s.ra_rad),
                         std::cos(s.dec_rad) * std::sin(s.ra_rad), std::sin(s.dec_rad), s.vmag});
  };
  for (const SourceStar& s : stars) {
    if (s.vmag > mag_limit) add_unwritten(s);
  }
  for (const SourceStar& s : companions) add_unwritten(s);
  const std::vector<bool> blends = mark_blends(positions, blend_rule);
  for (std::size_t i = 0; i < entries.size(); ++i) {
    entries[i].blend = blends[i];
    if (blends[i]) ++report.blend_stars;
  }
  std::sort(entries.begin(), entries.end(),
            [](const Entry& a, const Entry& b) { return a.order_key() < b.order_key(); });

  const auto star_count = static_cast<std::uint32_t>(entries.size());
  const auto extension_count = static_cast<std::uint32_t>(std::count_if(
      entries.begin(), entries.end(), [](const Entry& e) { return e.has_extension; }));
  const std::size_t payload_size = std::size_t{band_count} * fmt::kBandEntrySize +
                                   (std::size_t{cell_count} + 1) * fmt::kCellEntrySize +
                                   std::size_t{star_count} * fmt::kStarSize +
                                   std::size_t{extension_count} * fmt::kExtensionSize +
                                   fmt::blend_table_size(star_count);
  std::vector<std::byte> image(fmt::kHeaderSize + payload_size, std::byte{0});
  std::byte* bands = image.data() + fmt::kHeaderSize;
  std::byte* cells = bands + std::size_t{band_count} * fmt::kBandEntrySize;
  std::byte* star_table = cells + (std::size_t{cell_count} + 1) * fmt::kCellEntrySize;
  std::byte* ext_table = star_table + std::size_t{star_count} * fmt::kStarSize;
  std::byte* blend_table = ext_table + std::size_t{extension_count} * fmt::kExtensionSize;

  for (std::uint32_t b = 0; b < band_count; ++b) {
    fmt::store_u32(bands + std::size_t{b} * fmt::kBandEntrySize, cells_in_band[b]);
  }
  std::size_t next = 0;
  std::uint32_t ext_index = 0;
  for (std::uint32_t c = 0; c <= cell_count; ++c) {
    std::byte* cell_entry = cells + std::size_t{c} * fmt::kCellEntrySize;
    fmt::store_u32(cell_entry, static_cast<std::uint32_t>(next));
    fmt::store_u32(cell_entry + 4, ext_index);
    for (; next < entries.size() && entries[next].cell == c; ++next) {
      const Entry& e = entries[next];
      std::byte* rec = star_table + next * fmt::kStarSize;
      fmt::store_u32(rec, e.ra_units);
      store_i32(rec + 4, e.dec_units);
      rec[8] = static_cast<std::byte>(e.vmag_q);
      if (e.blend) blend_table[next / 8] |= static_cast<std::byte>(1u << (next % 8));
      if (e.has_extension) {
        std::byte* ext = ext_table + std::size_t{ext_index++} * fmt::kExtensionSize;
        fmt::store_i24(ext, static_cast<std::int32_t>(e.hip));
        fmt::store_i24(ext + 3, e.pm_ra_q);
        fmt::store_i24(ext + 6, e.pm_dec_q);
        fmt::store_i24(ext + 9, e.parallax_q);
      }
    }
  }

  std::byte* h = image.data();
  fmt::store_u32(h + fmt::kOffMagic, fmt::kMagic);
  fmt::store_u16(h + fmt::kOffVersion, fmt::kVersion);
  fmt::store_u16(h + fmt::kOffHeaderSize, static_cast<std::uint16_t>(fmt::kHeaderSize));
  fmt::store_u32(h + fmt::kOffStarCount, star_count);
  fmt::store_u32(h + fmt::kOffExtensionCount, extension_count);
  fmt::store_u32(h + fmt::kOffCellCount, cell_count);
  fmt::store_u32(h + fmt::kOffBandCount, band_count);
  store_i32(h + fmt::kOffEpochMilliJyear, kEpochMilliJyear);
  store_i32(h + fmt::kOffMagLimitMillimag,
            static_cast<std::int32_t>(std::lround(mag_limit * 1000)));
  fmt::store_u32(h + fmt::kOffPayloadSize, static_cast<std::uint32_t>(payload_size));
  const std::span<const std::byte> all(image);
  fmt::store_u32(h + fmt::kOffPayloadCrc, crc32c(all.subspan(fmt::kHeaderSize)));
  fmt::store_u32(h + fmt::kHeaderCrcOffset, crc32c(all.first(fmt::kHeaderCrcOffset)));

  report.stars_written = star_count;
  // The reader is the format's definition: never hand out an image it would refuse.
  if (auto view = catalog::CatalogView::open(all); !view) {
    throw std::logic_error(std::string("builder wrote an invalid catalog: ") +
                           std::string(catalog::to_string(view.error())));
  }
  return image;
}

std::vector<std::byte> build_catalog(const BuildOptions& options, BuildReport& report) {
  std::vector<SourceStar> all;
  BuildProgress progress;
  progress.files_total = default_star_file_names().size() + 1;
  const auto step = [&](const std::string& file) {
    progress.file = file;
    progress.stars_read = all.size();
    if (options.on_progress) options.on_progress(progress);
  };
  for (const std::string& name : default_star_file_names()) {
    step(name);
    report.files.push_back(read_star_file(options.stellarium_dir / name, all));
    ++progress.files_read;
  }
  report.stars_read = all.size();
  step("hip_pm.dat");
  const auto motions = read_hip_proper_motions(options.stellarium_dir / "hip_pm.dat");
  ++progress.files_read;
  step("");

  // One entry per HIP number: the brightest component (the first one read on a tie).
  std::map<std::uint32_t, std::size_t> brightest;
  for (std::size_t i = 0; i < all.size(); ++i) {
    if (all[i].hip == 0) continue;
    auto [it, inserted] = brightest.try_emplace(all[i].hip, i);
    if (!inserted && all[i].vmag < all[it->second].vmag) it->second = i;
  }
  std::vector<SourceStar> unique;
  std::vector<SourceStar> repeats;
  unique.reserve(all.size());
  for (std::size_t i = 0; i < all.size(); ++i) {
    if (all[i].hip != 0 && brightest.at(all[i].hip) != i) {
      ++report.hip_repeats_dropped;
      repeats.push_back(all[i]);
      continue;
    }
    unique.push_back(all[i]);
  }
  return encode_catalog(unique, motions, options.mag_limit, options.band_count, report,
                        options.blend, repeats);
}

void write_catalog_file(const std::filesystem::path& path, const std::vector<std::byte>& image) {
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
  const std::filesystem::path temporary = path.string() + ".tmp";
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(image.data()),
              static_cast<std::streamsize>(image.size()));
    if (!out) throw std::runtime_error(temporary.string() + ": write failed");
  }
  std::filesystem::rename(temporary, path);
}

}  // namespace zenith::tools
