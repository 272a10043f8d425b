// Every error a user can hit in the `zenith` CLI (catalog build|info|cone, simulate, calibrate,
// attitude, report; the console's are in console_pty_test.cpp): missing and unreadable files, wrong
// formats and frames the device does not take (size, bit depth), bad option values, no time or
// site, too few or unidentifiable stars, an invalid calibration, unwritable outputs. Each case
// checks the exit status of the contract (2 usage, 3 unreadable input or output, 4 no valid
// solution) and a key phrase of the message: what was wrong and what to do.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "hal/frame_capacity.h"
#include "tests/tools/process_runner.h"

namespace zenith::tools::test {
namespace {

const std::vector<std::string> kSite = {"--lat",       "38.5222222", "--lon",
                                        "121.3944444", "--height",   "50"};
constexpr const char* kUtc = "2011-12-14T11:53:39.343Z";

// "W x H", the frame capacity of this build (the CLI is built with it).
std::string capacity_text() {
  return std::to_string(hal::kFrameMaxWidthPx) + " x " + std::to_string(hal::kFrameMaxHeightPx);
}

struct ErrorCase {
  std::vector<std::string> args;  // after `zenith`
  int exit_code;
  std::vector<std::string> phrases;  // each must be in stderr
};

class CliErrors : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    folder_ = new TestFolder("zenith_cli_errors");
    // Zenith frames of the seed's site and time: a normal one (FITS and PGM), short exposures
    // (with too few stars for model 14; too few to identify; enough to solve but not to pass
    // the verdict), and a blank one.
    simulate("ok.fits", {});
    simulate("ok.pgm", {});
    simulate("short_few.fits", {"--exposure", "0.08"});
    simulate("short_none.fits", {"--exposure", "0.05"});
    simulate("short_invalid.fits", {"--exposure", "0.15"});
    simulate("blank.fits", {"--zero-point", "0.001"});
    const ProcessResult cal =
        run({ZENITH_CLI, "calibrate", path("ok.fits"), "-o", path("ok.zcal")}, path("calibrate"));
    ASSERT_EQ(cal.exit_code, 0) << cal.err;
    // Its JSON result (stdout, in result.out) for the report cases.
    const ProcessResult json =
        run({ZENITH_CLI, "calibrate", path("ok.fits"), "--json"}, path("result"));
    ASSERT_EQ(json.exit_code, 0) << json.err;
    write("text.fits", "SIMPLE? no: this is a text file, not a frame\n");
    // Frames the device does not take: another camera's size, floating-point samples.
    write("large.fits", fits_header(16, 5000, 4000));
    write("float.fits", fits_header(-32, 64, 48));
    write("large.pgm", "P5\n5000 4000\n65535\n");
    write("corrupt.zcal", std::string(200, 'x'));
    write("text.zcat",
          "Not a catalog: a text file long enough to pass the size check of the "
          "catalog header, which is the first thing a reader looks at.....\n");
    write("bad.json", "{\"focal_length_mm\": ");
    const std::filesystem::path catalog =
        std::filesystem::path(ZENITH_CLI).parent_path().parent_path() / "share/zenith/stars.zcat";
    write("truncated.zcat", read_text(catalog).substr(0, 4096));
  }
  static void TearDownTestSuite() {
    delete folder_;
    folder_ = nullptr;
  }

  static std::string path(const std::string& name) { return *folder_ / name; }

  static void write(const std::string& name, const std::string& text) {
    std::ofstream out(path(name), std::ios::binary);
    out << text;
  }

  // A FITS primary header (no data: the readers refuse these before reading pixels).
  static std::string fits_header(int bitpix, int width_px, int height_px) {
    std::string header;
    const auto card = [&header](const std::string& key, const std::string& value) {
      std::string line = key;
      line.resize(8, ' ');
      line += value.empty() ? "" : "= " + std::string(20 - value.size(), ' ') + value;
      line.resize(80, ' ');
      header += line;
    };
    card("SIMPLE", "T");
    card("BITPIX", std::to_string(bitpix));
    card("NAXIS", "2");
    card("NAXIS1", std::to_string(width_px));
    card("NAXIS2", std::to_string(height_px));
    card("END", "");
    header.resize(2880, ' ');
    return header;
  }

  static void simulate(const std::string& name, const std::vector<std::string>& extra) {
    const ProcessResult r = simulate_frame(path(name), kUtc, kSite, extra, path("simulate"));
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }

