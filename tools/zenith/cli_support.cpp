#include "tools/zenith/cli_support.h"

#include <cmath>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>

#include "firmware/sim/sky_scene_provider.h"

namespace zenith::tools {
namespace {

constexpr double kRadPerDeg = std::numbers::pi / 180.0;
constexpr double kSecondsPerDay = 86400.0;
constexpr double kUnixEpochJd = 2440587.5;

}  // namespace

void add_observing_options(CLI::App& command, ObservingOptions& o) {
  command.add_option("--utc", o.utc, "UTC of mid-exposure, ISO 8601 (default: the frame's)");
  command.add_option("--lat", o.lat_deg, "Site geodetic latitude, degrees north")
      ->check(CLI::Range(-90.0, 90.0));
  command.add_option("--lon", o.lon_deg, "Site longitude, degrees east")
      ->check(CLI::Range(-360.0, 360.0));
  command.add_option("--height", o.height_m, "Site height above the ellipsoid, m");
  command.add_option("--dut1", o.dut1_s, "UT1 - UTC, s");
  command.add_option("--pressure", o.pressure_hpa, "Air pressure, hPa (0: no refraction)");
  command.add_option("--temperature", o.temperature_c, "Air temperature, C");
  command.add_option("--humidity", o.humidity, "Relative humidity, 0..1");
  command.add_option("--base-attitude", o.base_attitude,
                     "Base heading,pitch,roll in degrees (default 0,0,0: level, fiducial north)");
  command.add_option("--optics", o.optics_file, "Nominal optics JSON (default: the seed's)");
  command.add_option("--catalog", o.catalog_file, "On-board catalog (default: the installed)");
  command.add_flag("--accept-dubious-year", o.accept_dubious_year,
                   "Accept times after ERFA's leap-second table (simulations of future dates)");
}

calib::BaseAttitude parse_base_attitude(const std::string& text) {
  std::stringstream in(text);
  double h = 0, p = 0, r = 0;
  char c1 = 0, c2 = 0;
  if (!(in >> h >> c1 >> p >> c2 >> r) || c1 != ',' || c2 != ',' || !in.eof() ||
      std::abs(p) > 90.0 || std::abs(r) > 180.0) {
    throw CommandError(ExitStatus::kUsage,
                       "--base-attitude must be heading,pitch,roll in degrees, e.g. 37,2,-1.5 "
                       "(got '" +
                           text + "')");
  }
  return {h * kRadPerDeg, p * kRadPerDeg, r * kRadPerDeg};
}

calib::Optics load_optics(const std::string& path) {
  calib::Optics optics;
  if (path.empty()) return optics;
  std::ifstream in(path);
  if (!in) throw CommandError(ExitStatus::kUnreadableInput, path + ": cannot open optics file");
  try {
    const nlohmann::json j = nlohmann::json::parse(in);
    optics.focal_length_mm = j.value("focal_length_mm", optics.focal_length_mm);
    optics.pixel_pitch_x_mm = j.value("pixel_pitch_x_mm", optics.pixel_pitch_x_mm);
    optics.pixel_pitch_y_mm = j.value("pixel_pitch_y_mm", optics.pixel_pitch_y_mm);
    optics.width_px = j.value("width_px", optics.width_px);
    optics.height_px = j.value("height_px", optics.height_px);
  } catch (const nlohmann::json::exception& e) {
    throw CommandError(ExitStatus::kUnreadableInput,
                       path + ": not a usable optics JSON file (" + e.what() + ")");
  }
  if (!optics.valid()) {
    throw CommandError(ExitStatus::kUnreadableInput,
                       path + ": optics values must be finite and positive");
  }
  return optics;
}

hal::FrameView LoadedFrame::view() const { return hal::frame_view(info, pixels); }

LoadedFrame load_frame(const std::string& path) {
  LoadedFrame frame;
  frame.path = path;
  frame.pixels.resize(hal::kFrameFileCapacityBytes);
  const hal::HalError error = hal::read_frame_file(path.c_str(), frame.pixels, frame.info);
  if (error != hal::HalError::kNone) {
    std::string detail = frame.info.error_detail;
    // A size or format refusal names the limit itself; the action is to convert the frame.
    const std::string action =
        error == hal::HalError::kUnsupported
            ? " — convert the frame to what the device takes"
            : " — give FITS frames (zenith simulate, or the camera's recordings) or binary PGM "
              "(P5) frames";
    throw CommandError(
        ExitStatus::kUnreadableInput,
        path + ": " + hal::to_string(error) + (detail.empty() ? "" : ": " + detail) + action);
  }
  return frame;
}

catalog::ObservingConditions conditions_for(const ObservingOptions& o,
                                            const hal::FrameFileInfo* frame) {
  catalog::ObservingConditions c;
  if (o.utc) {
    const auto utc = catalog::parse_utc_iso8601(*o.utc);
    if (!utc.ok()) {
      throw CommandError(ExitStatus::kUsage,
                         "--utc '" + *o.utc + "': " + std::string(catalog::to_string(utc.error())));
    }
    c.utc = *utc;
  } else if (frame != nullptr && frame->has_utc) {
    c.utc = firmware::utc_from_unix_ns(frame->utc_mid_unix_ns);
  } else {
    throw CommandError(ExitStatus::kUsage,
                       "the frame has no time (a PGM, or a FITS without DATE-AVG/DATE-OBS): "
                       "give --utc");
  }
  const bool header_site = frame != nullptr && frame->has_site;
  if (o.lat_deg && o.lon_deg) {
    c.site.latitude_rad = *o.lat_deg * kRadPerDeg;
    c.site.east_longitude_rad = *o.lon_deg * kRadPerDeg;
    c.site.height_m = o.height_m.value_or(0.0);
  } else if (header_site && !o.lat_deg && !o.lon_deg) {
    c.site.latitude_rad = frame->site.latitude_deg * kRadPerDeg;
    c.site.east_longitude_rad = frame->site.longitude_deg * kRadPerDeg;
    c.site.height_m = o.height_m.value_or(frame->site.height_m);
  } else {
    throw CommandError(ExitStatus::kUsage,
                       "the site is unknown: give --lat and --lon (or use FITS frames with "
                       "SITELAT/SITELONG)");
  }
  c.earth.dut1_s = o.dut1_s;
  c.weather.pressure_hpa = o.pressure_hpa;
  c.weather.temperature_c = o.temperature_c;
  c.weather.relative_humidity = o.humidity;
  c.accept_dubious_year = o.accept_dubious_year;
  return c;
}

OpenCatalog::OpenCatalog(const std::string& path)
    : path_(path.empty() ? default_catalog_path() : std::filesystem::path(path)) {
  const std::filesystem::path& p = path_;
  const std::string advice =
      " — give a catalog made by `zenith catalog build -o FILE` with --catalog, or leave "
      "--catalog out for the installed one";
  try {
    file_ = std::make_unique<MappedFile>(p);
  } catch (const std::exception& e) {
    throw CommandError(ExitStatus::kUnreadableInput,
                       std::string("cannot open the catalog ") + e.what() + advice);
  }
  const auto opened = catalog::CatalogView::open(file_->bytes());
  if (!opened.ok()) {
    throw CommandError(ExitStatus::kUnreadableInput,
                       p.string() + " is not a usable star catalog: " +
                           std::string(catalog::to_string(opened.error())) + advice);
  }
  view_ = *opened;
}

StarDesignations load_designations(const OpenCatalog& catalog) {
  try {
    return StarDesignations::read(designation_path_for(catalog.path()), catalog.view());
  } catch (const std::exception& e) {
    std::cerr << "zenith: warning: no star names: " << e.what()
              << "; stars are named by HIP number or J2000 place only — rebuild the catalog "
                 "with `zenith catalog build -o FILE`, which writes the designation file "
                 "beside it\n";
    return {};
  }
}

nlohmann::json designation_json(const catalog::CatalogStar& star,
                                const StarDesignations& designations) {
  const std::string_view name = designations.name_of(star.id);
  return {{"designation", designation_of(star)},
          {"name", name.empty() ? nlohmann::json() : nlohmann::json(name)}};
}

std::string iso_from_utc(const catalog::UtcInstant& utc) {
  const double unix_s = ((utc.jd1 - kUnixEpochJd) + utc.jd2) * kSecondsPerDay;
  std::array<char, hal::kIsoUtcCapacity> text{};
  const auto unix_ns = static_cast<std::int64_t>(std::llround(unix_s * 1e6)) * 1000;
  if (hal::format_iso_utc(unix_ns, text) != hal::HalError::kNone) return "";
  return text.data();
}

}  // namespace zenith::tools
