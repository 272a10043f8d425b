// `zenith attitude FRAME... --calib FILE`: the base's attitude from each frame with the stored
// calibration applied (heading, pitch, roll, their 1-sigma, q_base_from_ned). Consecutive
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

#include "calib/calibration_params.h"
#include "catalog/lost_in_space/pattern_database.h"
#include "firmware/pipeline/frame_pipeline.h"
#include "tools/zenith/calibration_json.h"
#include "tools/zenith/cli_support.h"
#include "tools/zenith/commands.h"
#include "tools/zenith/mapped_file.h"

namespace zenith::tools {
namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;
constexpr double kRadPerDeg = std::numbers::pi / 180.0;
constexpr double kArcsecPerRad = kDegPerRad * 3600.0;

struct AttitudeArgs {
  std::vector<std::string> frames;
  ObservingOptions observing;
  std::string calib_file;
  double prior_radius_deg = 3.0;
  bool json = false;
  bool lost_in_space = false;
  std::string patterns_file;
  double deadline_s = 10.0;
};

constexpr const char* kNominalMounting = "nominal (frames.md), no calibration applied";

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

// The pattern database of --patterns, or patterns.zpat beside the catalog in use.
class OpenPatterns {
 public:
  OpenPatterns(const std::string& path, const std::string& catalog_path,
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
                             "by zenith_pattern_builder from this catalog)");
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
  const catalog::PatternDatabaseView& view() const { return view_; }

