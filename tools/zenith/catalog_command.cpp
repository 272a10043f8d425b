// `zenith catalog build|info|cone`: build the on-board catalog, describe one, and list the
// stars of a cone with their observed and apparent places.
#include <cmath>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "catalog/astrometry.h"
#include "catalog/catalog.h"
#include "tools/catalog_builder/catalog_builder.h"
#include "tools/zenith/cli_support.h"
#include "tools/zenith/commands.h"
#include "tools/zenith/progress_line.h"

namespace zenith::tools {

namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;

struct BuildArgs {
  std::string stellarium = kDefaultStellariumDir;
  double mag_limit = kDefaultMagLimit;
  std::string output;
  bool json = false;
  bool quiet = false;
};

struct InfoArgs {
  std::string catalog;
  bool json = false;
};

struct ConeArgs {
  std::string catalog;
  double ra_deg = 0.0;
  double dec_deg = 0.0;
  double radius_deg = 0.0;
  std::size_t max_stars = 10000;
  std::optional<std::string> utc;
  std::optional<double> lat_deg;
  std::optional<double> lon_deg;
  double height_m = 0.0;
  double pressure_hpa = 0.0;
  double temperature_c = 15.0;
  double humidity = 0.0;
  TimeScaleOptions time;
  bool json = false;
};

std::filesystem::path catalog_path(const std::string& given) {
  return given.empty() ? default_catalog_path() : std::filesystem::path(given);
}

void run_build(const BuildArgs& args) {
  BuildOptions options;
  options.stellarium_dir = args.stellarium;
  options.mag_limit = args.mag_limit;
  ProgressLine progress(args.quiet);
  options.on_progress = [&progress](const BuildProgress& p) {
    const std::size_t percent = 100 * p.files_read / (p.files_total + 1);
    progress.update(
        "catalog build: " + (p.file.empty() ? std::string("encoding") : "reading " + p.file) +
        " (" + std::to_string(p.files_read) + "/" + std::to_string(p.files_total) + " files), " +
        std::to_string(p.stars_read) + " stars so far, " + std::to_string(percent) + "%");
  };
  BuildReport report;
  std::vector<std::byte> image;
  try {
    image = build_catalog(options, report);
  } catch (const std::exception& e) {
    throw CommandError(ExitStatus::kUnreadableInput,
                       std::string(e.what()) +
                           " — give the folder of Stellarium's star files (stars_*.cat, "
                           "hip_pm.dat) with --stellarium, or install stellarium-data "
                           "(tools/setup.sh)");
  }
  try {
    write_catalog_file(args.output, image);
  } catch (const std::exception& e) {
    throw CommandError(ExitStatus::kUnreadableInput, "cannot write the catalog " + args.output +
                                                         ": " + e.what() +
                                                         " — choose a writable path with -o");
  }
  DesignationReport designations;
  try {
    designations = write_designations_beside(args.output, image,
                                             default_star_names_path(options.stellarium_dir));
  } catch (const std::exception& e) {
    throw CommandError(ExitStatus::kUnreadableInput,
                       std::string("cannot write the designation file: ") + e.what() +
                           " — choose a writable folder with -o");
  }
  progress.finish();
  if (!designations.names_found) {
    std::cerr << "zenith: warning: " << designations.names_file.string()
              << " not found, so the designation file has HIP numbers but no proper names — "
                 "install stellarium-data (tools/setup.sh)\n";
  }
  nlohmann::json files = nlohmann::json::array();
  for (const StarFileInfo& f : report.files) {
    files.push_back({{"name", f.name},
                     {"level", f.level},
                     {"stars", f.stars},
                     {"vmag_min", f.vmag_min},
                     {"vmag_max", f.vmag_max}});
  }
  const nlohmann::json out = {
      {"output", args.output},
      {"designations", designations.path.string()},
      {"named_stars", designations.named},
      {"files", files},
      {"stars_read", report.stars_read},
      {"hip_repeats_dropped", report.hip_repeats_dropped},
      {"fainter_dropped", report.fainter_dropped},
      {"stars", report.stars_written},
      {"hip_stars", report.hip_stars},
      {"with_proper_motion", report.with_proper_motion},
      {"with_parallax", report.with_parallax},
      {"blend_stars", report.blend_stars},
      {"size_bytes", image.size()},
      {"bytes_per_star", static_cast<double>(image.size()) /
                             static_cast<double>(std::max<std::size_t>(report.stars_written, 1))}};
  if (args.json) {
    std::cout << out.dump(2) << "\n";
  } else {
    std::cout << args.output << ": " << report.stars_written << " stars (" << report.blend_stars
              << " flagged blend), " << image.size() << " bytes; designations in "
              << designations.path.string() << "\n";
  }
}

void run_info(const InfoArgs& args) {
  const auto path = catalog_path(args.catalog);
  const OpenCatalog catalog(path.string());
  const catalog::CatalogInfo& info = catalog.view().info();
  const nlohmann::json out = {
      {"path", path.string()},
      {"version", info.version},
      {"stars", info.star_count},
      {"extensions", info.extension_count},
      {"bands", info.band_count},
      {"cells", info.cell_count},
      {"epoch_jyear", info.epoch_jyear},
      {"mag_limit", info.mag_limit},
      {"payload_crc32c", info.payload_crc32c},
      {"size_bytes", info.size_bytes},
      {"bytes_per_star", static_cast<double>(info.size_bytes) /
                             static_cast<double>(std::max<std::uint32_t>(info.star_count, 1))}};
  if (args.json) {
    std::cout << out.dump(2) << "\n";
  } else {
    std::cout << path.string() << ": " << info.star_count << " stars to V " << info.mag_limit
              << ", epoch J" << info.epoch_jyear << ", " << info.size_bytes << " bytes\n";
  }
}

std::unique_ptr<catalog::ObservedPlaceContext> make_context(const ConeArgs& args) {
  const bool any = args.utc || args.lat_deg || args.lon_deg;
  if (!any) return nullptr;
  if (!args.utc || !args.lat_deg || !args.lon_deg) {
    throw CommandError(ExitStatus::kUsage,
                       "observed places need --utc, --lat and --lon together (or none of them "
                       "for catalog places only)");
  }
  auto utc = catalog::parse_utc_iso8601(*args.utc);
  if (!utc) {
    throw CommandError(ExitStatus::kUsage, "--utc '" + *args.utc +
                                               "': " + std::string(to_string(utc.error())) +
                                               " — e.g. 2011-12-14T11:53:39.343Z");
  }
  catalog::ObservingConditions conditions;
  conditions.utc = *utc;
  conditions.site = {*args.lat_deg / kDegPerRad, *args.lon_deg / kDegPerRad, args.height_m};
  conditions.tai_minus_utc_s = args.time.tai_minus_utc_s;
  conditions.dut1_s = args.time.dut1_s;
  conditions.weather.pressure_hpa = args.pressure_hpa;
  conditions.weather.temperature_c = args.temperature_c;
  conditions.weather.relative_humidity = args.humidity;
  auto context = std::make_unique<catalog::ObservedPlaceContext>();
  if (auto status = context->init(conditions); !status) {
    throw CommandError(ExitStatus::kUsage, astrometry_rejection(status.error(), conditions));
  }
  print_warnings(time_warnings(conditions));
  return context;
}

void run_cone(const ConeArgs& args) {
  const auto path = catalog_path(args.catalog);
  const OpenCatalog catalog(path.string());
  const catalog::CatalogView& view = catalog.view();
  const StarDesignations designations = load_designations(catalog);
  const auto context = make_context(args);
  const double ra = args.ra_deg / kDegPerRad;
  const double dec = args.dec_deg / kDegPerRad;
  const Eigen::Vector3d dir(std::cos(dec) * std::cos(ra), std::cos(dec) * std::sin(ra),
                            std::sin(dec));
  std::vector<catalog::CatalogStar> stars(args.max_stars);
  auto found = view.cone_search(dir, args.radius_deg / kDegPerRad, stars);
  if (!found) {
    throw CommandError(ExitStatus::kUsage, "cone search: " + std::string(to_string(found.error())) +
                                               " — --radius must be positive and at most 90 deg");
  }
  if (found->truncated()) {
    std::cerr << "zenith: " << found->matched << " stars in the cone, listing the brightest "
              << found->count << " (--max)\n";
  }
  nlohmann::json out = nlohmann::json::array();
  for (std::size_t i = 0; i < found->count; ++i) {
    const catalog::CatalogStar& s = stars[i];
    nlohmann::json j = {{"id", s.id},
                        {"hip", s.hip == 0 ? nlohmann::json() : nlohmann::json(s.hip)},
                        {"vmag", s.vmag},
                        {"ra_deg", s.ra_rad * kDegPerRad},
                        {"dec_deg", s.dec_rad * kDegPerRad},
                        {"parallax_mas", s.parallax_mas}};
    j.update(designation_json(s, designations));
    if (s.has_proper_motion) {
      j["pm_ra_cosdec_mas_yr"] = s.pm_ra_cosdec_mas_per_yr;
      j["pm_dec_mas_yr"] = s.pm_dec_mas_per_yr;
    }
    if (context) {
      auto observed = context->observed(s);
      auto apparent = context->apparent(s);
      if (!observed || !apparent) {
        throw CommandError(ExitStatus::kNoSolution, "no observed place for " + designation_of(s) +
                                                        " (catalog id " + std::to_string(s.id) +
                                                        ")");
      }
      j["az_deg"] = observed->azimuth_rad * kDegPerRad;
      j["el_deg"] = observed->elevation_rad * kDegPerRad;
      j["ra_app_deg"] = apparent->ra_rad * kDegPerRad;
      j["dec_app_deg"] = apparent->dec_rad * kDegPerRad;
    }
    out.push_back(std::move(j));
  }
  std::cout << (args.json ? out.dump(2) : out.dump()) << "\n";
}

}  // namespace

