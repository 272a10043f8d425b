// `zenith attitude FRAME... --calib FILE`: the base's attitude from each frame with the stored
// calibration applied (heading, pitch, roll, their 1-sigma, q_base_from_ned). Consecutive
// frames are tracked; the first is identified around the prior (--base-attitude).
#include <fstream>
#include <iostream>
#include <iterator>
#include <memory>
#include <nlohmann/json.hpp>
#include <numbers>

#include "calib/calibration_params.h"
#include "firmware/pipeline/frame_pipeline.h"
#include "tools/zenith/cli_support.h"
#include "tools/zenith/commands.h"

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
};

calib::CalibrationParams load_calibration(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CommandError(ExitStatus::kUnreadableInput, path + ": cannot open");
  const std::vector<char> bytes((std::istreambuf_iterator<char>(in)),
                                std::istreambuf_iterator<char>());
  const auto parsed = calib::CalibrationParams::parse(
      std::as_bytes(std::span<const char>(bytes.data(), bytes.size())));
  if (!parsed.ok()) {
    throw CommandError(ExitStatus::kUnreadableInput,
                       path + ": " + std::string(calib::to_string(parsed.error())));
  }
  return *parsed;
}

void run_attitude(const AttitudeArgs& args) {
  nlohmann::json results = nlohmann::json::array();
  bool all_valid = true;
  try {
    const calib::CalibrationParams params = load_calibration(args.calib_file);
    OpenCatalog catalog(args.observing.catalog_file);
    firmware::PipelineConfig config;
    config.optics = params.optics;
    config.prior_radius_rad = args.prior_radius_deg * kRadPerDeg;
    auto pipeline = std::make_unique<firmware::FramePipeline>(catalog.view(), config);
    auto stars = std::make_unique<firmware::FrameStars>();
    const Eigen::Matrix3d prior =
        calib::r_base_from_ned(parse_base_attitude(args.observing.base_attitude));
    for (const std::string& path : args.frames) {
      const LoadedFrame frame = load_frame(path);
      firmware::FrameContext context;
      context.conditions = conditions_for(args.observing, &frame.info);
      context.r_base_from_ned = prior;
      nlohmann::json r = {{"frame", path}, {"utc", iso_from_utc(context.conditions.utc)}};
      const auto processed = pipeline->process(frame.view(), context, *stars);
      const auto estimate =
          processed.ok()
              ? pipeline->attitude(*stars, params)
              : Result<firmware::AttitudeEstimate, firmware::PipelineError>(processed.error());
      if (!estimate.ok()) {
        all_valid = false;
        r["valid"] = false;
        r["error"] = firmware::to_string(estimate.error());
        r["stars_detected"] = stars->detected;
      } else {
        const firmware::AttitudeEstimate& a = *estimate;
        r["valid"] = true;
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
        r["identification"] =
            stars->mode == catalog::IdentificationMode::kTracking ? "tracking" : "prior";
      }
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
  } catch (const CommandError& e) {
    if (args.json)
      std::cout << nlohmann::json{{"valid", false}, {"error", e.what()}}.dump(2) << "\n";
    throw;
  }
  if (args.json) std::cout << (results.size() == 1 ? results[0] : results).dump(2) << "\n";
  if (!all_valid) throw CommandError(ExitStatus::kNoSolution, "no valid attitude for some frames");
}

}  // namespace

void register_attitude_command(CLI::App& app) {
  auto args = std::make_shared<AttitudeArgs>();
  CLI::App* cmd = app.add_subcommand("attitude", "Attitude of the base from calibrated frames");
  cmd->add_option("frames", args->frames, "FITS or PGM frames")->required();
  cmd->add_option("--calib", args->calib_file, "Calibration record (zenith calibrate -o)")
      ->required();
  add_observing_options(*cmd, args->observing);
  cmd->add_option("--prior-radius", args->prior_radius_deg,
                  "How far the boresight may be from the prior's base normal, degrees");
  cmd->add_flag("--json", args->json, "Print the result as JSON");
  cmd->callback([args] { run_attitude(*args); });
}

}  // namespace zenith::tools
