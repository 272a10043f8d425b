// Time as data through the `zenith` CLI, end to end: simulated frames dated 2027-03-01 and
// 2035-06-01 calibrate and give attitude (exit 0) with a time warning in the JSON; a frame dated
// 2040-01-01 is refused naming --tai-utc and --dut1 and accepted with them (with a warning); a
// leap second the operator sets (--tai-utc +1, --dut1 +1) turns the attitude by the Earth's
// rotation in one second.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>
#include <vector>

#include "tests/tools/process_runner.h"

namespace zenith::tools::test {
namespace {

constexpr double kLatDeg = 38.5222222;
const std::vector<std::string> kSite = {"--lat",       "38.5222222", "--lon",
                                        "121.3944444", "--height",   "50"};

class CliTime : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    folder_ = new TestFolder("zenith_cli_time");
    // The seed's local sidereal time (1h30m, zenith RA 22.6 deg) on each date: the seed's star
    // field, which calibrates.
    simulate("d2027.fits", "2027-03-01T06:49:27Z", {});
    simulate("d2035.fits", "2035-06-01T00:47:29Z", {});
    simulate("d2040.fits", "2040-01-01T10:42:01Z", {"--tai-utc", "37", "--dut1", "0"});
  }
  static void TearDownTestSuite() {
    delete folder_;
    folder_ = nullptr;
  }
  static std::string path(const std::string& name) { return *folder_ / name; }

  static void simulate(const std::string& name, const std::string& utc,
                       const std::vector<std::string>& extra) {
    std::vector<std::string> argv = {ZENITH_CLI, "simulate", "-o", path(name), "--utc", utc};
    argv.insert(argv.end(), kSite.begin(), kSite.end());
    argv.insert(argv.end(), extra.begin(), extra.end());
    const ProcessResult r = run(argv, path("simulate_" + name));
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }

  static ProcessResult zenith(const std::vector<std::string>& args, const std::string& base) {
    std::vector<std::string> argv = {ZENITH_CLI};
    argv.insert(argv.end(), args.begin(), args.end());
    return run(argv, path(base));
  }

  static nlohmann::json json_of(const ProcessResult& r) {
    return nlohmann::json::parse(r.out, nullptr, false);
  }

  // Calibrates `frame` (-o FRAME.zcal) and gives its attitude with `extra` options; both must
  // succeed with exactly one warning that contains `warning`. Returns the attitude JSON.
  static nlohmann::json calibrate_and_attitude(const std::string& frame,
                                               const std::vector<std::string>& extra,
                                               const std::string& warning) {
    std::vector<std::string> cal = {"calibrate", path(frame), "--json",
                                    "-q",        "-o",        path(frame + ".zcal")};
    cal.insert(cal.end(), extra.begin(), extra.end());
    const ProcessResult c = zenith(cal, frame + "_calibrate");
    EXPECT_EQ(c.exit_code, 0) << c.err;
    const nlohmann::json cj = json_of(c);
    EXPECT_TRUE(cj.value("valid", false)) << c.out.substr(0, 400);
    EXPECT_EQ(cj.value("warnings", nlohmann::json::array()).size(), 1u) << c.out.substr(0, 400);
    if (!cj.value("warnings", nlohmann::json::array()).empty()) {
      EXPECT_TRUE(contains(cj["warnings"][0].get<std::string>(), warning)) << cj["warnings"];
    }
    EXPECT_TRUE(contains(c.err, "zenith: warning: ")) << c.err;

    std::vector<std::string> att = {"attitude", path(frame), "--calib", path(frame + ".zcal"),
                                    "--json"};
    att.insert(att.end(), extra.begin(), extra.end());
    const ProcessResult a = zenith(att, frame + "_attitude");
    EXPECT_EQ(a.exit_code, 0) << a.err;
    const nlohmann::json aj = json_of(a);
    EXPECT_TRUE(aj.value("valid", false)) << a.out.substr(0, 400);
    EXPECT_EQ(aj.value("warnings", nlohmann::json::array()).size(), 1u) << a.out.substr(0, 400);
    if (!aj.value("warnings", nlohmann::json::array()).empty()) {
      EXPECT_TRUE(contains(aj["warnings"][0].get<std::string>(), warning)) << aj["warnings"];
    }
    return aj;
  }

  static TestFolder* folder_;
};

TestFolder* CliTime::folder_ = nullptr;

TEST_F(CliTime, Frames2027And2035CalibrateAndGiveAttitudeWithAWarning) {
  for (const char* frame : {"d2027.fits", "d2035.fits"}) {
    SCOPED_TRACE(frame);
    calibrate_and_attitude(frame, {}, "past the years ERFA's leap-second table is trusted for");
  }
  // The report shows the warning.
  const ProcessResult c =
      zenith({"calibrate", path("d2027.fits"), "-q", "--report", path("d2027.html")}, "report");
  ASSERT_EQ(c.exit_code, 0) << c.err;
  const std::string html = read_text(path("d2027.html"));
  EXPECT_TRUE(contains(html, "class=\"warnings\"")) << "no warnings box in the report";
  EXPECT_TRUE(contains(html, "ERFA&#39;s leap-second table") ||
              contains(html, "ERFA's leap-second table"));
}

