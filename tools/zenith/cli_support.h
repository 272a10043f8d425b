// What the calibrate, attitude and simulate commands of the `zenith` CLI share: exit statuses,
// the observing options (time, site, Earth orientation, weather, base attitude, optics,
// catalog) and frame files loaded into memory. Host code: failures throw CommandError.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "calib/frames.h"
#include "calib/optics.h"
#include "calib/optics_file.h"
#include "catalog/astrometry.h"
#include "catalog/catalog.h"
#include "hal/frame_file/frame_file.h"
#include "hal/frame_file/image_frame_file.h"
#include "tools/catalog_builder/designations.h"
#include "tools/zenith/mapped_file.h"

namespace zenith::tools {

// Exit statuses of the CLI contract: 0 a valid result, 2 a usage error, 3 unreadable input,
// 4 no valid solution.
enum class ExitStatus : int { kOk = 0, kUsage = 2, kUnreadableInput = 3, kNoSolution = 4 };

class CommandError : public std::runtime_error {
 public:
  CommandError(ExitStatus status, const std::string& message)
      : std::runtime_error(message), status_(status) {}
  ExitStatus status() const { return status_; }

 private:
  ExitStatus status_;
};

// --tai-utc and --dut1: empty when not given (the astrometry's defaults).
struct TimeScaleOptions {
  std::optional<double> tai_minus_utc_s;
  std::optional<double> dut1_s;
};

// Adds --tai-utc and --dut1 to `command`; the help says where an operator reads them.
void add_time_scale_options(CLI::App& command, TimeScaleOptions& options);

struct ObservingOptions {
  std::optional<std::string> utc;  // ISO 8601; else the frame's own time
  std::optional<double> lat_deg, lon_deg;
  std::optional<double> height_m;
  TimeScaleOptions time;
  double pressure_hpa = 0.0;
  double temperature_c = 15.0;
  double humidity = 0.0;
  std::string base_attitude = "0,0,0";  // heading,pitch,roll in degrees
  std::string optics_file;
  std::string catalog_file;
  std::string dark_file;  // --dark (add_dark_option): subtracted from every frame
};

// Adds --utc, --lat, --lon, --height, --tai-utc, --dut1, --pressure, --temperature,
// --humidity, --base-attitude, --optics, --catalog to `command`.
void add_observing_options(CLI::App& command, ObservingOptions& options);

// Heading, pitch, roll from "H,P,R" in degrees.
calib::BaseAttitude parse_base_attitude(const std::string& text);

// The camera of an optics file (calib/optics_file.h: `key = value` lines), or of the older JSON
// form ({"focal_length_mm", "pixel_pitch_x_mm", "pixel_pitch_y_mm", "width_px", "height_px"};
// missing keys keep the seed's sensor, focal length known to 1 %), or the seed's sensor when
// `path` is empty.
calib::CameraOptics load_camera_optics(const std::string& path);

// A frame file in memory.
struct LoadedFrame {
  std::string path;
  std::vector<std::byte> pixels;
  hal::FrameFileInfo info;
  hal::FrameView view() const;
};
LoadedFrame load_frame(const std::string& path);

// Adds --dark FILE to `command` (calibrate, attitude): a dark frame subtracted from every frame.
void add_dark_option(CLI::App& command, ObservingOptions& options);

// Loads frames and subtracts the dark frame of --dark from each (firmware/image/dark_frame.h:
// frame - dark + the dark's median, so that the background keeps its level). A dark of another
// size, pixel format or bit depth than a frame is refused (unreadable input) naming both. When
// the optics say the sensor is a Bayer mosaic, each (dark-corrected) raw frame has its colour
// channels equalised at full resolution (firmware/image/bayer_luminance.h); an RGB file, which
// the camera's software has already demosaicked, is then refused.
class FrameLoader {
 public:
  // No dark when `dark_path` is empty.
  explicit FrameLoader(const std::string& dark_path,
                       calib::SensorLayout sensor = calib::SensorLayout::kMono);
  LoadedFrame load(const std::string& path) const;

 private:
  void subtract_dark(LoadedFrame& frame) const;

  std::optional<LoadedFrame> dark_;
  std::uint32_t pedestal_adu_ = 0;
  calib::SensorLayout sensor_ = calib::SensorLayout::kMono;
};

// The observing conditions of a frame: the options where given, else the frame's header
// (FITS DATE-AVG / DATE-OBS + EXPTIME/2, SITELAT/SITELONG/SITEELEV). Usage error when
// neither gives the time or the site, or when the astrometry refuses them
// (astrometry_rejection).
catalog::ObservingConditions conditions_for(const ObservingOptions& options,
                                            const hal::FrameFileInfo* frame);

// Usage error (astrometry_rejection) unless the astrometry accepts `conditions`.
void check_conditions(const catalog::ObservingConditions& conditions);

// What the user reads when the astrometry refuses `conditions` with `error`: which input (with
// its value) and what to change (the option, or the frame's FITS keyword).
std::string astrometry_rejection(catalog::AstrometryError error,
                                 const catalog::ObservingConditions& conditions);

// The time warning of `conditions` (catalog::TimeWarning) as a sentence saying what was
// assumed and which options settle it; none when the time scales are known.
std::vector<std::string> time_warnings(const catalog::ObservingConditions& conditions);

// Prints each warning once to stderr ("zenith: warning: ...").
void print_warnings(const std::vector<std::string>& warnings);

// "YYYY-MM-DD".
std::string iso_day(const catalog::CalendarDay& day);

// The catalog of --catalog or the default one, mapped and validated.
class OpenCatalog {
 public:
  explicit OpenCatalog(const std::string& path);
  const catalog::CatalogView& view() const { return view_; }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  std::unique_ptr<MappedFile> file_;
  catalog::CatalogView view_;
};

// The designation file beside `catalog` (tools/catalog_builder/designations.h). When it is
// missing or belongs to another catalog build, a warning on stderr says so and the table is
// empty: stars are then named from the catalog alone (HIP number or J2000 place, no names).
StarDesignations load_designations(const OpenCatalog& catalog);

// {"designation": "HIP 7572", "name": "Mirach" or null} of a catalog star.
nlohmann::json designation_json(const catalog::CatalogStar& star,
                                const StarDesignations& designations);

// ISO 8601 text of a UTC instant.
std::string iso_from_utc(const catalog::UtcInstant& utc);

}  // namespace zenith::tools