  // Runs every case; returns how many ran.
  static std::size_t check(const std::vector<ErrorCase>& cases) {
    int n = 0;
    for (const ErrorCase& c : cases) {
      std::vector<std::string> argv = {ZENITH_CLI};
      argv.insert(argv.end(), c.args.begin(), c.args.end());
      std::string command;
      for (const std::string& a : c.args) command += " " + a;
      const ProcessResult r = run(argv, path("case" + std::to_string(++n)));
      EXPECT_EQ(r.exit_code, c.exit_code) << "zenith" << command << "\n" << r.err;
      for (const std::string& phrase : c.phrases) {
        EXPECT_TRUE(contains(r.err, phrase))
            << "zenith" << command << "\nexpected: " << phrase << "\nstderr: " << r.err;
      }
      EXPECT_TRUE(r.out.empty() || c.exit_code == 4) << "zenith" << command << "\n" << r.out;
    }
    return cases.size();
  }

  static std::vector<std::string> with_site(std::vector<std::string> args) {
    args.insert(args.end(), kSite.begin(), kSite.end());
    return args;
  }

  static TestFolder* folder_;
};

TestFolder* CliErrors::folder_ = nullptr;

TEST_F(CliErrors, Catalog) {
  const std::string cone = "--ra=10";
  const std::size_t n = check({
      {{"catalog", "build", "--stellarium", path("nowhere"), "-o", path("x.zcat")},
       3,
       {"nowhere/stars_0_0v0_8.cat: cannot open", "give the folder of Stellarium's star files"}},
      {{"catalog", "build", "--mag-limit", "2", "-o", "/proc/zenith/x.zcat"},
       3,
       {"cannot write the catalog /proc/zenith/x.zcat", "choose a writable path with -o"}},
      {{"catalog", "build", "--mag-limit", "99", "-o", path("x.zcat")}, 2, {"--mag-limit"}},
      {{"catalog", "build"}, 2, {"--output is required"}},
      {{"catalog", "info", "--catalog", path("missing.zcat")},
       3,
       {"cannot open the catalog", "zenith catalog build -o FILE"}},
      {{"catalog", "info", "--catalog", path("text.zcat")},
       3,
       {"is not a usable star catalog", "magic"}},
      {{"catalog", "info", "--catalog", path("truncated.zcat")},
       3,
       {"is not a usable star catalog", "size differs from its header"}},
      {{"catalog", "cone", "--dec", "10", "--radius", "1"}, 2, {"--ra is required"}},
      {{"catalog", "cone", cone, "--dec", "10", "--radius", "1", "--utc", "2011-12-14", "--lat",
        "1", "--lon", "2"},
       2,
       {"ISO 8601", "e.g. 2011-12-14T11:53:39.343Z"}},
      {{"catalog", "cone", cone, "--dec", "10", "--radius", "1", "--lat", "1"},
       2,
       {"need --utc, --lat and --lon together"}},
      {{"catalog", "cone", cone, "--dec", "10", "--radius", "1", "--utc", kUtc, "--lat", "95",
        "--lon", "2"},
       2,
       {"--lat: Value 95 not in range"}},
      {{"catalog", "cone", cone, "--dec", "10", "--radius", "1", "--utc", "2040-01-01T00:00:00Z",
        "--lat", "1", "--lon", "2"},
       2,
       {"2040-01-01 is after 2035-12-31", "give --tai-utc SECONDS", "--dut1 SECONDS"}},
      {{"catalog", "cone", cone, "--dec", "10", "--radius", "1", "--utc", kUtc, "--lat", "1",
        "--lon", "2", "--pressure", "5000"},
       2,
       {"--pressure 5000.0 hPa was rejected", "give 0..1200 hPa"}},
      {{"catalog", "cone", cone, "--dec", "10", "--radius", "-1"}, 2, {"--radius"}},
      {{"catalog", "cone", cone, "--dec", "100", "--radius", "1"}, 2, {"--dec"}},
      {{"catalog"}, 2, {"subcommand"}},
  });
  std::printf("catalog: %zu error paths\n", n);
}

