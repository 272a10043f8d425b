// `zenith attitude FRAME... --calib FILE`: the base's attitude from each frame with the stored
// calibration applied (heading, pitch, roll, their 1-sigma, q_base_from_ned, the boresight's
// ICRS place), or with `--optics FILE` alone the nominal calibration of those optics. Consecutive
// frames are tracked; the first is identified around the prior (--base-attitude).
//
// `zenith attitude FRAME... --lost-in-space [--calib FILE] [--patterns FILE]`: each frame
// identified with no prior from the pattern database. The inertial attitude needs no site or
// time: the camera's r_cam_from_icrs (quaternion, boresight RA/Dec and roll) and the base's
// r_base_from_icrs through the calibration, or through the nominal mounting of frames.md
// without --calib (the JSON says which). With the frame's time and a site (options or FITS
// header) the same heading, pitch and roll as above are added.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <memory>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>
#include <vector>

#include "calib/calibration_params.h"
#include "calib/frames.h"
#include "catalog/lost_in_space/pattern_database.h"
#include "firmware/pipeline/frame_pipeline.h"
#include "tools/pattern_builder/pattern_builder.h"
#include "tools/zenith/attitude_frame.h"
#include "tools/zenith/calibration_json.h"
#include "tools/zenith/cli_support.h"
#include "tools/zenith/commands.h"
#include "tools/zenith/mapped_file.h"

namespace zenith::tools {
namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;
constexpr double kRadPerDeg = std::numbers::pi / 180.0;
constexpr double kArcsecPerRad = kDegPerRad * 3600.0;
// Field ratio (database's over the camera's) beyond which the database is the wrong one.
constexpr double kPatternFieldMismatch = 1.5;

struct AttitudeArgs {
  std::vector<std::string> frames;
  ObservingOptions observing;
  std::string calib_file;
  double prior_radius_deg = 3.0;
  bool json = false;
  bool lost_in_space = false;
  std::string patterns_file;
  double deadline_s = 10.0;
  std::string rate;                         // "X,Y,Z" deg/s in base axes
  bool gyro_free = false;                   // no rate: estimate it from each frame's streaks
  double max_boresight_sigma_arcsec = 0.0;  // 0: the pipeline's default
};

// --rate X,Y,Z (deg/s, `base` axes) in rad/s.
Eigen::Vector3d parse_rate(const std::string& text) {
  double v[3] = {};
  char tail = 0;
  if (std::sscanf(text.c_str(), "%lf,%lf,%lf%c", &v[0], &v[1], &v[2], &tail) != 3 ||
      !std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2])) {
    throw CommandError(ExitStatus::kUsage,
                       "--rate " + text +
                           " is not X,Y,Z: give the base's angular rate in deg/s about its x "
                           "(forward), y (starboard) and z (down) axes, e.g. --rate 0.5,-1,0");
  }
  return Eigen::Vector3d(v[0], v[1], v[2]) * kRadPerDeg;
}

// The image motion a frame was measured with (docs/streaks.md).
nlohmann::json motion_json(const firmware::FrameMotion& m) {
  const Eigen::Vector3d w_base =
      calib::r_cam_from_base_nominal().transpose() * m.rate_cam_rad_per_s * kDegPerRad;
  return {{"rate_source", firmware::to_string(m.source)},
          {"streaked", m.streaked},
          {"streak_length_px", m.streak_length_px},
          {"rate_base_deg_per_s", {w_base.x(), w_base.y(), w_base.z()}}};
}

constexpr const char* kNominalMounting = "nominal (frames.md), no calibration applied";

}  // namespace

calib::CalibrationParams load_calibration(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw CommandError(ExitStatus::kUnreadableInput,
                       path +
                           ": cannot open the calibration record — give the file that "
                           "`zenith calibrate -o FILE` wrote");
  }
  const std::vector<char> bytes((std::istreambuf_iterator<char>(in)),
                                std::istreambuf_iterator<char>());
  const auto parsed = calib::CalibrationParams::parse(
      std::as_bytes(std::span<const char>(bytes.data(), bytes.size())));
  if (!parsed.ok()) {
    throw CommandError(ExitStatus::kUnreadableInput,
                       path + " is not a usable calibration record: " +
                           std::string(calib::to_string(parsed.error())) +
                           " — give the file that `zenith calibrate -o FILE` wrote, or "
                           "calibrate again");
  }
  return *parsed;
}