void register_catalog_command(CLI::App& app) {
  CLI::App* group = app.add_subcommand("catalog", "Build, describe and search star catalogs");
  group->require_subcommand(1);
  group->footer("Example: zenith catalog info");

  auto build = std::make_shared<BuildArgs>();
  CLI::App* b = group->add_subcommand(
      "build", "Build the on-board catalog from Stellarium's star files (stellarium-data)");
  b->add_option("--stellarium", build->stellarium,
                "Folder of Stellarium's stars_*.cat and hip_pm.dat")
      ->capture_default_str();
  b->add_option("--mag-limit", build->mag_limit, "Faintest V magnitude kept")
      ->check(CLI::Range(catalog::format::kVmagOffset, catalog::format::kVmagMax))
      ->capture_default_str();
  b->add_option("-o,--output", build->output, "Catalog file to write")->required();
  b->add_flag("--json", build->json, "Print the build report as JSON");
  b->add_flag("--quiet", build->quiet, "No progress line on the terminal");
  b->footer("Example: zenith catalog build --mag-limit 9 -o /tmp/stars9.zcat");
  b->callback([build] { run_build(*build); });

  auto info = std::make_shared<InfoArgs>();
  CLI::App* i = group->add_subcommand("info", "Describe a catalog file: stars, limit, epoch, size");
  i->add_option("--catalog", info->catalog, "Catalog file (default: the installed one)");
  i->add_flag("--json", info->json, "Print JSON");
  i->footer("Example: zenith catalog info --json");
  i->callback([info] { run_info(*info); });

  auto cone = std::make_shared<ConeArgs>();
  CLI::App* c = group->add_subcommand(
      "cone",
      "List the stars of a cone, brightest first (JSON); with --utc, --lat and --lon "
      "also their observed (az/el) and apparent places");
  c->add_option("--catalog", cone->catalog, "Catalog file (default: the installed one)");
  c->add_option("--ra", cone->ra_deg, "Cone centre RA, ICRS, deg")
      ->required()
      ->check(CLI::Range(-360.0, 360.0));
  c->add_option("--dec", cone->dec_deg, "Cone centre Dec, ICRS, deg")
      ->required()
      ->check(CLI::Range(-90.0, 90.0));
  c->add_option("--radius", cone->radius_deg, "Cone radius, deg")
      ->required()
      ->check(CLI::Range(0.0, 90.0));
  c->add_option("--max", cone->max_stars, "Most stars listed")
      ->check(CLI::Range(std::size_t{1}, std::size_t{10'000'000}))
      ->capture_default_str();
  c->add_option("--utc", cone->utc, "Mid-exposure UTC, ISO 8601 (2011-12-14T11:53:39.343Z)");
  c->add_option("--lat", cone->lat_deg, "Geodetic latitude, deg north")
      ->check(CLI::Range(-90.0, 90.0));
  c->add_option("--lon", cone->lon_deg, "East longitude, deg")->check(CLI::Range(-360.0, 360.0));
  c->add_option("--height", cone->height_m, "Height above the ellipsoid, m");
  c->add_option("--pressure", cone->pressure_hpa, "Pressure, hPa (0: no refraction)");
  c->add_option("--temperature", cone->temperature_c, "Temperature, C");
  c->add_option("--humidity", cone->humidity, "Relative humidity, 0..1")
      ->check(CLI::Range(0.0, 1.0));
  add_time_scale_options(*c, cone->time);
  c->add_flag("--json", cone->json, "Pretty-print the JSON array");
  c->footer(
      "Example: zenith catalog cone --ra 101.287 --dec -16.716 --radius 0.5 "
      "--utc 2011-12-14T16:00:00Z --lat 38.52 --lon 121.39");
  c->callback([cone] { run_cone(*cone); });
}

}  // namespace zenith::tools
