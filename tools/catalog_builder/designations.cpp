#include "tools/catalog_builder/designations.h"

#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace zenith::tools {

namespace {

constexpr std::string_view kFormatLine = "# zenith star designations 1";
constexpr std::string_view kCrcKey = "# catalog_payload_crc32c ";

[[noreturn]] void fail(const std::filesystem::path& path, const std::string& what) {
  throw std::runtime_error(path.string() + ": " + what);
}

std::string crc_text(std::uint32_t crc) {
  std::array<char, 16> text{};
  std::snprintf(text.data(), text.size(), "%08x", crc);
  return text.data();
}

}  // namespace

std::map<std::uint32_t, std::string> read_star_names(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) fail(path, "cannot open");
  std::map<std::uint32_t, std::string> names;
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.find_first_not_of(" \t\r") == std::string::npos || line[0] == '#') continue;
    // `  677|_("Alpheratz") 1,2,5`: the HIP number, then the name between _(" and ").
    const std::size_t bar = line.find('|');
    const std::size_t open = line.find("_(\"", bar);
    const std::size_t close = line.find("\")", open);
    std::uint32_t hip = 0;
    std::istringstream number(line.substr(0, bar));
    if (bar == std::string::npos || open == std::string::npos || close == std::string::npos ||
        !(number >> hip) || hip == 0) {
      fail(path, "line " + std::to_string(line_number) + " is not 'HIP|_(\"name\") references'");
    }
    names.try_emplace(hip, line.substr(open + 3, close - open - 3));
  }
  return names;
}

std::filesystem::path default_star_names_path(const std::filesystem::path& stellarium_stars_dir) {
  return stellarium_stars_dir.parent_path().parent_path() / "skycultures" / "western" /
         "star_names.fab";
}

std::filesystem::path designation_path_for(const std::filesystem::path& catalog_path) {
  return catalog_path.parent_path() / (catalog_path.stem().string() + ".designations.tsv");
}

std::size_t write_designation_file(const std::filesystem::path& path,
                                   const catalog::CatalogView& catalog,
                                   const std::map<std::uint32_t, std::string>& names) {
  const std::filesystem::path temporary = path.string() + ".tmp";
  std::size_t named = 0;
  {
    std::ofstream out(temporary, std::ios::trunc);
    out << kFormatLine << "\n"
        << kCrcKey << crc_text(catalog.info().payload_crc32c) << "\n"
        << "# id\thip\tname\n";
    for (std::uint32_t id = 0; id < catalog.size(); ++id) {
      const auto star = catalog.star(id);
      if (!star.ok() || star->hip == 0) continue;
      const auto name = names.find(star->hip);
      out << id << '\t' << star->hip << '\t' << (name == names.end() ? "" : name->second) << '\n';
      if (name != names.end()) ++named;
    }
    if (!out) fail(temporary, "write failed");
  }
  std::filesystem::rename(temporary, path);
  return named;
}

DesignationReport write_designations_beside(const std::filesystem::path& catalog_path,
                                            std::span<const std::byte> image,
                                            const std::filesystem::path& names_file) {
  const auto catalog = catalog::CatalogView::open(image);
  if (!catalog.ok()) fail(catalog_path, std::string(catalog::to_string(catalog.error())));
  DesignationReport report;
  report.path = designation_path_for(catalog_path);
  report.names_file = names_file;
  report.names_found = std::filesystem::exists(names_file);
  const auto names =
      report.names_found ? read_star_names(names_file) : std::map<std::uint32_t, std::string>{};
  report.named = write_designation_file(report.path, *catalog, names);
  return report;
}

std::string designation_of(const catalog::CatalogStar& star) {
  if (star.hip != 0) return "HIP " + std::to_string(star.hip);
  constexpr double kDegPerRad = 180.0 / std::numbers::pi;
  // Truncated, not rounded: RA to 0.1 s of time, Dec to 1 arcsec.
  const auto ra_ds = static_cast<long>(std::floor(star.ra_rad * kDegPerRad / 15.0 * 36000.0));
  const auto dec_as = static_cast<long>(std::floor(std::abs(star.dec_rad) * kDegPerRad * 3600.0));
  std::array<char, 96> text{};  // room for any long, as -Wformat-truncation asks
  std::snprintf(text.data(), text.size(), "J%02ld%02ld%02ld.%ld%c%02ld%02ld%02ld",
                ra_ds / 36000 % 24, ra_ds / 600 % 60, ra_ds / 10 % 60, ra_ds % 10,
                star.dec_rad < 0.0 ? '-' : '+', dec_as / 3600, dec_as / 60 % 60, dec_as % 60);
  return text.data();
}

StarDesignations StarDesignations::read(const std::filesystem::path& path,
                                        const catalog::CatalogView& catalog) {
  std::ifstream in(path);
  if (!in) fail(path, "cannot open");
  std::string line;
  if (!std::getline(in, line) || line != kFormatLine) {
    fail(path, "not a designation file (first line is not '" + std::string(kFormatLine) + "')");
  }
  const std::string crc = crc_text(catalog.info().payload_crc32c);
  if (!std::getline(in, line) || line != std::string(kCrcKey) + crc) {
    fail(path, "made for another catalog build (this catalog's payload CRC-32C is " + crc + ")");
  }
  StarDesignations table;
  int line_number = 2;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.empty() || line[0] == '#') continue;
    const std::size_t tab1 = line.find('\t');
    const std::size_t tab2 = line.find('\t', tab1 + 1);
    std::uint32_t id = 0, hip = 0;
    std::istringstream fields(line.substr(0, tab2));
    if (tab2 == std::string::npos || !(fields >> id >> hip)) {
      fail(path, "line " + std::to_string(line_number) + " is not 'id<TAB>hip<TAB>name'");
    }
    const auto star = catalog.star(id);
    if (!star.ok() || star->hip != hip) {
      fail(path, "line " + std::to_string(line_number) + ": star " + std::to_string(id) +
                     " of the catalog is not HIP " + std::to_string(hip));
    }
    if (tab2 + 1 < line.size()) table.names_[id] = line.substr(tab2 + 1);
  }
  return table;
}

std::string_view StarDesignations::name_of(std::uint32_t id) const {
  const auto found = names_.find(id);
  return found == names_.end() ? std::string_view() : std::string_view(found->second);
}

}  // namespace zenith::tools