 private:
  std::unique_ptr<MappedFile> file_;
  catalog::PatternDatabaseView view_;
};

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

// Why a frame has no attitude: the consistency gate's own reason when it refused.
std::string attitude_error(const firmware::FramePipeline& pipeline, firmware::PipelineError error) {
  if (error != firmware::PipelineError::kInconsistentResiduals) return firmware::to_string(error);
  std::array<char, 160> reason{};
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

// The error of a frame without attitude; an astrometry refusal names the input and option.
std::string attitude_failure(const firmware::FramePipeline& pipeline, firmware::PipelineError error,
                             const catalog::ObservingConditions& conditions) {
  return error == firmware::PipelineError::kAstrometry
             ? astrometry_rejection(pipeline.last_astrometry_error(), conditions)
             : attitude_error(pipeline, error);
}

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
  const auto solved =
      pipeline.solve_lost_in_space(frame.view(), {&HostDeadline::expired, &deadline}, detected);
  r["stars_detected"] = detected;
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
  const auto r_base_from_icrs = pipeline.lost_in_space_r_base_from_icrs(params);
  if (!r_base_from_icrs.ok()) {
    r["valid"] = false;
    r["error"] = attitude_error(pipeline, r_base_from_icrs.error());
    return false;
  }
  r["consistency"] = consistency_json(pipeline.last_consistency());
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
      observed.ok() ? pipeline.attitude(stars, params)
                    : Result<firmware::AttitudeEstimate, firmware::PipelineError>(observed.error());
  if (!estimate.ok()) {
    r["valid"] = false;
    r["error"] = attitude_failure(pipeline, estimate.error(), conditions);
    return false;
  }
  add_attitude_json(*estimate, r);
  r["consistency"] = consistency_json(pipeline.last_consistency());
  r["stars_excluded"] = stars_excluded_json(stars.excluded, estimate->rejected_stars);
  return true;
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
  if (!args.calib_file.empty()) {
    params = load_calibration(args.calib_file);
  } else {
    params.optics = load_optics(args.observing.optics_file);
  }
  OpenCatalog catalog(args.observing.catalog_file);
  const OpenPatterns patterns(args.patterns_file, args.observing.catalog_file, catalog.view());
  firmware::PipelineConfig config;
  config.optics = params.optics;
  auto pipeline =
      std::make_unique<firmware::FramePipeline>(catalog.view(), config, &patterns.view());
  if (!args.calib_file.empty()) pipeline->set_identification_calibration(&params);
  auto stars = std::make_unique<firmware::FrameStars>();
  for (const std::string& path : args.frames) {
    const LoadedFrame frame = load_frame(path);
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

bool prior_frames(const AttitudeArgs& args, nlohmann::json& results) {
  bool all_valid = true;
  const calib::CalibrationParams params = load_calibration(args.calib_file);
  OpenCatalog catalog(args.observing.catalog_file);
  firmware::PipelineConfig config;
  config.optics = params.optics;
  config.prior_radius_rad = args.prior_radius_deg * kRadPerDeg;
  // Lost in space checks cold starts when a pattern database is at hand (--patterns, or beside
  // the catalog); without one the prior's own false-match bound stands alone.
  std::optional<OpenPatterns> patterns;
  try {
    patterns.emplace(args.patterns_file, args.observing.catalog_file, catalog.view());
  } catch (const CommandError&) {
    if (!args.patterns_file.empty()) throw;
  }
  auto pipeline = std::make_unique<firmware::FramePipeline>(catalog.view(), config,
                                                            patterns ? &patterns->view() : nullptr);
  pipeline->set_identification_calibration(&params);
  auto stars = std::make_unique<firmware::FrameStars>();
  const Eigen::Matrix3d prior =
      calib::r_base_from_ned(parse_base_attitude(args.observing.base_attitude));
  for (const std::string& path : args.frames) {
    const LoadedFrame frame = load_frame(path);
    firmware::FrameContext context;
    context.conditions = conditions_for(args.observing, &frame.info);
    context.r_base_from_ned = prior;
    nlohmann::json r = {{"frame", path},
                        {"utc", iso_from_utc(context.conditions.utc)},
                        {"warnings", time_warnings(context.conditions)}};
    const auto processed = pipeline->process(frame.view(), context, *stars);
    const auto estimate =
        processed.ok()
            ? pipeline->attitude(*stars, params)
            : Result<firmware::AttitudeEstimate, firmware::PipelineError>(processed.error());
    if (!estimate.ok()) {
      all_valid = false;
      r["valid"] = false;
      r["error"] = attitude_failure(*pipeline, estimate.error(), context.conditions);
      r["stars_detected"] = stars->detected;
      if (processed.ok()) r["identification"] = firmware::to_string(stars->identified_by);
    } else {
      const firmware::AttitudeEstimate& a = *estimate;
      r["valid"] = true;
      add_attitude_json(a, r);
      r["consistency"] = consistency_json(pipeline->last_consistency());
      r["stars_excluded"] = stars_excluded_json(stars->excluded, a.rejected_stars);
      r["identification"] = firmware::to_string(stars->identified_by);
    }
    print_warnings(r["warnings"].get<std::vector<std::string>>());
    if (!args.json) {
      if (r["valid"]) {
        std::printf("%s  heading %.5f  pitch %.5f  roll %.5f deg  (%zu stars)\n",
                    r["utc"].get<std::string>().c_str(), r["heading_deg"].get<double>(),
                    r["pitch_deg"].get<double>(), r["roll_deg"].get<double>(),
                    r["stars_matched"].get<std::size_t>());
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
  if (args.calib_file.empty()) {
    throw CommandError(ExitStatus::kUsage,
                       "--calib FILE is required (or --lost-in-space, which works without)");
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
  cmd->add_option("frames", args->frames, "FITS or PGM frames")->required();
  cmd->add_option("--calib", args->calib_file,
                  "Calibration record (zenith calibrate -o); required unless --lost-in-space");
  add_observing_options(*cmd, args->observing);
  cmd->add_option("--prior-radius", args->prior_radius_deg,
                  "How far the boresight may be from the prior's base normal, degrees");
  cmd->add_flag("--json", args->json, "Print the result as JSON");
  cmd->add_flag("--lost-in-space", args->lost_in_space,
                "Identify each frame with no attitude prior (pattern database); the inertial "
                "attitude needs no site or time, heading/pitch/roll need both");
  cmd->add_option("--patterns", args->patterns_file,
                  "Lost-in-space pattern database (default: patterns.zpat beside the catalog); "
                  "also checks the identification of a cold start around the prior");
  cmd->add_option("--deadline", args->deadline_s,
                  "Lost in space: time limit of one frame's solve, seconds")
      ->check(CLI::PositiveNumber);
  cmd->callback([args] { run_attitude(*args); });
}

}  // namespace zenith::tools