TEST_F(CliTime, A2040FrameIsRefusedNamingTheOptionsAndAcceptedWithThem) {
  const std::vector<std::string> phrases = {"2040-01-01 is after 2035-12-31", "--tai-utc",
                                            "IERS Bulletin C", "--dut1", "IERS Bulletin A"};
  calibrate_and_attitude("d2040.fits", {"--tai-utc", "37", "--dut1", "0"},
                         "are --tai-utc and --dut1 alone");
  const ProcessResult cal = zenith({"calibrate", path("d2040.fits")}, "refused_calibrate");
  EXPECT_EQ(cal.exit_code, 2) << cal.err;
  const ProcessResult att = zenith(
      {"attitude", path("d2040.fits"), "--calib", path("d2040.fits.zcal")}, "refused_attitude");
  EXPECT_EQ(att.exit_code, 2) << att.err;
  const ProcessResult only_tai =
      zenith({"calibrate", path("d2040.fits"), "--tai-utc", "37"}, "refused_only_tai");
  EXPECT_EQ(only_tai.exit_code, 2) << only_tai.err;
  for (const std::string& phrase : phrases) {
    EXPECT_TRUE(contains(cal.err, phrase)) << phrase << "\n" << cal.err;
    EXPECT_TRUE(contains(att.err, phrase)) << phrase << "\n" << att.err;
    EXPECT_TRUE(contains(only_tai.err, phrase)) << phrase << "\n" << only_tai.err;
  }
}

// The operator's leap second (TAI - UTC 38 s, UT1 - UTC +1 s, against the 37 s and 0 the frame
// was made with) makes the same UTC one second later in TT and UT1: the sky turns by
// theta = 15.0410686" (one second of the Earth rotation angle) about the polar axis, which in
// `ned` (x north, y east, z down) is (cos phi, 0, -sin phi). For the level base facing north,
// the component about north is a roll of theta cos(phi) = 11.77" and the one about down a
// heading change of theta sin(phi) = 9.37"; the pitch stays. The same centroids and matches are
// fitted both times, so the difference is the rotation itself, not noise.
TEST_F(CliTime, AnOperatorLeapSecondTurnsTheAttitudeByTheEarthsRotationInOneSecond) {
  const nlohmann::json before =
      calibrate_and_attitude("d2040.fits", {"--tai-utc", "37", "--dut1", "0"}, "alone");
  const ProcessResult r =
      zenith({"attitude", path("d2040.fits"), "--calib", path("d2040.fits.zcal"), "--json",
              "--tai-utc", "38", "--dut1", "1"},
             "leap_second");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json after = json_of(r);
  ASSERT_TRUE(after.value("valid", false)) << r.out;
  ASSERT_EQ(after["stars_matched"], before["stars_matched"]);

  constexpr double kArcsecPerDeg = 3600.0;
  const double theta_arcsec = 2.0 * std::numbers::pi * 1.00273781191135448 / 86400.0 *
                              (180.0 / std::numbers::pi) * kArcsecPerDeg;
  const double phi = kLatDeg * std::numbers::pi / 180.0;
  const auto delta = [&](const char* key) {
    return (after[key].get<double>() - before[key].get<double>()) * kArcsecPerDeg;
  };
  const double d_heading = std::remainder(delta("heading_deg"), 360.0 * kArcsecPerDeg);
  const double d_pitch = delta("pitch_deg");
  const double d_roll = delta("roll_deg");
  std::printf(
      "leap second: heading %+.3f\" (|expected| %.3f\"), pitch %+.3f\", roll %+.3f\" "
      "(|expected| %.3f\")\n",
      d_heading, theta_arcsec * std::sin(phi), d_pitch, d_roll, theta_arcsec * std::cos(phi));
  EXPECT_NEAR(std::hypot(d_pitch, d_roll), theta_arcsec * std::cos(phi), 0.05);
  EXPECT_NEAR(std::abs(d_pitch), 0.0, 0.05);
  EXPECT_NEAR(std::abs(d_heading), theta_arcsec * std::sin(phi), 0.1);
}

TEST_F(CliTime, SimulateWarnsInItsTruthAndRefusesA2040DateWithoutTheOptions) {
  std::vector<std::string> argv = {
      "simulate",        "-o", path("s2027.fits"), "--utc", "2027-03-01T06:49:27Z", "--truth",
      path("s2027.json")};
  argv.insert(argv.end(), kSite.begin(), kSite.end());
  const ProcessResult warned = zenith(argv, "simulate_2027");
  ASSERT_EQ(warned.exit_code, 0) << warned.err;
  EXPECT_TRUE(contains(warned.err, "zenith: warning: the frame's date 2027-03-01")) << warned.err;
  const nlohmann::json truth = nlohmann::json::parse(read_text(path("s2027.json")));
  EXPECT_EQ(truth["warnings"].size(), 1u);
  EXPECT_EQ(truth["tai_minus_utc_s"], 37.0);

  argv = {"simulate", "-o", path("s2040.fits"), "--utc", "2040-01-01T10:42:01Z"};
  argv.insert(argv.end(), kSite.begin(), kSite.end());
  const ProcessResult refused = zenith(argv, "simulate_2040");
  EXPECT_EQ(refused.exit_code, 2) << refused.err;
  EXPECT_TRUE(contains(refused.err, "give --tai-utc SECONDS")) << refused.err;
  EXPECT_TRUE(contains(refused.err, "--dut1 SECONDS")) << refused.err;
}

}  // namespace
}  // namespace zenith::tools::test
