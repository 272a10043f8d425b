// `zenith calibrate FRAME...`: the zenith-observation calibration from one or more frames —
// centroids, identification, observed places, the joint 6- or 14-parameter solution, its
// quality and verdict; writes the calibration record (the bytes the flash store holds), the
// JSON document (calibration_json.h) and the HTML report (report/calibration_report.h).
#include <array>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>

#include "calib/calibration.h"
#include "calib/calibration_params.h"
#include "firmware/pipeline/frame_pipeline.h"
#include "tools/zenith/calibration_json.h"
#include "tools/zenith/cli_support.h"
#include "tools/zenith/commands.h"
#include "tools/zenith/progress_line.h"
#include "tools/zenith/report/calibration_comparison.h"
#include "tools/zenith/report/calibration_report.h"
#include "tools/zenith/verdict_advice.h"

namespace zenith::tools {
namespace {

constexpr double kRadPerDeg = std::numbers::pi / 180.0;

struct CalibrateArgs {
  std::vector<std::string> frames;
  ObservingOptions observing;
  int model = 14;
  double prior_radius_deg = 3.0;
  std::string output;
  std::string report;
  std::string previous;
  bool json = false;
  bool quiet = false;
};

void fail(const CalibrateArgs& args, ExitStatus status, const std::string& message) {
  if (args.json) {
    std::cout << nlohmann::json{{"valid", false}, {"error", message}}.dump(2) << "\n";
  }
  throw CommandError(status, message);
}

calib::SolveOptions solve_options(const CalibrateArgs& args, const calib::Optics& optics) {
  calib::SolveOptions options;
  options.model = args.model == 6 ? calib::CalibrationModel::kSixParameter
                                  : calib::CalibrationModel::kFourteenParameter;
  options.optics = optics;
  return options;
}

std::string pipeline_failure(const firmware::FramePipeline& pipeline, firmware::PipelineError error,
                             std::size_t detected, const catalog::ObservingConditions& conditions) {
  if (error == firmware::PipelineError::kAstrometry) {
    return astrometry_rejection(pipeline.last_astrometry_error(), conditions);
  }
  std::string detail = firmware::to_string(error);
  if (error == firmware::PipelineError::kIdentification) {
    detail += std::string(" (") +
              std::string(catalog::to_string(pipeline.last_identification_error())) + "; " +
              std::to_string(detected) +
              " stars detected — lengthen the exposure, check focus and clouds, check the "
              "time and site (--utc, --lat, --lon) and the base attitude, or widen "
              "--prior-radius)";
  }
  return detail;
}

// The progress line of a terminal: frames done / planned, stars so far and, once there are
// enough stars for the model, the RMS of a solution of the frames so far (a solve takes about
// a millisecond, so doing it after every frame costs nothing noticeable).
std::string progress_text(std::size_t done, std::size_t planned, std::size_t stars,
                          const calib::CalibrationSolution* so_far) {
  std::ostringstream text;
  text.precision(2);
  text << std::fixed << "zenith calibrate: frame " << done << "/" << planned << ", " << stars
       << " stars so far";
  if (so_far != nullptr) {
    text << ", RMS " << so_far->quality.d_alpha_arcsec.rms << "\" RA "
         << so_far->quality.d_delta_arcsec.rms << "\" Dec";
  }
  return text.str();
}

void write_record(const std::string& path, const calib::CalibrationSolution& solution,
                  const calib::Optics& optics, std::int64_t solved_unix_s) {
  std::array<std::byte, calib::kCalibrationRecordSize> record{};
  calib::CalibrationParams::from_solution(solution, optics, solved_unix_s).serialise(record);
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(record.data()), record.size());
  if (!out) {
    throw CommandError(ExitStatus::kUnreadableInput,
                       path +
                           ": cannot write the calibration record — choose a writable path "
                           "with -o");
  }
}

void run_calibrate(const CalibrateArgs& args) {
  const calib::CameraOptics camera = load_camera_optics(args.observing.optics_file);
  const calib::Optics& optics = camera.optics;
  CalibrationContext context;
  context.optics = optics;
  context.base_attitude = parse_base_attitude(args.observing.base_attitude);
  const Eigen::Matrix3d base = calib::r_base_from_ned(context.base_attitude);
  // Read the previous calibration first: a wrong path should not cost a calibration run.
  std::optional<PreviousCalibration> previous;
  if (!args.previous.empty()) previous = load_previous_calibration(args.previous);
  OpenCatalog catalog(args.observing.catalog_file);
  const StarDesignations designations = load_designations(catalog);
  context.catalog_path = args.observing.catalog_file.empty() ? default_catalog_path().string()
                                                             : args.observing.catalog_file;
  context.catalog_info = catalog.view().info();
  const calib::SolveOptions options = solve_options(args, optics);
  context.limits = options.limits;
  firmware::PipelineConfig config;
  config.optics = optics;
  config.prior_radius_rad = args.prior_radius_deg * kRadPerDeg;
  auto pipeline = std::make_unique<firmware::FramePipeline>(catalog.view(), config);
  auto stars = std::make_unique<firmware::FrameStars>();
  auto workspace = std::make_unique<calib::CalibrationWorkspace>();
  auto solution = std::make_unique<calib::CalibrationSolution>();
  std::vector<calib::StarObservation> observations;
  std::vector<float> snrs;  // of each observation, for the per-frame consistency gate
  std::vector<calib::FrameObservation> frames;
  ProgressLine progress(args.quiet);
  std::int64_t last_frame_unix_s = 0;
  const FrameLoader loader(args.observing.dark_file, camera.sensor);
  for (const std::string& path : args.frames) {
    const LoadedFrame frame = loader.load(path);
    firmware::FrameContext frame_context;
    frame_context.conditions = conditions_for(args.observing, &frame.info);
    frame_context.r_base_from_ned = base;
    // Frames of a calibration are minutes apart: identify each from the prior.
    pipeline->reset_tracking();
    const auto processed = pipeline->process(frame.view(), frame_context, *stars);
    if (!processed.ok()) {
      fail(args, ExitStatus::kNoSolution,
           path + ": " +
               pipeline_failure(*pipeline, processed.error(), stars->detected,
                                frame_context.conditions));
    }
    CalibrationFrameRecord record;
    record.path = path;
    record.info = frame.info;
    record.conditions = frame_context.conditions;
    record.centroids.assign(pipeline->centroids().stars.begin(), pipeline->centroids().stars.end());
    record.identified = stars->stars.size();
    record.excluded = stars->excluded;
    record.identification_rms_px = stars->identification_rms_px;
    record.log10_false_match_probability = stars->log10_false_match_probability;
    context.frames.push_back(std::move(record));
    if (frame.info.has_utc) last_frame_unix_s = frame.info.utc_mid_unix_ns / 1'000'000'000;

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
      o.weight = firmware::calibration_weight(config, m.snr);
      observations.push_back(o);
      snrs.push_back(m.snr);
      const auto entry = catalog.view().star(m.catalog_id);
      IdentifiedStarInfo& info = context.stars[m.catalog_id];
      info.vmag = m.vmag;
      if (entry.ok()) {
        info.hip = entry->hip;
        info.designation = designation_of(*entry);
        info.name = designations.name_of(m.catalog_id);
      }
    }
    if (progress.interactive()) {
      const bool enough =
          observations.size() >= calib::min_stars(options.model) &&
          calib::solve_calibration(observations, frames, options, *workspace, *solution).ok();
      progress.update(progress_text(frames.size(), args.frames.size(), observations.size(),
                                    enough ? solution.get() : nullptr));
    } else if (!args.quiet) {
      std::cerr << "zenith calibrate: " << path << ": " << stars->detected << " detected, "
                << stars->stars.size() << " identified\n";
    }
  }
  progress.finish();
  const auto solved =
      calib::solve_calibration(observations, frames, options, *workspace, *solution);
  if (!solved.ok()) {
    std::string message = std::string(calib::to_string(solved.error())) + " (" +
                          std::to_string(observations.size()) + " stars identified; model " +
                          std::to_string(args.model) + " needs at least " +
                          std::to_string(calib::min_stars(options.model)) + ")";
    if (args.model == 14) message += " — add frames, lengthen the exposure or use --model 6";
    if (!args.report.empty()) message += "; no report was written";
    fail(args, ExitStatus::kNoSolution, message);
  }
  // Every frame must be consistent with the calibration it helped make, as an attitude frame
  // would have to be; the report shows each frame's protection levels through it.
  std::vector<firmware::StarPair> pairs(firmware::kMaxStars);
  std::vector<double> residuals(firmware::kMaxStars);
  std::vector<firmware::CalibrationFrameIntegrity> integrity(frames.size());
  const auto frames_test = firmware::test_calibration_frames(
      observations, snrs, frames.size(), calib::CalibrationParams::from_solution(*solution, optics),
      config, pairs, residuals, integrity);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    if (!integrity[i].has_protection) continue;
    constexpr double kArcsecPerRad = 180.0 * 3600.0 / std::numbers::pi;
    context.frames[i].pl_tilt_arcsec = integrity[i].protection.tilt_rad * kArcsecPerRad;
    context.frames[i].pl_heading_arcsec = integrity[i].protection.heading_rad * kArcsecPerRad;
  }
  for (const calib::StarResidual& r : solution->residuals) {
    if (r.rejected) ++context.frames[r.frame_index].rejected;
  }
  nlohmann::json result = calibration_json(*solution, args.model, context);
  print_warnings(result["warnings"].get<std::vector<std::string>>());
  bool valid = solution->quality.valid();
  std::string invalid = valid ? "" : result["invalid_reasons"].get<std::string>();
  std::string advice = advice_for_reasons(solution->quality.invalid_reasons);
  if (valid) {
    if (!frames_test.consistent) {
      std::array<char, 192> reason{};
      firmware::format_consistency_reason(frames_test.test, true, reason);
      valid = false;
      invalid = args.frames[frames_test.failed_frame] + ": " + reason.data();
      advice =
          "a frame that does not fit the others: check that the base did not move and that the "
          "frame's time is right, or leave the frame out.";
      result["valid"] = false;
      result["invalid_reasons"] = invalid;
    }
  }
  if (!valid) result["error"] = "not valid: " + invalid;
  if (previous) result["comparison"] = compare_with_previous(result, *previous);
  // The report is written for an invalid calibration too: it shows why it failed.
  if (!args.report.empty()) write_calibration_report(args.report, result);
  if (args.json) std::cout << result.dump(2) << "\n";
  if (!valid) {
    throw CommandError(ExitStatus::kNoSolution,
                       "the calibration is not valid: " + invalid +
                           (args.output.empty() ? "" : "; " + args.output + " was not written") +
                           " — " + advice + " --report FILE shows the residuals.");
  }
  if (!args.output.empty()) write_record(args.output, *solution, optics, last_frame_unix_s);
  if (!args.json) {
    std::cout << "valid calibration, model " << args.model << ", " << frames.size() << " frame(s), "
              << solution->quality.stars_used << " stars used, " << solution->quality.stars_rejected
              << " rejected; residual RMS " << solution->quality.d_alpha_arcsec.rms << "\" RA, "
              << solution->quality.d_delta_arcsec.rms << "\" Dec\n";
  }
  if (!args.report.empty() && !args.quiet) {
    std::cerr << "zenith calibrate: report written to " << args.report << "\n";
  }
}

}  // namespace