namespace {

// A database's longest pattern edge is about the short side of the field it was built for
// (tools/pattern_builder); far from this camera's, few of its patterns fit the frame.
void warn_if_patterns_for_another_field(const catalog::PatternDatabaseView& patterns,
                                        const calib::CameraOptics& camera) {
  const double short_rad = std::min(camera.field_x_rad(), camera.field_y_rad());
  const double ratio = patterns.info().max_edge_rad / short_rad;
  if (ratio > kPatternFieldMismatch || ratio < 1.0 / kPatternFieldMismatch) {
    print_warnings({"the pattern database was built for a field of about " +
                    std::to_string(patterns.info().max_edge_rad * kDegPerRad) +
                    " deg (short side), this camera's is " +
                    std::to_string(short_rad * kDegPerRad) +
                    " deg: build one for it with `zenith patterns build --optics FILE -o FILE` "
                    "and give it with --patterns"});
  }
}

nlohmann::json quaternion_json(const Eigen::Matrix3d& r) {
  Eigen::Quaterniond q(r);
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  return {q.w(), q.x(), q.y(), q.z()};
}

// Boresight RA/Dec and roll of r_cam_from_icrs = R3(roll) R1(90 deg - dec) R3(90 deg + ra)
// (frame rotations): roll is the angle from east to x_cam, toward north, at the boresight.
nlohmann::json inertial_json(const Eigen::Matrix3d& r_cam_from_icrs,
                             const Eigen::Matrix3d& r_base_from_icrs) {
  const Eigen::Vector3d z = r_cam_from_icrs.row(2).transpose();
  const Eigen::Vector3d x = r_cam_from_icrs.row(0).transpose();
  const double ra = std::atan2(z.y(), z.x());
  const double dec = std::asin(std::clamp(z.z(), -1.0, 1.0));
  const Eigen::Vector3d east(-std::sin(ra), std::cos(ra), 0.0);
  const Eigen::Vector3d north = z.cross(east);
  double ra_deg = ra * kDegPerRad;
  if (ra_deg < 0.0) ra_deg += 360.0;
  return {{"boresight_ra_deg", ra_deg},
          {"boresight_dec_deg", dec * kDegPerRad},
          {"boresight_roll_deg", std::atan2(x.dot(north), x.dot(east)) * kDegPerRad},
          {"q_cam_from_icrs", quaternion_json(r_cam_from_icrs)},
          {"q_base_from_icrs", quaternion_json(r_base_from_icrs)}};
}

bool has_time_and_site(const ObservingOptions& o, const hal::FrameFileInfo& frame) {
  return (o.utc || frame.has_utc) && ((o.lat_deg && o.lon_deg) || frame.has_site);
}

// Why a frame has no attitude: the consistency gate's or the separation tests' own reason when
// they refused.
std::string attitude_error(const firmware::FramePipeline& pipeline, firmware::PipelineError error) {
  std::array<char, 240> reason{};
  if (error == firmware::PipelineError::kFaultDetected ||
      error == firmware::PipelineError::kNoProtectionLevel) {
    pipeline.protection_reason(reason);
    return std::string(reason.data()) +
           (error == firmware::PipelineError::kFaultDetected
                ? " — the frame is refused; the next frames are identified afresh"
                : " — a frame needs at least three stars not on one line");
  }
  if (error == firmware::PipelineError::kTooUncertain) {
    pipeline.consistency_reason(reason);
    return std::string(reason.data()) +
           " — clouds or a sparse field: wait for more sky, or lengthen the exposure";
  }
  if (error == firmware::PipelineError::kStreakSearch) {
    return std::string(firmware::to_string(error)) + ": " +
           firmware::to_string(pipeline.last_streak_error()) +
           " — a shorter exposure, or a --rate closer to the base's";
  }
  if (error != firmware::PipelineError::kInconsistentResiduals) return firmware::to_string(error);
  pipeline.consistency_reason(reason);
  return std::string(reason.data()) +
         " — a wrong identification or a calibration that no longer fits: check the time, site "
         "and weather, or calibrate again";
}

nlohmann::json consistency_json(const firmware::ConsistencyTest& t) {
  return {{"chi2", t.chi2},
          {"dof", t.dof},
          {"threshold", t.threshold},
          {"false_alarm_rate", firmware::kConsistencyFalseAlarmRate},
          {"residual_rms_arcsec", t.residual_rms_rad * kArcsecPerRad},
          {"expected_rms_arcsec", t.expected_rms_rad * kArcsecPerRad}};
}

// The protection levels (protection_level.h): bounds on the heading (about-boresight) and tilt
// errors at 1 - integrity_risk_per_frame, one faulty star included, and the same bounds when no
// star is faulty.
void add_protection_json(const firmware::ProtectionLevels& p, nlohmann::json& r) {
  r["protection_level_arcsec"] = {{"tilt", p.tilt_rad * kArcsecPerRad},
                                  {"heading", p.heading_rad * kArcsecPerRad}};
  r["protection_level_fault_free_arcsec"] = {{"tilt", p.tilt_fault_free_rad * kArcsecPerRad},
                                             {"heading", p.heading_fault_free_rad * kArcsecPerRad}};
  r["integrity_risk_per_frame"] = firmware::kIntegrityRiskPerFrame;
}

void add_attitude_json(const firmware::AttitudeEstimate& a, nlohmann::json& r) {
  r["heading_deg"] = a.attitude.heading_rad * kDegPerRad;
  r["pitch_deg"] = a.attitude.pitch_rad * kDegPerRad;
  r["roll_deg"] = a.attitude.roll_rad * kDegPerRad;
  r["sigma_deg"] = {{"heading", a.sigma_hpr_rad(0) * kDegPerRad},
                    {"pitch", a.sigma_hpr_rad(1) * kDegPerRad},
                    {"roll", a.sigma_hpr_rad(2) * kDegPerRad}};
  const Eigen::Quaterniond& q = a.q_base_from_ned;
  r["q_base_from_ned"] = {q.w(), q.x(), q.y(), q.z()};
  r["stars_matched"] = a.stars;
  r["residual_rms_arcsec"] = a.residual_rms_rad * kArcsecPerRad;
}

// The stars the centroider found (brightest first) in pixel indices (frames.md: pixel (i, j) has
// its centre at column i, row j), with their SNR: where the frame's stars were seen.
nlohmann::json centroids_json(const firmware::CentroidResult& centroids) {
  nlohmann::json list = nlohmann::json::array();
  for (const firmware::Centroid& c : centroids.stars) {
    list.push_back({{"col_px", c.col_px}, {"row_px", c.row_px}, {"snr", c.snr}});
  }
  return list;
}

// The error of a frame without attitude; an astrometry refusal names the input and option.
std::string attitude_failure(const firmware::FramePipeline& pipeline, firmware::PipelineError error,
                             const catalog::ObservingConditions& conditions) {
  return error == firmware::PipelineError::kAstrometry
             ? astrometry_rejection(pipeline.last_astrometry_error(), conditions)
             : attitude_error(pipeline, error);
}

}  // namespace

