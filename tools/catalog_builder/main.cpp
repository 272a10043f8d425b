// zenith_catalog_builder: the build-time catalog builder. It has no CLI11 dependency so that the
// cross build can run it for the target under qemu; users call `zenith catalog build`.
#include <cstdio>
#include <exception>
#include <string>
#include <string_view>

#include "tools/catalog_builder/catalog_builder.h"
#include "tools/catalog_builder/designations.h"

namespace {

int usage() {
  std::fprintf(
      stderr,
      "usage: zenith_catalog_builder [--stellarium DIR] [--names STAR_NAMES_FAB] [--mag-limit M] "
      "[--bands N] -o FILE\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  zenith::tools::BuildOptions options;
  std::string output;
  std::string names;
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    if (i + 1 >= argc) return usage();
    const char* value = argv[++i];
    if (arg == "--stellarium") {
      options.stellarium_dir = value;
    } else if (arg == "--names") {
      names = value;
    } else if (arg == "--mag-limit") {
      options.mag_limit = std::stod(value);
    } else if (arg == "--bands") {
      options.band_count = static_cast<std::uint32_t>(std::stoul(value));
    } else if (arg == "-o") {
      output = value;
    } else {
      return usage();
    }
  }
  if (output.empty()) return usage();
  try {
    zenith::tools::BuildReport report;
    const auto image = zenith::tools::build_catalog(options, report);
    zenith::tools::write_catalog_file(output, image);
    const auto designations = zenith::tools::write_designations_beside(
        output, image,
        names.empty() ? zenith::tools::default_star_names_path(options.stellarium_dir)
                      : std::filesystem::path(names));
    if (!designations.names_found) {
      std::fprintf(stderr,
                   "zenith_catalog_builder: warning: %s not found; %s has no proper names\n",
                   designations.names_file.c_str(), designations.path.c_str());
    }
    std::printf("%s: %zu stars (%zu flagged blend), %zu bytes (%.2f bytes per star)\n",
                output.c_str(), report.stars_written, report.blend_stars, image.size(),
                static_cast<double>(image.size()) / static_cast<double>(report.stars_written));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "zenith_catalog_builder: %s\n", e.what());
    return 1;
  }
  return 0;
}
