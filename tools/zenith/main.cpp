// zenith: the host command-line tool (catalog, simulate, calibrate, attitude, dark, patterns,
// report, console).
// Exit status: 0 a valid result, 2 a usage error, 3 unreadable input, 4 no valid solution.
#include <cstdio>
#include <exception>

#include "tools/zenith/calibration_json.h"
#include "tools/zenith/cli_support.h"
#include "tools/zenith/commands.h"

int main(int argc, char** argv) {
  CLI::App app{"Zenith star sensor host tool"};
  app.require_subcommand(1);
  app.footer(
      "Start with `bash tools/demo.sh` (a simulated factory calibration end to end); every "
      "command has --help.\nExit status: 0 valid result, 2 usage error, 3 unreadable input "
      "(or device), 4 no valid solution (or NAK).");
  app.set_version_flag("--version", zenith::tools::software_version_text());
  zenith::tools::register_catalog_command(app);
  zenith::tools::register_simulate_command(app);
  zenith::tools::register_calibrate_command(app);
  zenith::tools::register_attitude_command(app);
  zenith::tools::register_dark_command(app);
  zenith::tools::register_patterns_command(app);
  zenith::tools::register_report_command(app);
  zenith::tools::register_console_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int status = app.exit(e);
    return status == 0 ? 0 : static_cast<int>(zenith::tools::ExitStatus::kUsage);
  } catch (const zenith::tools::CommandError& e) {
    std::fprintf(stderr, "zenith: %s\n", e.what());
    return static_cast<int>(e.status());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "zenith: %s\n", e.what());
    return 1;
  }
  return 0;
}
