// zenith_pattern_builder: the build-time pattern database builder (no CLI11, so that the cross
// build can run it under qemu like the catalog builder). Reads the on-board catalog, writes
// the lost-in-space pattern database (catalog/lost_in_space/FORMAT.md).
#include <chrono>
#include <cstdio>
#include <exception>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "tools/catalog_builder/catalog_builder.h"
#include "tools/pattern_builder/pattern_builder.h"

namespace {

int usage() {
  std::fprintf(
      stderr,
      "usage: zenith_pattern_builder --catalog FILE -o FILE [--spacing DEG] [--radius DEG]\n"
      "       [--stars-per-cell N] [--mag-limit M] [--bright-mag-limit M] [--sparse-radius DEG] "
      "[--min-edge DEG] "
      "[--max-edge DEG]\n"
      "       [--bins N] [--patterns-per-bucket X]\n");
  return 2;
}

std::vector<std::byte> read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open");
  const std::vector<char> chars((std::istreambuf_iterator<char>(in)),
                                std::istreambuf_iterator<char>());
  std::vector<std::byte> bytes(chars.size());
  for (std::size_t i = 0; i < chars.size(); ++i) bytes[i] = static_cast<std::byte>(chars[i]);
  return bytes;
}

}  // namespace

int main(int argc, char** argv) {
  zenith::tools::PatternBuildOptions options;
  std::string catalog_path;
  std::string output;
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string_view arg = argv[i];
      if (i + 1 >= argc) return usage();
      const std::string value = argv[++i];
      if (arg == "--catalog") {
        catalog_path = value;
      } else if (arg == "-o") {
        output = value;
      } else if (arg == "--spacing") {
        options.cell_spacing_deg = std::stod(value);
      } else if (arg == "--radius") {
        options.cell_radius_deg = std::stod(value);
      } else if (arg == "--stars-per-cell") {
        options.stars_per_cell = static_cast<std::uint32_t>(std::stoul(value));
      } else if (arg == "--mag-limit") {
        options.mag_limit = std::stod(value);
      } else if (arg == "--sparse-radius") {
        options.sparse_cell_radius_deg = std::stod(value);
      } else if (arg == "--bright-mag-limit") {
        options.bright_mag_limit = std::stod(value);
      } else if (arg == "--min-edge") {
        options.min_edge_deg = std::stod(value);
      } else if (arg == "--max-edge") {
        options.max_edge_deg = std::stod(value);
      } else if (arg == "--bins") {
        options.ratio_bins = static_cast<std::uint32_t>(std::stoul(value));
      } else if (arg == "--patterns-per-bucket") {
        options.patterns_per_bucket = std::stod(value);
      } else {
        return usage();
      }
    }
  } catch (const std::exception&) {
    return usage();
  }
  if (catalog_path.empty() || output.empty()) return usage();
  try {
    const auto start = std::chrono::steady_clock::now();
    const std::vector<std::byte> catalog_image = read_bytes(catalog_path);
    const auto catalog = zenith::catalog::CatalogView::open(catalog_image);
    if (!catalog) {
      throw std::runtime_error(catalog_path + ": " +
                               std::string(zenith::catalog::to_string(catalog.error())));
    }
    zenith::tools::PatternBuildReport report;
    const auto image = zenith::tools::build_pattern_database(*catalog, options, report);
    zenith::tools::write_catalog_file(output, image);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf(
        "%s: %zu cells (%zu sparse), %zu stars, %zu patterns (%zu generated), %zu keys "
        "(at most %zu patterns per key), %zu buckets, %zu bytes, %.1f s\n",
        output.c_str(), report.cells, report.sparse_cells, report.stars, report.patterns,
        report.patterns_generated, report.keys, report.max_patterns_per_key, report.buckets,
        report.bytes, seconds);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "zenith_pattern_builder: %s\n", e.what());
    return 1;
  }
  return 0;
}