OpenPatterns::OpenPatterns(const std::string& path, const std::string& catalog_path,
                           const catalog::CatalogView& catalog) {
  const std::filesystem::path catalog_file =
      catalog_path.empty() ? default_catalog_path() : std::filesystem::path(catalog_path);
  const std::filesystem::path p =
      path.empty() ? catalog_file.parent_path() / "patterns.zpat" : std::filesystem::path(path);
  try {
    file_ = std::make_unique<MappedFile>(p);
  } catch (const std::exception& e) {
    throw CommandError(ExitStatus::kUnreadableInput,
                       std::string(e.what()) +
                           " (the lost-in-space pattern database: give --patterns FILE, built "
                           "by `zenith patterns build --optics FILE -o FILE` from this catalog)");
  }
  const auto opened = catalog::PatternDatabaseView::open(file_->bytes());
  if (!opened.ok()) {
    throw CommandError(ExitStatus::kUnreadableInput,
                       p.string() + ": " + std::string(catalog::to_string(opened.error())));
  }
  view_ = *opened;
  if (!firmware::FramePipeline::patterns_match_catalog(view_, catalog)) {
    throw CommandError(ExitStatus::kUnreadableInput,
                       p.string() + ": built from another catalog than " + catalog_file.string() +
                           "; rebuild it with zenith_pattern_builder --catalog");
  }
}

