// The designation file beside the default catalog (catalog/FORMAT.md): the seed paper's HIP
// stars and named bright stars by their catalog id, J2000-place names for Tycho-2 stars, and
// refusals of a file that belongs to another catalog build or says another HIP number.
#include "tools/catalog_builder/designations.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <stdexcept>
#include <string>
#include <vector>

#include "catalog/catalog.h"
#include "tests/catalog/catalog_test_support.h"

namespace zenith::catalog::test {
namespace {

using tools::designation_of;
using tools::StarDesignations;

std::filesystem::path default_designation_file() {
  return tools::designation_path_for(ZENITH_DEFAULT_CATALOG);
}

// The brightest star within 1" of (ra, dec) in the default catalog.
CatalogStar star_at(const CatalogView& view, double ra_deg, double dec_deg) {
  std::vector<CatalogStar> found(8);
  const auto result = view.cone_search(unit_from_ra_dec(ra_deg * kRadPerDeg, dec_deg * kRadPerDeg),
                                       1.0 / 3600.0 * kRadPerDeg, found);
  EXPECT_TRUE(result.ok() && result->count > 0) << ra_deg << " " << dec_deg;
  return result.ok() && result->count > 0 ? found[0] : CatalogStar{};
}

std::string expect_throw_message(const std::filesystem::path& path, const CatalogView& view) {
  try {
    (void)StarDesignations::read(path, view);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  ADD_FAILURE() << path << " was accepted";
  return "";
}

TEST(Designations, TheDefaultFileNamesTheSeedStarsAndTheBrightOnes) {
  const CatalogView view = default_catalog();
  const StarDesignations designations = StarDesignations::read(default_designation_file(), view);

  // The seed paper's Table 1, row 2 (J2000 place of the table) is HIP 7572: no proper name.
  const CatalogStar row2 = star_at(view, 24.38359, 38.51619);
  EXPECT_EQ(row2.hip, 7572u);
  EXPECT_EQ(designation_of(row2), "HIP 7572");
  EXPECT_EQ(designations.name_of(row2.id), "");
  // Row 1 is a Tycho-2 star without a HIP number: named by its J2000 place.
  const CatalogStar row1 = star_at(view, 24.21071, 38.45335);
  EXPECT_EQ(row1.hip, 0u);
  EXPECT_EQ(designation_of(row1).substr(0, 14), "J013650.5+3827") << designation_of(row1);

  const CatalogStar sirius = star_at(view, 101.287155, -16.716116);
  EXPECT_EQ(designation_of(sirius), "HIP 32349");
  EXPECT_EQ(designations.name_of(sirius.id), "Sirius");
  const CatalogStar vega = star_at(view, 279.234735, 38.783692);
  EXPECT_EQ(designations.name_of(vega.id), "Vega");

  // Every HIP star has a line; about 660 have names (catalog/FORMAT.md).
  std::ifstream in(default_designation_file());
  std::size_t lines = 0, named = 0;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    ++lines;
    if (line.back() != '\t') ++named;
  }
  std::size_t hip_stars = 0;
  for (std::uint32_t id = 0; id < view.size(); ++id) hip_stars += view.star(id)->hip != 0;
  EXPECT_EQ(lines, hip_stars);
  EXPECT_GT(named, 600u);
  EXPECT_LT(named, 700u);
}

TEST(Designations, TychoStarsAreNamedByTheirTruncatedJ2000Place) {
  CatalogStar star;
  star.ra_rad = 101.287155 * kRadPerDeg;   // 6h45m08.917s
  star.dec_rad = -16.716116 * kRadPerDeg;  // -16 deg 42' 58.02"
  EXPECT_EQ(designation_of(star), "J064508.9-164258");
  star.ra_rad = 0.0;
  star.dec_rad = -0.5 / 3600.0 * kRadPerDeg;  // south of the equator by less than 1"
  EXPECT_EQ(designation_of(star), "J000000.0-000000");
  star.ra_rad = (360.0 - 0.01 / 3600.0) * kRadPerDeg;  // truncated, never rounded up to 24h
  star.dec_rad = 89.9999 * kRadPerDeg;
  EXPECT_EQ(designation_of(star), "J235959.9+895959");
  const std::regex pattern("J[0-9]{6}\\.[0-9][+-][0-9]{6}");
  EXPECT_TRUE(std::regex_match(designation_of(star), pattern));
  star.hip = 7572;
  EXPECT_EQ(designation_of(star), "HIP 7572");
}

TEST(Designations, AFileOfAnotherBuildOrWithAWrongHipNumberIsRefused) {
  const CatalogView view = default_catalog();
  const auto dir = std::filesystem::temp_directory_path() /
                   ("zenith_designations_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::ifstream original(default_designation_file());
  std::vector<std::string> lines;
  for (std::string line; std::getline(original, line);) lines.push_back(line);
  ASSERT_GT(lines.size(), 4u);
  const auto write = [&](const std::string& name, const std::vector<std::string>& content) {
    std::ofstream out(dir / name);
    for (const std::string& line : content) out << line << "\n";
    return dir / name;
  };

  std::vector<std::string> stale = lines;
  stale[1] = "# catalog_payload_crc32c 00000000";
  EXPECT_NE(expect_throw_message(write("stale.tsv", stale), view).find("another catalog build"),
            std::string::npos);

  std::vector<std::string> wrong_hip = lines;
  const std::string id = wrong_hip[3].substr(0, wrong_hip[3].find('\t'));
  wrong_hip[3] = id + "\t999999\t";
  const std::string message = expect_throw_message(write("wrong_hip.tsv", wrong_hip), view);
  EXPECT_NE(message.find("line 4: star " + id + " of the catalog is not HIP 999999"),
            std::string::npos)
      << message;

  EXPECT_NE(expect_throw_message(write("other.tsv", {"id\thip\tname"}), view)
                .find("not a designation file"),
            std::string::npos);
  EXPECT_NE(expect_throw_message(dir / "missing.tsv", view).find("cannot open"), std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST(Designations, StarNamesKeepTheFirstNameOfEachHipNumber) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("zenith_star_names_" + std::to_string(::getpid()) + ".fab");
  {
    std::ofstream out(path);
    out << "# star names by constellation\n"
           "   677|_(\"Alpheratz\") 1,2,5\n"
           "   677|_(\"Sirrah\") 23,37\n"
           "108917|_(\"Al Kurhah\") \n";
  }
  const auto names = tools::read_star_names(path);
  ASSERT_EQ(names.size(), 2u);
  EXPECT_EQ(names.at(677), "Alpheratz");
  EXPECT_EQ(names.at(108917), "Al Kurhah");
  {
    std::ofstream out(path, std::ios::app);
    out << "Vega without a number\n";
  }
  EXPECT_THROW(tools::read_star_names(path), std::runtime_error);
  std::filesystem::remove(path);

  // The installed sky culture, as the builder reads it.
  const auto installed =
      tools::read_star_names(tools::default_star_names_path(ZENITH_STELLARIUM_DIR));
  EXPECT_EQ(installed.at(32349), "Sirius");
  EXPECT_EQ(installed.at(91262), "Vega");
}

}  // namespace
}  // namespace zenith::catalog::test
