// `zenith catalog build|info|cone`, run as a program: JSON output with the promised fields,
// values that agree with the library, and clear failures on bad arguments or a bad file.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>

#include "catalog/astrometry.h"
#include "tests/tools/process_runner.h"

namespace {

constexpr double kRadPerDeg = std::numbers::pi / 180.0;

struct CliRun {
  int exit_code = -1;
  std::string output;
};

// Runs `zenith <args>` through the shell and captures stdout (and stderr when merged by args).
CliRun zenith(const std::string& args) {
  CliRun run;
  const std::string command = std::string(ZENITH_CLI) + " " + args;
  FILE* pipe = ::popen(command.c_str(), "r");
  EXPECT_NE(pipe, nullptr);
  if (pipe == nullptr) return run;
  std::array<char, 4096> buffer{};
  std::size_t n = 0;
  while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0)
    run.output.append(buffer.data(), n);
  const int status = ::pclose(pipe);
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return run;
}

std::filesystem::path temp_path(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         ("zenith_cli_" + std::to_string(::getpid()) + "_" + name);
}

TEST(CatalogCommand, InfoDescribesTheDefaultCatalog) {
  const CliRun run = zenith("catalog info --json");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const auto info = nlohmann::json::parse(run.output);
  EXPECT_EQ(info["version"], 2);  // format version 2: the blend flags (catalog/FORMAT.md)
  EXPECT_EQ(info["mag_limit"], 10.5);
  EXPECT_EQ(info["epoch_jyear"], 2000.0);
  EXPECT_GT(info["stars"].get<int>(), 580000);
  EXPECT_LE(info["bytes_per_star"].get<double>(), 12.0);
  EXPECT_TRUE(std::filesystem::exists(info["path"].get<std::string>()));
}

TEST(CatalogCommand, ConeListsStarsWithObservedAndApparentPlaces) {
  const std::string where = "--ra 101.287155 --dec -16.716116 --radius 0.5";
  const std::string when =
      " --utc 2011-12-14T16:00:00Z --lat 38.5222 --lon 121.3944 --height 50 --pressure 1013"
      " --temperature 5";
  const CliRun run = zenith("catalog cone " + where + when);
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const auto stars = nlohmann::json::parse(run.output);
  ASSERT_TRUE(stars.is_array());
  ASSERT_GT(stars.size(), 5u);
  const auto& sirius = stars[0];  // brightest first
  EXPECT_EQ(sirius["hip"], 32349);
  EXPECT_NEAR(sirius["vmag"].get<double>(), -1.45, 0.03);
  EXPECT_NEAR(sirius["ra_deg"].get<double>(), 101.287155, 1e-6);
  EXPECT_NEAR(sirius["dec_deg"].get<double>(), -16.716116, 1e-6);
  for (std::size_t i = 1; i < stars.size(); ++i) {
    EXPECT_LE(stars[i - 1]["vmag"].get<double>(), stars[i]["vmag"].get<double>());
    for (const char* key :
         {"id", "vmag", "ra_deg", "dec_deg", "az_deg", "el_deg", "ra_app_deg", "dec_app_deg"}) {
      EXPECT_TRUE(stars[i].contains(key)) << key;
    }
  }

  // The same place from the library.
  using namespace zenith::catalog;
  ObservingConditions c;
  c.utc = *parse_utc_iso8601("2011-12-14T16:00:00Z");
  c.site = {38.5222 * kRadPerDeg, 121.3944 * kRadPerDeg, 50.0};
  c.weather.pressure_hpa = 1013.0;
  c.weather.temperature_c = 5.0;
  ObservedPlaceContext context;
  ASSERT_TRUE(context.init(c).ok());
  CatalogStar star;
  star.ra_rad = sirius["ra_deg"].get<double>() * kRadPerDeg;
  star.dec_rad = sirius["dec_deg"].get<double>() * kRadPerDeg;
  star.has_proper_motion = true;
  star.pm_ra_cosdec_mas_per_yr = sirius["pm_ra_cosdec_mas_yr"].get<double>();
  star.pm_dec_mas_per_yr = sirius["pm_dec_mas_yr"].get<double>();
  star.parallax_mas = sirius["parallax_mas"].get<double>();
  auto observed = context.observed(star);
  auto apparent = context.apparent(star);
  ASSERT_TRUE(observed.ok() && apparent.ok());
  EXPECT_GT(observed->elevation_rad, 0.0);
  EXPECT_NEAR(sirius["el_deg"].get<double>(), observed->elevation_rad / kRadPerDeg, 1e-9);
  EXPECT_NEAR(sirius["az_deg"].get<double>(), observed->azimuth_rad / kRadPerDeg, 1e-9);
  EXPECT_NEAR(sirius["ra_app_deg"].get<double>(), apparent->ra_rad / kRadPerDeg, 1e-9);
  EXPECT_NEAR(sirius["dec_app_deg"].get<double>(), apparent->dec_rad / kRadPerDeg, 1e-9);

  const CliRun plain = zenith("catalog cone " + where);
  ASSERT_EQ(plain.exit_code, 0);
  const auto plain_stars = nlohmann::json::parse(plain.output);
  ASSERT_EQ(plain_stars.size(), stars.size());
  EXPECT_FALSE(plain_stars[0].contains("az_deg"));

  const CliRun limited = zenith("catalog cone " + where + " --max 3 2>/dev/null");
  ASSERT_EQ(limited.exit_code, 0);
  EXPECT_EQ(nlohmann::json::parse(limited.output).size(), 3u);
}