firmware::PipelineConfig prior_pipeline_config(const calib::CalibrationParams& params,
                                               double prior_radius_deg) {
  firmware::PipelineConfig config;
  config.optics = params.optics;
  config.prior_radius_rad = prior_radius_deg * kRadPerDeg;
  return config;
}

namespace {

// Stars this close together (rad) do not measure the focal length: their separation is a few
// pixels, its noise a large fraction of it.
constexpr double kMinFocalPairRad = 0.5 * kRadPerDeg;

// The focal length of the identified stars over that of `params` (above 1: the image is larger):
// the median, over pairs of stars at least kMinFocalPairRad apart, of their measured separation
// through `params` over their observed one. A median, so that a wrong match moves it little; 1
// when no pair is that far apart.
double measured_focal_scale(const firmware::FrameStars& stars,
                            const calib::CalibrationParams& params) {
  std::vector<double> ratios;
  for (std::size_t i = 0; i < stars.stars.size(); ++i) {
    const Eigen::Vector3d a = params.base_from_measured(stars.stars[i].measured_px);
    for (std::size_t j = i + 1; j < stars.stars.size(); ++j) {
      const double observed =
          std::acos(std::clamp(stars.stars[i].dir_ned.dot(stars.stars[j].dir_ned), -1.0, 1.0));
      if (observed < kMinFocalPairRad) continue;
      const Eigen::Vector3d b = params.base_from_measured(stars.stars[j].measured_px);
      ratios.push_back(std::acos(std::clamp(a.dot(b), -1.0, 1.0)) / observed);
    }
  }
  if (ratios.empty()) return 1.0;
  const auto middle = ratios.begin() + static_cast<std::ptrdiff_t>(ratios.size() / 2);
  std::nth_element(ratios.begin(), middle, ratios.end());
  return *middle;
}

}  // namespace

nlohmann::json prior_frame_attitude(firmware::FramePipeline& pipeline, const hal::FrameView& frame,
                                    const firmware::FrameContext& context,
                                    const calib::CalibrationParams& params,
                                    firmware::FrameStars& stars, bool fit_focal_length) {
  nlohmann::json r;
  const auto processed = pipeline.process(frame, context, stars);
  calib::CalibrationParams used = params;
  if (processed.ok() && fit_focal_length) {
    const double scale = measured_focal_scale(stars, params);
    used.optics.focal_length_mm *= scale;
    r["focal_scale"] = scale;
  }
  const auto estimate =
      processed.ok()
          ? pipeline.attitude(stars, used)
          : Result<firmware::AttitudeEstimate, firmware::PipelineError>(processed.error());
  if (!estimate.ok()) {
    r["valid"] = false;
    r["error"] = attitude_failure(pipeline, estimate.error(), context.conditions);
    r["stars_detected"] = stars.detected;
    if (processed.ok()) r["identification"] = firmware::to_string(stars.identified_by);
    return r;
  }
  const firmware::AttitudeEstimate& a = *estimate;
  r["valid"] = true;
  add_attitude_json(a, r);
  r["consistency"] = consistency_json(pipeline.last_consistency());
  add_protection_json(pipeline.last_protection(), r);
  r["stars_excluded"] = stars_excluded_json(stars.excluded, a.rejected_stars);
  r["identification"] = firmware::to_string(stars.identified_by);
  return r;
}

