// `zenith report CALIB_RESULT.json -o report.html [--previous OLD]`: the HTML calibration
// report of a `zenith calibrate --json` result, optionally compared with an earlier calibration
// (another result, the calibration record the sensor holds, or a saved $PZEN,CAL,GET answer).
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "tools/zenith/cli_support.h"
#include "tools/zenith/commands.h"
#include "tools/zenith/report/calibration_comparison.h"
#include "tools/zenith/report/calibration_report.h"

namespace zenith::tools {
namespace {

struct ReportArgs {
  std::string result;
  std::string output;
  std::string previous;
  bool quiet = false;
};

nlohmann::json read_result(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    throw CommandError(ExitStatus::kUnreadableInput,
                       path + ": cannot open (give the file `zenith calibrate --json` wrote)");
  }
  nlohmann::json result;
  try {
    result = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw CommandError(ExitStatus::kUnreadableInput,
                       path + ": not a JSON document (" + e.what() +
                           "); give the output of `zenith calibrate --json`");
  }
  if (!result.is_object() || !result.contains("params") || !result.contains("stars")) {
    const std::string why = result.is_object() && result.contains("error")
                                ? " — the calibration failed: " + result["error"].dump()
                                : "";
    throw CommandError(
        ExitStatus::kUnreadableInput,
        path + ": not a calibration result (no params or stars)" + why + "; nothing to report");
  }
  if (!result.contains("frame_details")) {
    throw CommandError(ExitStatus::kUnreadableInput,
                       path +
                           ": a result without frame details (made by an older zenith?); "
                           "run `zenith calibrate ... --json` again");
  }
  return result;
}

void run_report(const ReportArgs& args) {
  nlohmann::json result = read_result(args.result);
  if (!args.previous.empty()) {
    result["comparison"] = compare_with_previous(result, load_previous_calibration(args.previous));
  }
  write_calibration_report(args.output, result);
  if (!args.quiet) std::cerr << "zenith report: wrote " << args.output << "\n";
}

}  // namespace

void register_report_command(CLI::App& app) {
  auto args = std::make_shared<ReportArgs>();
  CLI::App* cmd = app.add_subcommand(
      "report", "Write the HTML calibration report of a `zenith calibrate --json` result");
  cmd->footer(
      "Example: zenith calibrate zenith*.fits --json > result.json && zenith report result.json "
      "-o report.html");
  cmd->add_option("result", args->result, "The JSON that `zenith calibrate --json` printed")
      ->required();
  cmd->add_option("-o,--output", args->output, "The HTML file to write")->required();
  cmd->add_option("--previous", args->previous,
                  "Compare with this earlier calibration: a calibrate --json result, a "
                  "calibration record (-o file, the flash store's record) or a saved "
                  "$PZEN,CAL,GET answer");
  cmd->add_flag("-q,--quiet", args->quiet, "No message on stderr");
  cmd->callback([args] { run_report(*args); });
}

}  // namespace zenith::tools