void register_calibrate_command(CLI::App& app) {
  auto args = std::make_shared<CalibrateArgs>();
  CLI::App* cmd = app.add_subcommand("calibrate", "Calibrate the sensor from zenith frames");
  cmd->footer(
      "Example: zenith calibrate zenith0.fits zenith1.fits zenith2.fits --pressure 1013 "
      "--temperature 5 -o zenith.zcal --report report.html");
  cmd->add_option("frames", args->frames, "FITS, PGM, PNG or TIFF frames (several: multi-frame)")
      ->required();
  add_observing_options(*cmd, args->observing);
  add_dark_option(*cmd, args->observing);
  cmd->add_option("--model", args->model, "6 or 14 parameters")->check(CLI::IsMember({6, 14}));
  cmd->add_option("--prior-radius", args->prior_radius_deg,
                  "How far the boresight may be from the base normal, degrees");
  cmd->add_option("-o,--output", args->output, "Write the calibration record here");
  cmd->add_option("--report", args->report,
                  "Write the HTML calibration report here (also for a calibration that is not "
                  "valid)");
  cmd->add_option("--previous", args->previous,
                  "Compare with this earlier calibration: a calibrate --json result, a "
                  "calibration record (-o file, the flash store's record) or a saved "
                  "$PZEN,CAL,GET answer");
  cmd->add_flag("--json", args->json, "Print the result as JSON (the input of `zenith report`)");
  cmd->add_flag("-q,--quiet", args->quiet, "No progress or per-frame lines on stderr");
  cmd->callback([args] { run_calibrate(*args); });
}

}  // namespace zenith::tools