namespace {

struct HostDeadline {
  std::chrono::steady_clock::time_point at;
  static bool expired(const void* self) {
    return std::chrono::steady_clock::now() >= static_cast<const HostDeadline*>(self)->at;
  }
};

// One frame lost in space: the inertial attitude, and heading/pitch/roll when the time and
// the site are known. False when no valid attitude (r says why).
bool lost_in_space_frame(const AttitudeArgs& args, const LoadedFrame& frame,
                         const calib::CalibrationParams& params, firmware::FramePipeline& pipeline,
                         firmware::FrameStars& stars, nlohmann::json& r) {
  r["identification"] = to_string(firmware::IdentifiedBy::kLostInSpace);
  r["mounting"] = args.calib_file.empty() ? kNominalMounting : "calibration " + args.calib_file;
  HostDeadline deadline{std::chrono::steady_clock::now() +
                        std::chrono::microseconds(std::llround(args.deadline_s * 1e6))};
  std::size_t detected = 0;
  const auto start = std::chrono::steady_clock::now();
  const auto solved =
      pipeline.solve_lost_in_space(frame.view(), {&HostDeadline::expired, &deadline}, detected);
  // Detection and identification, the work of the device per frame (no file reading).
  r["time_ms"] =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  r["stars_detected"] = detected;
  r["centroids"] = centroids_json(pipeline.centroids());
  if (!solved.ok()) {
    r["valid"] = false;
    r["error"] =
        solved.error() == firmware::PipelineError::kIdentification
            ? "not identified lost in space: " +
                  std::string(catalog::to_string(pipeline.last_lost_in_space_error())) +
                  "; a frame needs about 8 stars to V 10 (check for clouds, exposure and focus)"
            : std::string(firmware::to_string(solved.error()));
    return false;
  }
  // Without a calibration the nominal mounting, at the focal length identification measured (an
  // optics file may be a few per cent off, which would otherwise fail the consistency gate).
  calib::CalibrationParams used = params;
  if (args.calib_file.empty()) {
    used.optics.focal_length_mm *= pipeline.lost_in_space_result().focal_scale;
  }
  const auto r_base_from_icrs = pipeline.lost_in_space_r_base_from_icrs(used);
  if (!r_base_from_icrs.ok()) {
    r["valid"] = false;
    r["error"] = attitude_error(pipeline, r_base_from_icrs.error());
    return false;
  }
  r["consistency"] = consistency_json(pipeline.last_consistency());
  add_protection_json(pipeline.last_protection(), r);
  const catalog::LostInSpaceResult& result = pipeline.lost_in_space_result();
  r["valid"] = true;
  r["inertial"] = inertial_json(result.r_cam_from_icrs, *r_base_from_icrs);
  r["stars_matched"] = result.matches.size();
  r["focal_scale"] = result.focal_scale;
  r["residual_rms_arcsec"] = result.residual_rms_arcsec;
  r["log10_false_match_probability"] = result.log10_false_match_probability;
  if (!has_time_and_site(args.observing, frame.info)) {
    r["local_attitude"] = "not computed: needs the frame's time and a site (--utc, --lat, --lon)";
    return true;
  }
  const catalog::ObservingConditions conditions = conditions_for(args.observing, &frame.info);
  r["utc"] = iso_from_utc(conditions.utc);
  r["warnings"] = time_warnings(conditions);
  const auto observed = pipeline.lost_in_space_stars(conditions, stars);
  const auto estimate =
      observed.ok() ? pipeline.attitude(stars, used)
                    : Result<firmware::AttitudeEstimate, firmware::PipelineError>(observed.error());
  if (!estimate.ok()) {
    r["valid"] = false;
    r["error"] = attitude_failure(pipeline, estimate.error(), conditions);
    return false;
  }
  add_attitude_json(*estimate, r);
  r["consistency"] = consistency_json(pipeline.last_consistency());
  add_protection_json(pipeline.last_protection(), r);
  r["stars_excluded"] = stars_excluded_json(stars.excluded, estimate->rejected_stars);
  return true;
}

// "  PL tilt 4.1" heading 38.2"": the protection levels of a valid attitude.
void print_protection(const nlohmann::json& r) {
  const nlohmann::json& pl = r["protection_level_arcsec"];
  std::printf("  PL tilt %.1f\" heading %.1f\"", pl["tilt"].get<double>(),
              pl["heading"].get<double>());
}

void print_lost_in_space(const nlohmann::json& r) {
  if (!r["valid"]) {
    std::printf("%s  no attitude: %s\n", r["frame"].get<std::string>().c_str(),
                r["error"].get<std::string>().c_str());
    return;
  }
  const nlohmann::json& i = r["inertial"];
  std::printf("%s  RA %.5f  Dec %.5f  roll %.5f deg  (%zu stars, lost in space)",
              r["frame"].get<std::string>().c_str(), i["boresight_ra_deg"].get<double>(),
              i["boresight_dec_deg"].get<double>(), i["boresight_roll_deg"].get<double>(),
              r["stars_matched"].get<std::size_t>());
  if (r.contains("heading_deg")) {
    std::printf("  heading %.5f  pitch %.5f  roll %.5f deg", r["heading_deg"].get<double>(),
                r["pitch_deg"].get<double>(), r["roll_deg"].get<double>());
  }
  print_protection(r);
  std::printf("%s\n", r["mounting"] == kNominalMounting ? "  [nominal mounting]" : "");
}

// Runs `frames(results)`, which appends one JSON object per frame and returns whether all are
// valid, and prints the JSON (also of a CommandError); kNoSolution with `no_solution` when a
// frame has no valid attitude.
template <typename Frames>
void run_and_report(const AttitudeArgs& args, Frames frames, const char* no_solution) {
  nlohmann::json results = nlohmann::json::array();
  bool all_valid = true;
  try {
    all_valid = frames(results);
  } catch (const CommandError& e) {
    if (args.json)
      std::cout << nlohmann::json{{"valid", false}, {"error", e.what()}}.dump(2) << "\n";
    throw;
  }
  if (args.json) std::cout << (results.size() == 1 ? results[0] : results).dump(2) << "\n";
  if (!all_valid) throw CommandError(ExitStatus::kNoSolution, no_solution);
}

bool lost_in_space_frames(const AttitudeArgs& args, nlohmann::json& results) {
  bool all_valid = true;
  calib::CalibrationParams params;
  const calib::CameraOptics camera = load_camera_optics(args.observing.optics_file);
  if (!args.calib_file.empty()) {
    params = load_calibration(args.calib_file);
  } else {
    params.optics = camera.optics;
  }
  OpenCatalog catalog(args.observing.catalog_file);
  const OpenPatterns patterns(args.patterns_file, args.observing.catalog_file, catalog.view());
  warn_if_patterns_for_another_field(patterns.view(), camera);
  firmware::PipelineConfig config;
  config.optics = params.optics;
  config.lost_in_space.focal_tolerance = camera.focal_length_tolerance;
  config.identifier.focal_tolerance =
      std::max(config.identifier.focal_tolerance, camera.focal_length_tolerance);
  auto pipeline =
      std::make_unique<firmware::FramePipeline>(catalog.view(), config, &patterns.view());
  if (!args.calib_file.empty()) pipeline->set_identification_calibration(&params);
  auto stars = std::make_unique<firmware::FrameStars>();
  const FrameLoader loader(args.observing.dark_file, camera.sensor);
  for (const std::string& path : args.frames) {
    const LoadedFrame frame = loader.load(path);
    nlohmann::json r = {{"frame", path}, {"warnings", nlohmann::json::array()}};
    if (!lost_in_space_frame(args, frame, params, *pipeline, *stars, r)) {
      all_valid = false;
    }
    print_warnings(r["warnings"].get<std::vector<std::string>>());
    if (!args.json) print_lost_in_space(r);
    results.push_back(r);
  }
  return all_valid;
}

// The calibration of the prior path: the record of --calib, else the nominal calibration of the
// optics (no distortion, base = camera in the nominal mounting of frames.md: stars_used 0, which
// the pipeline weighs and gates as uncalibrated).
calib::CalibrationParams prior_calibration(const AttitudeArgs& args,
                                           const calib::CameraOptics& camera) {
  if (!args.calib_file.empty()) return load_calibration(args.calib_file);
  calib::CalibrationParams nominal;
  nominal.optics = camera.optics;
  return nominal;
}

// The boresight of a valid prior-path attitude as an ICRS place (the astrometry's inverse at
// the frame's time and site), for comparing with other solvers' sky coordinates.
void add_prior_inertial_json(const calib::CalibrationParams& params,
                             const catalog::ObservingConditions& conditions, nlohmann::json& r) {
  const nlohmann::json& q = r["q_base_from_ned"];
  const Eigen::Quaterniond q_base_from_ned(q[0].get<double>(), q[1].get<double>(),
                                           q[2].get<double>(), q[3].get<double>());
  const Eigen::Vector3d boresight_ned =
      q_base_from_ned.toRotationMatrix().transpose() *
      params.base_from_measured(Eigen::Vector2d::Zero()).normalized();
  catalog::ObservedPlaceContext context;
  if (!context.init(conditions).ok()) return;
  const auto place = context.icrs_from_ned(boresight_ned);
  if (!place.ok()) return;
  r["inertial"] = {{"boresight_ra_deg", place->ra_rad * kDegPerRad},
                   {"boresight_dec_deg", place->dec_rad * kDegPerRad}};
}

bool prior_frames(const AttitudeArgs& args, nlohmann::json& results) {
  bool all_valid = true;
  const calib::CameraOptics camera = load_camera_optics(args.observing.optics_file);
  const calib::CalibrationParams params = prior_calibration(args, camera);
  const bool calibrated = !args.calib_file.empty();
  OpenCatalog catalog(args.observing.catalog_file);
  firmware::PipelineConfig config = prior_pipeline_config(params, args.prior_radius_deg);
  if (!calibrated) {
    // The optics' own focal-length range and catalog depth (the limit `zenith patterns build`
    // derives from the field), not the seed sensor's.
    config.identifier.focal_tolerance =
        std::max(config.identifier.focal_tolerance, camera.focal_length_tolerance);
    if (!args.observing.optics_file.empty()) {
      config.candidate_mag_limit = pattern_options_for(camera, catalog.view()).mag_limit;
    }
  }
  // Streaked frames: a given rate, else the streaks' own (gyro-free).
  std::optional<Eigen::Vector3d> rate;
  if (!args.rate.empty()) rate = parse_rate(args.rate);
  config.estimate_streak_rate = !rate && args.gyro_free;
  if (args.max_boresight_sigma_arcsec > 0.0) {
    config.max_about_boresight_sigma_rad = args.max_boresight_sigma_arcsec / kArcsecPerRad;
  }
  // Lost in space checks cold starts when a pattern database is at hand (--patterns, or beside
  // the catalog); without one the prior's own false-match bound stands alone.
  std::optional<OpenPatterns> patterns;
  try {
    patterns.emplace(args.patterns_file, args.observing.catalog_file, catalog.view());
  } catch (const CommandError&) {
    if (!args.patterns_file.empty()) throw;
  }
  if (patterns) warn_if_patterns_for_another_field(patterns->view(), camera);
  auto pipeline = std::make_unique<firmware::FramePipeline>(catalog.view(), config,
                                                            patterns ? &patterns->view() : nullptr);
  if (calibrated) pipeline->set_identification_calibration(&params);
  auto stars = std::make_unique<firmware::FrameStars>();
  const Eigen::Matrix3d prior =
      calib::r_base_from_ned(parse_base_attitude(args.observing.base_attitude));
  const FrameLoader loader(args.observing.dark_file, camera.sensor);
  for (const std::string& path : args.frames) {
    const LoadedFrame frame = loader.load(path);
    firmware::FrameContext context;
    context.conditions = conditions_for(args.observing, &frame.info);
    context.r_base_from_ned = prior;
    context.rate_base_rad_per_s = rate;
    nlohmann::json r = {{"frame", path},
                        {"utc", iso_from_utc(context.conditions.utc)},
                        {"warnings", time_warnings(context.conditions)}};
    r.update(prior_frame_attitude(*pipeline, frame.view(), context, params, *stars, !calibrated));
    r["centroids"] = centroids_json(pipeline->centroids());
    r["mounting"] = calibrated ? "calibration " + args.calib_file : kNominalMounting;
    if (r["valid"]) add_prior_inertial_json(params, context.conditions, r);
    r["motion"] = motion_json(stars->motion);
    if (!r["valid"]) all_valid = false;
    print_warnings(r["warnings"].get<std::vector<std::string>>());
    if (!args.json) {
      if (r["valid"]) {
        std::printf("%s  heading %.5f  pitch %.5f  roll %.5f deg  (%zu stars)",
                    r["utc"].get<std::string>().c_str(), r["heading_deg"].get<double>(),
                    r["pitch_deg"].get<double>(), r["roll_deg"].get<double>(),
                    r["stars_matched"].get<std::size_t>());
        print_protection(r);
        std::printf("%s\n", r["mounting"] == kNominalMounting ? "  [nominal mounting]" : "");
      } else {
        std::printf("%s  no attitude: %s\n", r["utc"].get<std::string>().c_str(),
                    r["error"].get<std::string>().c_str());
      }
    }
    results.push_back(r);
  }
  return all_valid;
}

void run_attitude(const AttitudeArgs& args) {
  if (args.lost_in_space) {
    run_and_report(
        args, [&](nlohmann::json& results) { return lost_in_space_frames(args, results); },
        "no valid attitude for some frames: see their \"error\"; a refused frame has too few "
        "or unidentifiable stars (clouds, exposure, focus)");
    return;
  }
  if (args.calib_file.empty() && args.observing.optics_file.empty()) {
    throw CommandError(ExitStatus::kUsage,
                       "give --calib FILE (a calibration record), or --optics FILE for the "
                       "nominal calibration of those optics, or --lost-in-space (no prior)");
  }
  run_and_report(
      args, [&](nlohmann::json& results) { return prior_frames(args, results); },
      "no valid attitude for some frames: see their \"error\"; check the sky (clouds, "
      "exposure, focus), the time and site, and --base-attitude / --prior-radius");
}

}  // namespace

