// `zenith calibrate FRAME...`: the zenith-observation calibration from one or more frames —
// centroids, identification, observed places, the joint 6- or 14-parameter solution, its
// quality and verdict; writes the calibration record (the bytes the flash store holds).
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <numbers>

#include "calib/calibration.h"
#include "calib/calibration_params.h"
#include "firmware/pipeline/frame_pipeline.h"
#include "tools/zenith/cli_support.h"
#include "tools/zenith/commands.h"

namespace zenith::tools {
namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;
constexpr double kRadPerDeg = std::numbers::pi / 180.0;

struct CalibrateArgs {
  std::vector<std::string> frames;
  ObservingOptions observing;
  int model = 14;
  double prior_radius_deg = 3.0;
  std::string output;
  bool json = false;
};

std::string reasons_text(std::uint32_t bits) {
  std::string text;
  for (std::uint32_t bit = 1; bit != 0 && bit <= bits; bit <<= 1) {
    if ((bits & bit) == 0) continue;
    if (!text.empty()) text += "; ";
    text += calib::to_string(static_cast<calib::InvalidReason>(bit));
  }
  return text;
}

nlohmann::json solution_json(const calib::CalibrationSolution& s, int model, std::size_t frames,
                             const std::map<std::uint32_t, double>& vmag) {
  const calib::ModelParams& p = s.params;
  nlohmann::json params = {{"a", p.a}, {"b", p.b}, {"c", p.c}, {"d", p.d}, {"e", p.e}, {"f", p.f}};
  if (model == 14) {
    params.update({{"k14", p.k14},
                   {"k15", p.k15},
                   {"k16", p.k16},
                   {"k17", p.k17},
                   {"k24", p.k24},
                   {"k25", p.k25},
                   {"k26", p.k26},
                   {"k27", p.k27}});
  }
  nlohmann::json stars = nlohmann::json::array();
  for (const calib::StarResidual& r : s.residuals) {
    const auto v = vmag.find(r.star_id);
    stars.push_back({{"frame", r.frame_index},
                     {"id", r.star_id},
                     {"x_px", r.measured_px.x()},
                     {"y_px", r.measured_px.y()},
                     {"ref_x_px", r.reference_px.x()},
                     {"ref_y_px", r.reference_px.y()},
                     {"vmag", v == vmag.end() ? 0.0 : v->second},
                     {"alpha_b_deg", r.alpha_b_deg},
                     {"alpha_deg", r.alpha_deg},
                     {"delta_b_deg", r.delta_b_deg},
                     {"delta_deg", r.delta_deg},
                     {"d_ra_arcsec", r.d_alpha_arcsec},
                     {"d_dec_arcsec", r.d_delta_arcsec},
                     {"rejected", r.rejected}});
  }
  const calib::QualityReport& q = s.quality;
  nlohmann::json corners = nlohmann::json::array();
  for (const auto& c : q.corner_sigma_px) corners.push_back({c.x(), c.y()});
  return {{"valid", q.valid()},
          {"invalid_reasons", reasons_text(q.invalid_reasons)},
          {"model", model},
          {"frames", frames},
          {"stars_used", q.stars_used},
          {"stars_rejected", q.stars_rejected},
          {"params", params},
          {"theta1_deg", s.axes.theta1_rad * kDegPerRad},
          {"theta2_deg", s.axes.theta2_rad * kDegPerRad},
          {"m", s.axes.m},
          {"n", s.axes.n},
          {"residual_rms_arcsec", {{"ra", q.d_alpha_arcsec.rms}, {"dec", q.d_delta_arcsec.rms}}},
          {"residual_max_arcsec",
           {{"ra", q.d_alpha_arcsec.max_abs}, {"dec", q.d_delta_arcsec.max_abs}}},
          {"residual_mean_abs_arcsec",
           {{"ra", q.d_alpha_arcsec.mean_abs}, {"dec", q.d_delta_arcsec.mean_abs}}},
          {"residual_rms_px", {{"x", q.x_px.rms}, {"y", q.y_px.rms}}},
          {"corner_sigma_px", corners},
          {"condition_number", q.condition_number},
          {"stars", stars}};
}

void fail(const CalibrateArgs& args, ExitStatus status, const std::string& message) {
  if (args.json) {
    std::cout << nlohmann::json{{"valid", false}, {"error", message}}.dump(2) << "\n";
  }
  throw CommandError(status, message);
}

void run_calibrate(const CalibrateArgs& args) {
  const calib::Optics optics = load_optics(args.observing.optics_file);
  const Eigen::Matrix3d base =
      calib::r_base_from_ned(parse_base_attitude(args.observing.base_attitude));
  OpenCatalog catalog(args.observing.catalog_file);
  firmware::PipelineConfig config;
  config.optics = optics;
  config.prior_radius_rad = args.prior_radius_deg * kRadPerDeg;
  auto pipeline = std::make_unique<firmware::FramePipeline>(catalog.view(), config);
  auto stars = std::make_unique<firmware::FrameStars>();
  std::vector<calib::StarObservation> observations;
  std::vector<calib::FrameObservation> frames;
  std::map<std::uint32_t, double> vmag;
  for (const std::string& path : args.frames) {
    const LoadedFrame frame = load_frame(path);
    firmware::FrameContext context;
    context.conditions = conditions_for(args.observing, &frame.info);
    context.r_base_from_ned = base;
    // Frames of a calibration are minutes apart: identify each from the prior.
    pipeline->reset_tracking();
    const auto processed = pipeline->process(frame.view(), context, *stars);
    if (!processed.ok()) {
      std::string detail = firmware::to_string(processed.error());
      if (processed.error() == firmware::PipelineError::kIdentification) {
        detail += std::string(" (") +
                  std::string(catalog::to_string(pipeline->last_identification_error())) + "; " +
                  std::to_string(stars->detected) +
                  " stars detected — lengthen the exposure, check focus and clouds, or "
                  "widen --prior-radius)";
      } else if (processed.error() == firmware::PipelineError::kAstrometry) {
        detail += std::string(" (") +
                  std::string(catalog::to_string(pipeline->last_astrometry_error())) + ")";
      }
      fail(args, ExitStatus::kNoSolution, path + ": " + detail);
    }
    calib::FrameObservation fo;
    fo.r_base_from_ned = base;
    fo.r_eq_from_ned = stars->r_eq_from_ned;
    const auto frame_index = static_cast<std::uint32_t>(frames.size());
    frames.push_back(fo);
    for (const firmware::MatchedStar& m : stars->stars) {
      calib::StarObservation o;
      o.frame_index = frame_index;
      o.star_id = m.catalog_id;
      o.measured_px = m.measured_px;
      o.dir_ned = m.dir_ned;
      observations.push_back(o);
      vmag[m.catalog_id] = m.vmag;
    }
    std::cerr << "zenith calibrate: " << path << ": " << stars->detected << " detected, "
              << stars->stars.size() << " identified\n";
  }
  calib::SolveOptions options;
  options.model = args.model == 6 ? calib::CalibrationModel::kSixParameter
                                  : calib::CalibrationModel::kFourteenParameter;
  options.optics = optics;
  auto workspace = std::make_unique<calib::CalibrationWorkspace>();
  auto solution = std::make_unique<calib::CalibrationSolution>();
  const auto solved =
      calib::solve_calibration(observations, frames, options, *workspace, *solution);
  if (!solved.ok()) {
    std::string message = std::string(calib::to_string(solved.error())) + " (" +
                          std::to_string(observations.size()) + " stars identified; model " +
                          std::to_string(args.model) + " needs at least " +
                          std::to_string(calib::min_stars(options.model)) + ")";
    if (args.model == 14) message += " — add frames, lengthen the exposure or use --model 6";
    fail(args, ExitStatus::kNoSolution, message);
  }
  nlohmann::json result = solution_json(*solution, args.model, frames.size(), vmag);
  if (!solution->quality.valid()) {
    result["error"] = "not valid: " + reasons_text(solution->quality.invalid_reasons);
  }
  if (args.json) std::cout << result.dump(2) << "\n";
  if (!solution->quality.valid()) {
    throw CommandError(
        ExitStatus::kNoSolution,
        "the calibration is not valid: " + reasons_text(solution->quality.invalid_reasons) +
            (args.output.empty() ? "" : "; " + args.output + " was not written"));
  }
  if (!args.output.empty()) {
    std::array<std::byte, calib::kCalibrationRecordSize> record{};
    calib::CalibrationParams::from_solution(*solution, optics).serialise(record);
    std::ofstream out(args.output, std::ios::binary);
    out.write(reinterpret_cast<const char*>(record.data()), record.size());
    if (!out) throw CommandError(ExitStatus::kUnreadableInput, args.output + ": cannot write");
  }
  if (!args.json) {
    std::cout << "valid calibration, model " << args.model << ", " << frames.size() << " frame(s), "
              << solution->quality.stars_used << " stars used, " << solution->quality.stars_rejected
              << " rejected; residual RMS " << solution->quality.d_alpha_arcsec.rms << "\" RA, "
              << solution->quality.d_delta_arcsec.rms << "\" Dec\n";
  }
}

}  // namespace

void register_calibrate_command(CLI::App& app) {
  auto args = std::make_shared<CalibrateArgs>();
  CLI::App* cmd = app.add_subcommand("calibrate", "Calibrate the sensor from zenith frames");
  cmd->add_option("frames", args->frames, "FITS or PGM frames (several: multi-frame)")->required();
  add_observing_options(*cmd, args->observing);
  cmd->add_option("--model", args->model, "6 or 14 parameters")->check(CLI::IsMember({6, 14}));
  cmd->add_option("--prior-radius", args->prior_radius_deg,
                  "How far the boresight may be from the base normal, degrees");
  cmd->add_option("-o,--output", args->output, "Write the calibration record here");
  cmd->add_flag("--json", args->json, "Print the result as JSON");
  cmd->callback([args] { run_calibrate(*args); });
}

}  // namespace zenith::tools