// The seed paper's Table 1, row 2 (its J2000 place) is HIP 7572: `cone --json` and the compact
// output name it so, beside the catalog id; a named bright star has its name.
TEST(CatalogCommand, ConeShowsDesignationsAndNames) {
  const CliRun seed = zenith("catalog cone --ra 24.38359 --dec 38.51619 --radius 0.0003 --json");
  ASSERT_EQ(seed.exit_code, 0) << seed.output;
  const auto row2 = nlohmann::json::parse(seed.output);
  ASSERT_EQ(row2.size(), 1u) << row2.dump();
  EXPECT_EQ(row2[0]["designation"], "HIP 7572");
  EXPECT_EQ(row2[0]["hip"], 7572);
  EXPECT_TRUE(row2[0]["name"].is_null());
  EXPECT_TRUE(row2[0]["id"].is_number());
  const CliRun compact = zenith("catalog cone --ra 24.38359 --dec 38.51619 --radius 0.0003");
  EXPECT_NE(compact.output.find("\"designation\":\"HIP 7572\""), std::string::npos)
      << compact.output;

  const CliRun bright = zenith("catalog cone --ra 101.287155 --dec -16.716116 --radius 0.5 --json");
  ASSERT_EQ(bright.exit_code, 0);
  const auto stars = nlohmann::json::parse(bright.output);
  EXPECT_EQ(stars[0]["designation"], "HIP 32349");
  EXPECT_EQ(stars[0]["name"], "Sirius");
  // Tycho-2 stars without a HIP number are named by their J2000 place.
  bool tycho_seen = false;
  for (const auto& star : stars) {
    if (!star["hip"].is_null()) continue;
    tycho_seen = true;
    EXPECT_EQ(star["designation"].get<std::string>().size(), 16u) << star.dump();
    EXPECT_EQ(star["designation"].get<std::string>().substr(0, 4), "J064") << star.dump();
  }
  EXPECT_TRUE(tycho_seen);
}

// Without its designation file (or with one of another build) the catalog still works: a
// warning says what is missing and what to do, and stars keep their HIP designations.
TEST(CatalogCommand, AMissingDesignationFileIsAWarning) {
  const auto info = nlohmann::json::parse(zenith("catalog info --json").output);
  const auto dir = temp_path("designations");
  std::filesystem::create_directories(dir);
  const auto catalog = dir / "stars.zcat";
  std::filesystem::create_symlink(info["path"].get<std::string>(), catalog);
  const std::string cone =
      "catalog cone --ra 24.38359 --dec 38.51619 --radius 0.0003 --json --catalog " +
      catalog.string() + " 2>" + (dir / "stderr.txt").string();
  const auto read_stderr = [&dir] {
    std::ifstream in(dir / "stderr.txt");
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  };
  const CliRun missing = zenith(cone);
  ASSERT_EQ(missing.exit_code, 0) << read_stderr();
  EXPECT_EQ(nlohmann::json::parse(missing.output)[0]["designation"], "HIP 7572");
  std::string warning = read_stderr();
  for (const char* part :
       {"warning: no star names", "stars.designations.tsv: cannot open", "zenith catalog build"}) {
    EXPECT_NE(warning.find(part), std::string::npos) << part << "\n" << warning;
  }

  {
    std::ofstream stale(dir / "stars.designations.tsv");
    stale << "# zenith star designations 1\n# catalog_payload_crc32c 00000000\n";
  }
  const CliRun other_build = zenith(cone);
  ASSERT_EQ(other_build.exit_code, 0);
  EXPECT_EQ(nlohmann::json::parse(other_build.output)[0]["designation"], "HIP 7572");
  warning = read_stderr();
  EXPECT_NE(warning.find("made for another catalog build"), std::string::npos) << warning;
  std::filesystem::remove_all(dir);
}

