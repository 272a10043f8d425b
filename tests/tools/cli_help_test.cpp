// `--help` of every `zenith` command and subcommand: exits 0, prints the usage line, mentions the
// command's key options, and ends with an example.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "tests/tools/process_runner.h"

namespace zenith::tools::test {
namespace {

struct HelpCase {
  std::vector<std::string> command;  // after `zenith`
  std::vector<std::string> mentions;
};

TEST(CliHelp, EveryCommandHasHelpWithItsOptionsAndAnExample) {
  TestFolder folder("zenith_cli_help");
  const std::vector<HelpCase> cases = {
      {{},
       {"catalog", "simulate", "calibrate", "attitude", "dark", "report", "console", "pty-pair",
        "tools/demo.sh", "Exit status"}},
      {{"catalog"}, {"build", "info", "cone"}},
      {{"catalog", "build"}, {"--stellarium", "--mag-limit", "--output", "--json", "--quiet"}},
      {{"catalog", "info"}, {"--catalog", "--json"}},
      {{"catalog", "cone"}, {"--ra", "--dec", "--radius", "--max", "--utc", "--lat", "--lon"}},
      {{"simulate"},
       {"--output", "--utc", "--lat", "--lon", "--camera", "--truth", "--exposure", "--seed"}},
      {{"calibrate"},
       {"--model", "--output", "--utc", "--lat", "--base-attitude", "--pressure", "--report",
        "--tai-utc", "IERS Bulletin C", "--dut1", "IERS Bulletin A"}},
      {{"attitude"},
       {"--calib", "--utc", "--base-attitude", "--prior-radius", "--json", "--tai-utc", "--dut1",
        "--optics alone gives the nominal calibration", "--dark"}},
      {{"dark"}, {"--output", ".fits", ".pgm", "lens capped", "cosmic ray", "--json"}},
      {{"report"}, {"--output", "--previous"}},
      {{"console"},
       {"--serial", "--timeout", "--follow", "--quiet", "unlock", "cal", "set", "get", "follow",
        "send", "Exit status"}},
      {{"console", "unlock"}, {"--code"}},
      {{"console", "cal"}, {"factory", "self", "status", "get", "abort", "restore"}},
      {{"console", "cal", "factory"},
       {"--code", "--model", "--frames", "--spacing", "--done-timeout", "--no-wait"}},
      {{"console", "cal", "self"}, {"--model", "--frames", "--spacing", "--no-wait"}},
      {{"console", "cal", "status"}, {"Progress"}},
      {{"console", "cal", "get"}, {"parameters"}},
      {{"console", "cal", "abort"}, {"stored parameters stay"}},
      {{"console", "cal", "restore"}, {"--code"}},
      {{"console", "set"}, {"base", "weather", "site", "dut1", "time", "optics", "rate", "output"}},
      {{"console", "set", "base"}, {"HEADING PITCH ROLL"}},
      {{"console", "set", "weather"}, {"PRESSURE_HPA TEMPERATURE_C HUMIDITY"}},
      {{"console", "set", "site"}, {"LAT LON HEIGHT_M"}},
      {{"console", "set", "dut1"}, {"UT1 - UTC"}},
      {{"console", "set", "time"}, {"TAI_UTC_S DUT1_S", "IERS Bulletin C", "IERS Bulletin A"}},
      {{"console", "set", "optics"}, {"FOCAL_MM", "--code"}},
      {{"console", "set", "rate"}, {"HZ"}},
      {{"console", "set", "output"}, {"ATT HDT THS PASHR"}},
      {{"console", "get"}, {"base", "weather", "site", "dut1", "optics", "rate", "output"}},
      {{"console", "get", "site"}, {"LAT LON HEIGHT_M"}},
      {{"console", "follow"}, {"live line"}},
      {{"console", "send"}, {"$PZEN"}},
      {{"pty-pair"}, {"DEVICE_SIDE HOST_SIDE", "zenithd", "zenith console"}},
  };
  int n = 0;
  for (const HelpCase& c : cases) {
    std::vector<std::string> argv = {ZENITH_CLI};
    argv.insert(argv.end(), c.command.begin(), c.command.end());
    argv.emplace_back("--help");
    std::string name = "zenith";
    for (const std::string& word : c.command) name += " " + word;
    const ProcessResult r = run(argv, folder / ("help" + std::to_string(++n)));
    EXPECT_EQ(r.exit_code, 0) << name << " --help\n" << r.err;
    EXPECT_TRUE(contains(r.out, "Usage:")) << name << "\n" << r.out;
    // The top level points to the demo instead.
    if (!c.command.empty()) {
      EXPECT_TRUE(contains(r.out, "Example")) << name << " --help has no example\n" << r.out;
    }
    for (const std::string& mention : c.mentions) {
      EXPECT_TRUE(contains(r.out, mention)) << name << " --help does not mention " << mention;
    }
  }
  std::printf("%d commands' --help checked\n", n);
}

}  // namespace
}  // namespace zenith::tools::test