TEST_F(CliErrors, Simulate) {
  const std::string out = path("s.fits");
  const std::size_t n = check({
      {with_site({"simulate", "-o", out}), 2, {"--utc is required", "ISO 8601"}},
      {{"simulate", "-o", out, "--utc", kUtc}, 2, {"--lat and --lon are required"}},
      {with_site({"simulate", "-o", out, "--utc", "14/12/2011"}), 2, {"ISO 8601"}},
      {with_site({"simulate", "-o", out, "--utc", kUtc, "--base-attitude", "1,2"}),
       2,
       {"--base-attitude must be heading,pitch,roll", "e.g. 37,2,-1.5"}},
      {{"simulate", "-o", out, "--utc", kUtc, "--lat", "95", "--lon", "0"},
       2,
       {"--lat: Value 95 not in range"}},
      {with_site({"simulate", "-o", out, "--utc", kUtc, "--camera", path("missing.json")}),
       3,
       {"cannot open the truth camera file"}},
      {with_site({"simulate", "-o", out, "--utc", kUtc, "--camera", path("bad.json")}),
       3,
       {"bad.json", "parse error"}},
      {with_site({"simulate", "-o", "/proc/zenith.fits", "--utc", kUtc}),
       3,
       {"/proc/zenith.fits: cannot write", "choose a writable path with -o"}},
      {with_site({"simulate", "-o", out, "--utc", kUtc, "--truth", "/proc/truth.json"}),
       3,
       {"/proc/truth.json: cannot write", "--truth"}},
      {with_site({"simulate", "-o", out, "--utc", "2040-01-01T00:00:00Z"}),
       2,
       {"the frame's date 2040-01-01 is after 2035-12-31", "give --tai-utc SECONDS",
        "IERS Bulletin C", "--dut1 SECONDS", "IERS Bulletin A"}},
      {with_site({"simulate", "-o", out, "--utc", kUtc, "--tai-utc", "34.5"}),
       2,
       {"--tai-utc 34.500 was rejected", "whole seconds from IERS Bulletin C"}},
      {with_site({"simulate", "-o", out, "--utc", kUtc, "--dut1", "1.5"}),
       2,
       {"--dut1 1.5000 was rejected", "IERS Bulletin A, within -1..1 s"}},
      {with_site({"simulate", "-o", out, "--utc", kUtc, "--temperature", "99"}),
       2,
       {"--temperature 99.0 C was rejected", "give -90..60 C"}},
      {{"simulate", "-o", out, "--utc", kUtc, "--lat", "38.5222222", "--lon", "121.3944444",
        "--height", "20000"},
       2,
       {"the site's height 20000.0 m was rejected", "give --height"}},
      {with_site({"simulate", "-o", out, "--utc", kUtc, "--bits", "12"}), 2, {"--bits"}},
      {with_site({"simulate", "-o", out, "--utc", kUtc, "--exposure", "0"}), 2, {"--exposure"}},
      {with_site({"simulate", "-o", out, "--utc", kUtc, "--catalog", path("text.fits")}),
       3,
       {"is not a usable star catalog"}},
      {with_site({"simulate", "--utc", kUtc}), 2, {"--output is required"}},
  });
  std::printf("simulate: %zu error paths\n", n);
}

TEST_F(CliErrors, Calibrate) {
  const std::string ok = path("ok.fits");
  const std::size_t n = check({
      {{"calibrate", path("missing.fits")},
       3,
       {"missing.fits", "cannot open the frame file", "give FITS frames"}},
      {{"calibrate", path("text.fits")}, 3, {"text.fits", "give FITS frames"}},
      {{"calibrate", path("large.fits")},
       3,
       {"large.fits",
        "FITS, 16 bits: frame 5000 x 4000 is larger than this build's frame capacity " +
            capacity_text(),
        "crop it, or rebuild with -DZENITH_FRAME_MAX_WIDTH=5000 -DZENITH_FRAME_MAX_HEIGHT=4000"}},
      {{"calibrate", path("large.pgm")},
       3,
       {"PGM, 16 bits: frame 5000 x 4000 is larger than this build's frame capacity " +
        capacity_text()}},
      {{"calibrate", path("float.fits")},
       3,
       {"FITS BITPIX is -32", "this build takes 8- or 16-bit mono",
        "convert the frame to what the device takes"}},
      {{"calibrate", path("ok.pgm")}, 2, {"the frame has no time", "give --utc"}},
      {{"calibrate", path("ok.pgm"), "--utc", kUtc},
       2,
       {"the site is unknown", "give --lat and --lon"}},
      {{"calibrate", ok, "--utc", "2011-12-14"}, 2, {"is not ISO 8601"}},
      {{"calibrate", ok, "--base-attitude", "north"}, 2, {"--base-attitude must be"}},
      {{"calibrate", ok, "--model", "7"}, 2, {"--model"}},
      {{"calibrate", ok, "--utc", "2040-01-01T00:00:00Z"},
       2,
       {"2040-01-01 is after 2035-12-31", "give --tai-utc SECONDS", "--dut1 SECONDS"}},
      {{"calibrate", ok, "--humidity", "2"}, 2, {"--humidity 2.000 was rejected", "give 0..1"}},
      {{"calibrate"}, 2, {"frames is required"}},
      {{"calibrate", path("short_few.fits")},
       4,
       {"8 stars identified; model 14 needs at least 14",
        "lengthen the exposure or use --model 6"}},
      {{"calibrate", path("short_none.fits")},
       4,
       {"could not be identified", "stars detected", "lengthen the exposure"}},
      {{"calibrate", ok, "--lat", "-38.5", "--lon", "121.4"},
       4,
       {"could not be identified", "check the time and site"}},
      {{"calibrate", path("short_invalid.fits"), "-o", path("invalid.zcal")},
       4,
       {"the calibration is not valid", "invalid.zcal was not written",
        "--report FILE shows the residuals"}},
      {{"calibrate", ok, "-o", "/proc/zenith.zcal"},
       3,
       {"cannot write the calibration record", "choose a writable path with -o"}},
      {{"calibrate", ok, "--optics", path("bad.json")}, 3, {"not a usable optics JSON file"}},
      {{"calibrate", ok, "--optics", path("missing.json")}, 3, {"cannot open optics file"}},
      {{"calibrate", ok, "--catalog", path("missing.zcat")}, 3, {"cannot open the catalog"}},
  });
  EXPECT_FALSE(std::filesystem::exists(path("invalid.zcal"))) << "an invalid calibration is kept";
  std::printf("calibrate: %zu error paths\n", n);
}