TEST(CatalogCommand, BuildWritesACatalogThatInfoReads) {
  const auto file = temp_path("bright.zcat");
  const CliRun build = zenith("catalog build --mag-limit 4.0 --json -o " + file.string());
  ASSERT_EQ(build.exit_code, 0) << build.output;
  const auto report = nlohmann::json::parse(build.output);
  EXPECT_EQ(report["files"].size(), 4u);
  EXPECT_EQ(report["files"][0]["stars"], 4979);
  const CliRun info = zenith("catalog info --json --catalog " + file.string());
  ASSERT_EQ(info.exit_code, 0) << info.output;
  const auto described = nlohmann::json::parse(info.output);
  EXPECT_EQ(described["stars"], report["stars"]);
  EXPECT_EQ(described["mag_limit"], 4.0);
  EXPECT_EQ(described["size_bytes"], std::filesystem::file_size(file));
  EXPECT_GT(described["stars"].get<int>(), 400);
  EXPECT_LT(described["stars"].get<int>(), 1000);
  // The designation file beside it, found by `cone --catalog`.
  const auto designations = temp_path("bright.designations.tsv");
  EXPECT_EQ(report["designations"], designations.string());
  EXPECT_GT(report["named_stars"].get<int>(), 100);
  const CliRun cone = zenith(
      "catalog cone --ra 279.234735 --dec 38.783692 --radius 0.1 --json "
      "--catalog " +
      file.string() + " 2>&1");
  ASSERT_EQ(cone.exit_code, 0) << cone.output;
  EXPECT_EQ(nlohmann::json::parse(cone.output)[0]["name"], "Vega");
  std::filesystem::remove(file);
  std::filesystem::remove(designations);
}

// Progress on a terminal (stderr), none with --quiet or when stderr is not a terminal.
TEST(CatalogCommand, BuildShowsProgressOnATerminalOnly) {
  const auto file = temp_path("progress.zcat");
  const std::string cli = ZENITH_CLI;
  const auto shown = zenith::tools::test::run_on_terminal(
      {cli, "catalog", "build", "--mag-limit", "3", "-o", file.string()});
  ASSERT_EQ(shown.exit_code, 0) << shown.out;
  for (const char* part : {"\r\033[Kcatalog build: reading stars_0_0v0_8.cat (0/5 files), 0 "
                           "stars so far, 0%",
                           "reading hip_pm.dat (4/5 files)", "encoding (5/5 files)", "83%"}) {
    EXPECT_NE(shown.out.find(part), std::string::npos) << part << "\n" << shown.out;
  }
  const auto quiet = zenith::tools::test::run_on_terminal(
      {cli, "catalog", "build", "--quiet", "--mag-limit", "3", "-o", file.string()});
  ASSERT_EQ(quiet.exit_code, 0);
  EXPECT_EQ(quiet.out.find("catalog build:"), std::string::npos) << quiet.out;
  const CliRun piped = zenith("catalog build --mag-limit 3 -o " + file.string() + " 2>&1");
  ASSERT_EQ(piped.exit_code, 0);
  EXPECT_EQ(piped.output.find("catalog build:"), std::string::npos) << piped.output;
  std::filesystem::remove(file);
  std::filesystem::remove(temp_path("progress.designations.tsv"));
}

TEST(CatalogCommand, BadArgumentsAndBadFilesFailClearly) {
  EXPECT_EQ(zenith("catalog cone --dec 10 --radius 1 2>&1").exit_code, 2);  // no --ra
  const CliRun bad_time =
      zenith("catalog cone --ra 10 --dec 10 --radius 1 --utc 2011-12-14 --lat 1 --lon 2 2>&1");
  EXPECT_EQ(bad_time.exit_code, 2);
  EXPECT_NE(bad_time.output.find("ISO 8601"), std::string::npos) << bad_time.output;
  const CliRun half_site = zenith("catalog cone --ra 10 --dec 10 --radius 1 --lat 1 2>&1");
  EXPECT_EQ(half_site.exit_code, 2);
  EXPECT_NE(half_site.output.find("--utc"), std::string::npos) << half_site.output;
  const CliRun bad_lat = zenith(
      "catalog cone --ra 10 --dec 10 --radius 1 --utc 2011-12-14T00:00:00Z --lat 95 --lon 2 2>&1");
  EXPECT_EQ(bad_lat.exit_code, 2);
  EXPECT_NE(bad_lat.output.find("--lat"), std::string::npos) << bad_lat.output;

  const auto file = temp_path("corrupt.zcat");
  {
    std::ofstream out(file, std::ios::binary);
    out << "Not a catalog at all, but long enough to pass the size check of the header.....";
  }
  const CliRun corrupt = zenith("catalog info --catalog " + file.string() + " 2>&1");
  EXPECT_EQ(corrupt.exit_code, 3);
  EXPECT_NE(corrupt.output.find("magic"), std::string::npos) << corrupt.output;
  std::filesystem::remove(file);
  const CliRun missing = zenith("catalog info --catalog /nonexistent/x.zcat 2>&1");
  EXPECT_EQ(missing.exit_code, 3);
}

}  // namespace