void register_attitude_command(CLI::App& app) {
  auto args = std::make_shared<AttitudeArgs>();
  CLI::App* cmd = app.add_subcommand("attitude", "Attitude of the base from calibrated frames");
  cmd->footer(
      "Example: zenith attitude tilted*.fits --calib zenith.zcal --base-attitude 37,2,-1.5");
  cmd->add_option("frames", args->frames, "FITS, PGM, PNG or TIFF frames")->required();
  cmd->add_option("--calib", args->calib_file,
                  "Calibration record (zenith calibrate -o). Without it, --optics alone gives "
                  "the nominal calibration of those optics (no distortion, base = camera in "
                  "the nominal mounting of frames.md); one of the two unless --lost-in-space");
  add_observing_options(*cmd, args->observing);
  add_dark_option(*cmd, args->observing);
  cmd->add_option("--prior-radius", args->prior_radius_deg,
                  "How far the boresight may be from the prior's base normal, degrees");
  cmd->add_flag("--json", args->json,
                "Print the result as JSON (with each frame's centroids: column, row, SNR)");
  cmd->add_flag("--lost-in-space", args->lost_in_space,
                "Identify each frame with no attitude prior (pattern database); the inertial "
                "attitude needs no site or time, heading/pitch/roll need both");
  cmd->add_option("--patterns", args->patterns_file,
                  "Lost-in-space pattern database (default: patterns.zpat beside the catalog); "
                  "also checks the identification of a cold start around the prior");
  cmd->add_option("--rate", args->rate,
                  "Angular rate of the base during the exposures, X,Y,Z deg/s in base axes "
                  "(frames.md): streaked frames are searched for streaks");
  cmd->add_flag("--gyro-free", args->gyro_free,
                "Without --rate: estimate each frame's rate from its own streaks "
                "(docs/streaks.md)");
  cmd->add_option("--max-boresight-sigma", args->max_boresight_sigma_arcsec,
                  "Refuse calibrated attitudes whose 1-sigma about the boresight is above this, "
                  "arcsec (default 20; the tilt's limit stays 20); e.g. 60 for streaked frames "
                  "at sea")
      ->check(CLI::Range(1.0, 3600.0));
  cmd->add_option("--deadline", args->deadline_s,
                  "Lost in space: time limit of one frame's solve, seconds")
      ->check(CLI::PositiveNumber);
  cmd->callback([args] { run_attitude(*args); });
}

}  // namespace zenith::tools
