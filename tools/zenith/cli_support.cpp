#include "tools/zenith/cli_support.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <numbers>
#include <set>
#include <sstream>
#include <utility>

#include "firmware/image/bayer_luminance.h"
#include "firmware/image/dark_frame.h"

namespace zenith::tools {
namespace {

constexpr double kRadPerDeg = std::numbers::pi / 180.0;
constexpr double kSecondsPerDay = 86400.0;
constexpr double kUnixEpochJd = 2440587.5;
constexpr double kDegPerRad = 180.0 / std::numbers::pi;

std::string number_text(double value, int decimals) {
  std::array<char, 48> text{};
  std::snprintf(text.data(), text.size(), "%.*f", decimals, value);
  return text.data();
}

std::string day_of(const catalog::UtcInstant& utc) {
  const auto day = catalog::calendar_day(utc);
  return day ? iso_day(*day) : iso_from_utc(utc);
}

}  // namespace

std::string iso_day(const catalog::CalendarDay& day) {
  std::array<char, 16> text{};
  std::snprintf(text.data(), text.size(), "%04d-%02d-%02d", day.year, day.month, day.day);
  return text.data();
}

void add_time_scale_options(CLI::App& command, TimeScaleOptions& o) {
  command.add_option("--tai-utc", o.tai_minus_utc_s,
                     "TAI - UTC, whole seconds: the leap seconds, from IERS Bulletin C (default: "
                     "ERFA's table for the date; needed with --dut1 after " +
                         iso_day(catalog::kLastDayOfDefaultTimeScales) + ")");
  command.add_option("--dut1", o.dut1_s,
                     "UT1 - UTC, s, -1..1, from IERS Bulletin A (default 0; needed with "
                     "--tai-utc after " +
                         iso_day(catalog::kLastDayOfDefaultTimeScales) + ")");
}

void add_observing_options(CLI::App& command, ObservingOptions& o) {
  command.add_option("--utc", o.utc, "UTC of mid-exposure, ISO 8601 (default: the frame's)");
  command.add_option("--lat", o.lat_deg, "Site geodetic latitude, degrees north")
      ->check(CLI::Range(-90.0, 90.0));
  command.add_option("--lon", o.lon_deg, "Site longitude, degrees east")
      ->check(CLI::Range(-360.0, 360.0));
  command.add_option("--height", o.height_m, "Site height above the ellipsoid, m");
  add_time_scale_options(command, o.time);
  command.add_option("--pressure", o.pressure_hpa, "Air pressure, hPa (0: no refraction)");
  command.add_option("--temperature", o.temperature_c, "Air temperature, C");
  command.add_option("--humidity", o.humidity, "Relative humidity, 0..1");
  command.add_option("--base-attitude", o.base_attitude,
                     "Base heading,pitch,roll in degrees (default 0,0,0: level, fiducial north)");
  command.add_option("--optics", o.optics_file,
                     "Optics file (calib/README.md: focal_length_mm, pixel_pitch_um, width_px, "
                     "height_px = ...; default: the seed's sensor)");
  command.add_option("--catalog", o.catalog_file, "On-board catalog (default: the installed)");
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

namespace {

// The seed's sensor, whose focal length its factory data give to 1 %.
calib::CameraOptics seed_camera() {
  calib::CameraOptics camera;
  camera.focal_length_tolerance = 0.01;
  return camera;
}

calib::CameraOptics json_optics(const std::string& path, const std::string& text) {
  calib::CameraOptics camera = seed_camera();
  calib::Optics& optics = camera.optics;
  try {
    const nlohmann::json j = nlohmann::json::parse(text);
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
  return camera;
}

}  // namespace

calib::CameraOptics load_camera_optics(const std::string& path) {
  if (path.empty()) return seed_camera();
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CommandError(ExitStatus::kUnreadableInput, path + ": cannot open optics file");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t first = text.find_first_not_of(" \t\r\n");
  if (first != std::string::npos && text[first] == '{') return json_optics(path, text);
  calib::OpticsFileDiagnostic where;
  const auto parsed = calib::parse_optics_file(text, where);
  if (!parsed.ok()) {
    const std::string line = where.line > 0 ? ", line " + std::to_string(where.line) : "";
    const std::string key = where.key[0] != '\0' ? std::string(" '") + where.key.data() + "'" : "";
    throw CommandError(ExitStatus::kUnreadableInput,
                       path + line + ": not a usable optics file: " +
                           std::string(calib::to_string(parsed.error())) + key +
                           " — see 'The optics file' in calib/README.md (focal_length_mm, "
                           "pixel_pitch_um, width_px, height_px = ...)");
  }
  return *parsed;
}

hal::FrameView LoadedFrame::view() const { return hal::frame_view(info, pixels); }

LoadedFrame load_frame(const std::string& path) {
  LoadedFrame frame;
  frame.path = path;
  frame.pixels.resize(hal::kFrameFileCapacityBytes);
  const hal::HalError error = hal::read_any_frame_file(path.c_str(), frame.pixels, frame.info);
  if (error != hal::HalError::kNone) {
    std::string detail = frame.info.error_detail;
    // A format refusal names what is taken; the action is to convert the frame. A frame larger
    // than the capacity names its own action (crop, or rebuild).
    const std::string action =
        frame.info.larger_than_capacity ? ""
        : error == hal::HalError::kUnsupported
            ? " — convert the frame to what the device takes"
            : " — give FITS frames (zenith simulate, or the camera's recordings), binary PGM "
              "(P5), PNG or TIFF frames";
    throw CommandError(
        ExitStatus::kUnreadableInput,
        path + ": " + hal::to_string(error) + (detail.empty() ? "" : ": " + detail) + action);
  }
  // The buffer holds the capacity; the frame keeps only its own pixels.
  frame.pixels.resize(frame.info.data_bytes);
  frame.pixels.shrink_to_fit();
  return frame;
}

void add_dark_option(CLI::App& command, ObservingOptions& o) {
  command.add_option("--dark", o.dark_file,
                     "Dark frame (shutter closed, same exposure, gain and temperature; `zenith "
                     "dark` makes one of several) subtracted from every frame");
}

namespace {

std::string frame_layout(const hal::FrameFileInfo& info) {
  return std::to_string(info.width_px) + " x " + std::to_string(info.height_px) + " at " +
         std::to_string(info.significant_bits) + " bits";
}

}  // namespace

FrameLoader::FrameLoader(const std::string& dark_path, calib::SensorLayout sensor)
    : sensor_(sensor) {
  if (dark_path.empty()) return;
  dark_ = load_frame(dark_path);
  const auto pedestal = firmware::dark_pedestal_adu(dark_->view());
  if (!pedestal.ok()) {
    throw CommandError(
        ExitStatus::kUnreadableInput,
        dark_path + ": not a usable dark frame (" + firmware::to_string(pedestal.error()) + ")");
  }
  pedestal_adu_ = *pedestal;
}

namespace {

// A raw Bayer mosaic with its channels equalised; an RGB file is refused (its colour is already
// mixed).
void to_luminance(LoadedFrame& frame, calib::SensorLayout sensor) {
  if (frame.info.reduced_from_colour) {
    throw CommandError(ExitStatus::kUnreadableInput,
                       frame.path + ": an RGB file, but the optics say sensor = " +
                           std::string(calib::to_string(sensor)) +
                           " (a raw mosaic in a mono file) — give the camera's raw frames, or "
                           "sensor = mono for colour files (read as their BT.709 luminance)");
  }
  std::vector<std::byte> pixels(frame.info.data_bytes);
  hal::FrameView luminance;
  const auto converted = firmware::bayer_luminance(frame.view(), sensor, pixels, luminance);
  if (!converted.ok()) {
    throw CommandError(ExitStatus::kUnreadableInput, frame.path + ": not a usable Bayer frame: " +
                                                         firmware::to_string(converted.error()));
  }
  frame.pixels = std::move(pixels);
}

}  // namespace

LoadedFrame FrameLoader::load(const std::string& path) const {
  LoadedFrame frame = load_frame(path);
  subtract_dark(frame);
  if (sensor_ != calib::SensorLayout::kMono) to_luminance(frame, sensor_);
  return frame;
}

void FrameLoader::subtract_dark(LoadedFrame& frame) const {
  if (!dark_) return;
  const std::string& path = frame.path;
  std::vector<std::byte> corrected_pixels(frame.info.data_bytes);
  hal::FrameView corrected;
  const auto subtracted = firmware::subtract_dark(frame.view(), dark_->view(), pedestal_adu_,
                                                  corrected_pixels, corrected);
  if (!subtracted.ok()) {
    throw CommandError(ExitStatus::kUnreadableInput,
                       path + ": " + firmware::to_string(subtracted.error()) + ": the frame is " +
                           frame_layout(frame.info) + ", the dark frame " + dark_->path + " " +
                           frame_layout(dark_->info) +
                           " — take the dark with the same camera and settings");
  }
  frame.pixels = std::move(corrected_pixels);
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
    c.utc = catalog::utc_from_unix_ns(frame->utc_mid_unix_ns);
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
  c.tai_minus_utc_s = o.time.tai_minus_utc_s;
  c.dut1_s = o.time.dut1_s;
  c.weather.pressure_hpa = o.pressure_hpa;
  c.weather.temperature_c = o.temperature_c;
  c.weather.relative_humidity = o.humidity;
  check_conditions(c);
  return c;
}

void check_conditions(const catalog::ObservingConditions& conditions) {
  catalog::ObservedPlaceContext context;
  const auto initialised = context.init(conditions);
  if (!initialised.ok()) {
    throw CommandError(ExitStatus::kUsage, astrometry_rejection(initialised.error(), conditions));
  }
}

std::string astrometry_rejection(catalog::AstrometryError error,
                                 const catalog::ObservingConditions& c) {
  using E = catalog::AstrometryError;
  const std::string why = " (" + std::string(catalog::to_string(error)) + ")";
  const std::string last_day = iso_day(catalog::kLastDayOfDefaultTimeScales);
  switch (error) {
    case E::kBadTimeString:
    case E::kBadDate:
      return "the frame's time " + iso_from_utc(c.utc) + " was rejected" + why +
             ": give --utc (ISO 8601 UTC, e.g. 2011-12-14T11:53:39.343Z) or correct the frame's "
             "DATE-AVG / DATE-OBS";
    case E::kTimeScalesNeeded:
      return "the frame's date " + day_of(c.utc) + " is after " + last_day +
             ", the last day TAI - UTC and UT1 - UTC may be left to their defaults (ERFA's "
             "leap-second table, and 0): give --tai-utc SECONDS (TAI - UTC, IERS Bulletin C) and "
             "--dut1 SECONDS (UT1 - UTC, IERS Bulletin A)";
    case E::kBadTaiMinusUtc:
      return "--tai-utc " + number_text(c.tai_minus_utc_s.value_or(0.0), 3) + " was rejected" +
             why + ": give TAI - UTC in whole seconds from IERS Bulletin C (37 s since 2017)";
    case E::kBadDut1:
      return "--dut1 " + number_text(c.dut1_s.value_or(0.0), 4) + " was rejected" + why +
             ": give UT1 - UTC from IERS Bulletin A, within -1..1 s";
    case E::kBadLatitude:
      return "the site's latitude " + number_text(c.site.latitude_rad * kDegPerRad, 6) +
             " deg was rejected" + why + ": give --lat or correct the frame's SITELAT";
    case E::kBadLongitude:
      return "the site's longitude " + number_text(c.site.east_longitude_rad * kDegPerRad, 6) +
             " deg was rejected" + why + ": give --lon or correct the frame's SITELONG";
    case E::kBadHeight:
      return "the site's height " + number_text(c.site.height_m, 1) + " m was rejected" + why +
             ": give --height (m above the ellipsoid) or correct the frame's SITEELEV";
    case E::kBadPressure:
      return "--pressure " + number_text(c.weather.pressure_hpa, 1) + " hPa was rejected" + why +
             ": give 0..1200 hPa (0: no refraction)";
    case E::kBadTemperature:
      return "--temperature " + number_text(c.weather.temperature_c, 1) + " C was rejected" + why +
             ": give -90..60 C";
    case E::kBadHumidity:
      return "--humidity " + number_text(c.weather.relative_humidity, 3) + " was rejected" + why +
             ": give 0..1";
    case E::kBadStar:
      return "a catalog star was rejected" + why +
             ": the catalog is damaged; rebuild it (zenith catalog build) and give it with "
             "--catalog";
    case E::kBadDirection:
      return "the prior's boresight was rejected" + why +
             ": check --base-attitude (the base's heading, pitch, roll)";
    case E::kBadPolarMotion:
    case E::kBadWavelength:
    case E::kNotInitialised:
      break;
  }
  return "the astrometry refused the frame" + why + ": an internal error, please report it";
}

std::vector<std::string> time_warnings(const catalog::ObservingConditions& c) {
  const auto time = catalog::time_scales(c);
  if (!time.ok()) return {};
  const catalog::TimeScales& t = *time;
  switch (t.warning) {
    case catalog::TimeWarning::kNone:
      return {};
    case catalog::TimeWarning::kTaiMinusUtcPastTable:
      return {"the frame's date " + iso_day(t.utc_day) +
              " is past the years ERFA's leap-second table is trusted for: TAI - UTC is taken "
              "as the table's last value, " +
              number_text(t.tai_minus_utc_s, 0) +
              " s, and a leap second announced since would be missed; give --tai-utc (IERS "
              "Bulletin C) and --dut1 (Bulletin A)"};
    case catalog::TimeWarning::kOperatorTimeScales:
      return {"the frame's date " + iso_day(t.utc_day) + " is after " +
              iso_day(catalog::kLastDayOfDefaultTimeScales) + ": TAI - UTC " +
              number_text(t.tai_minus_utc_s, 0) + " s and UT1 - UTC " + number_text(t.dut1_s, 4) +
              " s are --tai-utc and --dut1 alone; check them against IERS Bulletins C and A"};
  }
  return {};
}

void print_warnings(const std::vector<std::string>& warnings) {
  std::set<std::string> printed;
  for (const std::string& w : warnings) {
    if (printed.insert(w).second) std::cerr << "zenith: warning: " << w << "\n";
  }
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