TEST_F(CliErrors, Attitude) {
  const std::string cal = path("ok.zcal");
  const std::size_t n = check({
      {{"attitude", path("ok.fits")}, 2, {"give --calib FILE", "or --optics FILE"}},
      {{"attitude", path("ok.fits"), "--calib", path("missing.zcal")},
       3,
       {"cannot open the calibration record", "zenith calibrate -o FILE"}},
      {{"attitude", path("ok.fits"), "--calib", path("corrupt.zcal")},
       3,
       {"is not a usable calibration record", "calibrate again"}},
      {{"attitude", path("missing.fits"), "--calib", cal}, 3, {"cannot open the frame file"}},
      {{"attitude", path("text.fits"), "--calib", cal}, 3, {"give FITS frames"}},
      {{"attitude", path("large.fits"), "--calib", cal},
       3,
       {"frame 5000 x 4000 is larger than this build's frame capacity " + capacity_text()}},
      {{"attitude", path("ok.pgm"), "--calib", cal}, 2, {"give --utc"}},
      {{"attitude", path("ok.fits"), "--calib", cal, "--utc", "noon"}, 2, {"is not ISO 8601"}},
      {{"attitude", path("ok.fits"), "--calib", cal, "--utc", "2036-01-01T00:00:00Z", "--dut1",
        "0"},
       2,
       {"2036-01-01 is after 2035-12-31", "give --tai-utc SECONDS", "--dut1 SECONDS"}},
      {{"attitude", path("ok.fits"), "--calib", cal, "--pressure", "-5"},
       2,
       {"--pressure -5.0 hPa was rejected"}},
      {{"attitude", path("blank.fits"), "--calib", cal},
       4,
       {"no valid attitude for some frames", "check the sky"}},
      {{"attitude"}, 2, {"frames is required"}},
  });
  std::printf("attitude: %zu error paths\n", n);
}

TEST_F(CliErrors, Report) {
  const std::string result = path("result.out");
  const std::string html = path("report.html");
  const std::size_t n = check({
      {{"report", path("missing.json"), "-o", html},
       3,
       {"cannot open", "give the file `zenith calibrate --json` wrote"}},
      {{"report", path("bad.json"), "-o", html},
       3,
       {"not a JSON document", "give the output of `zenith calibrate --json`"}},
      {{"report", path("text.zcat"), "-o", html}, 3, {"not a JSON document"}},
      {{"report", result, "-o", "/proc/zenith.html"}, 3, {"cannot write the report"}},
      {{"report", result, "-o", html, "--previous", path("missing.zcal")},
       3,
       {"cannot open the previous calibration (--previous)"}},
      {{"report", result, "-o", html, "--previous", path("text.zcat")},
       3,
       {"neither a calibration record"}},
      {{"report", result}, 2, {"--output is required"}},
  });
  std::printf("report: %zu error paths\n", n);
}

TEST_F(CliErrors, CommandLine) {
  const std::size_t n = check({
      {{}, 2, {"A subcommand is required"}},
      {{"frobnicate"}, 2, {"A subcommand is required", "Run with --help"}},
      {{"calibrate", path("ok.fits"), "--no-such-option"}, 2, {"--no-such-option"}},
  });
  std::printf("command line: %zu error paths\n", n);
}

}  // namespace
}  // namespace zenith::tools::test
