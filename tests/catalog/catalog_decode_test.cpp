// Decoding the real data: the Stellarium files read as star-data.md describes them, known stars
// where Hipparcos puts them, every HIP star of the built catalog within 1 mas of its source,
// and the build deterministic and within 12 bytes per star.
#include <gtest/gtest.h>

#include <map>

#include "catalog_test_support.h"
#include "tools/catalog_builder/catalog_builder.h"

namespace zenith::catalog::test {
namespace {

using tools::SourceStar;

// star-data.md's table: file, record type, level, stars, V range.
TEST(StellariumFiles, CountsAndLevelsMatchStarDataTable) {
  struct Expected {
    const char* name;
    std::uint32_t type, level, stars;
    double v_lo, v_hi;
  };
  const Expected expected[] = {{"stars_0_0v0_8.cat", 0, 0, 4979, -1.45, 5.95},
                               {"stars_1_0v0_8.cat", 0, 1, 21806, 6.0, 7.45},
                               {"stars_2_0v0_8.cat", 0, 2, 150826, 7.5, 9.0},
                               {"stars_3_1v0_4.cat", 1, 3, 425807, 9.0, 10.45}};
  for (const Expected& e : expected) {
    std::vector<SourceStar> stars;
    const auto info =
        tools::read_star_file(std::string(ZENITH_STELLARIUM_DIR) + "/" + e.name, stars);
    EXPECT_EQ(info.type, e.type) << e.name;
    EXPECT_EQ(info.level, e.level) << e.name;
    EXPECT_EQ(info.stars, e.stars) << e.name;
    EXPECT_EQ(stars.size(), e.stars) << e.name;
    EXPECT_NEAR(info.vmag_min, e.v_lo, 0.01) << e.name;
    // stars_2 also holds fainter HIP stars, so only its lower end is fixed.
    if (e.level != 2) {
      EXPECT_NEAR(info.vmag_max, e.v_hi, 0.01) << e.name;
    }
  }
}

const CatalogStar* find_hip(std::span<const CatalogStar> stars, std::uint32_t hip) {
  for (const CatalogStar& s : stars) {
    if (s.hip == hip) return &s;
  }
  return nullptr;
}

// Sirius and Vega at star-data.md's checked values (6 decimals of a degree, so the comparison
// allows the 1.8 mas of that rounding plus our 1 mas), with Hipparcos' proper motions and
// parallaxes from hip_pm.dat and the Star1 records; the seed's nine HIP stars at its table's
// J2000 places (5 decimals; docs/calibration-method.md: within 0.05" of Stellarium; 0.06" here).
TEST(CatalogDecode, KnownStarsWhereHipparcosPutsThem) {
  const CatalogView view = default_catalog();
  struct Known {
    std::uint32_t hip;
    double ra_deg, dec_deg, rounding_mas;
  };
  const Known known[] = {{32349, 101.287155, -16.716116, 1.8}, {91262, 279.234735, 38.783692, 1.8},
                         {7572, 24.38359, 38.51619, 60.0},     {7095, 22.85963, 38.76712, 60.0},
                         {7033, 22.65236, 38.77939, 60.0},     {7331, 23.59944, 38.84573, 60.0},
                         {7631, 24.58269, 39.35488, 60.0},     {7074, 22.78832, 39.39026, 60.0},
                         {7064, 22.76031, 39.49461, 60.0},     {7325, 23.58251, 39.63954, 60.0},
                         {6782, 21.80973, 39.65436, 60.0}};
  std::vector<CatalogStar> found(16);
  for (const Known& k : known) {
    const Eigen::Vector3d dir = unit_from_ra_dec(k.ra_deg * kRadPerDeg, k.dec_deg * kRadPerDeg);
    auto result = view.cone_search(dir, 1.0 / 3600.0 * kRadPerDeg, found);
    ASSERT_TRUE(result.ok());
    const CatalogStar* star = find_hip(std::span(found).first(result->count), k.hip);
    ASSERT_NE(star, nullptr) << "HIP " << k.hip;
    const double error_mas = angle_rad(dir_icrs(*star), unit_from_ra_dec(k.ra_deg * kRadPerDeg,
                                                                         k.dec_deg * kRadPerDeg)) *
                             kMasPerRad;
    EXPECT_LE(error_mas, k.rounding_mas + 1.0) << "HIP " << k.hip;
    EXPECT_EQ(star->epoch_jyear, 2000.0);
  }
  std::vector<CatalogStar> sirius(4);
  auto result = view.cone_search(unit_from_ra_dec(101.287155 * kRadPerDeg, -16.716116 * kRadPerDeg),
                                 1e-5, sirius);
  ASSERT_TRUE(result.ok());
  const CatalogStar* s = find_hip(std::span(sirius).first(result->count), 32349);
  ASSERT_NE(s, nullptr);
  EXPECT_NEAR(s->vmag, -1.45, 0.025);
  EXPECT_TRUE(s->has_proper_motion);
  EXPECT_NEAR(s->pm_ra_cosdec_mas_per_yr, -546.01, 0.005);
  EXPECT_NEAR(s->pm_dec_mas_per_yr, -1223.07, 0.005);
  EXPECT_NEAR(s->parallax_mas, 379.21, 0.005);
  auto vega_result = view.cone_search(
      unit_from_ra_dec(279.234735 * kRadPerDeg, 38.783692 * kRadPerDeg), 1e-5, sirius);
  ASSERT_TRUE(vega_result.ok());
  const CatalogStar* vega = find_hip(std::span(sirius).first(vega_result->count), 91262);
  ASSERT_NE(vega, nullptr);
  // Hipparcos: (200.94, 286.23) mas/yr, not the (93, 342) the Stellarium records would give.
  EXPECT_NEAR(vega->pm_ra_cosdec_mas_per_yr, 200.94, 0.005);
  EXPECT_NEAR(vega->pm_dec_mas_per_yr, 286.23, 0.005);
  EXPECT_NEAR(vega->vmag, 0.03, 0.05);
}

// Builds the catalog in this process and checks it against the build-time file (made by a
// separate run of the builder program) byte for byte, and every HIP star of it against its
// own double-precision source record.
TEST(CatalogBuild, DeterministicAndEveryHipStarWithinOneMas) {
  tools::BuildOptions options;
  options.stellarium_dir = ZENITH_STELLARIUM_DIR;
  tools::BuildReport report;
  const std::vector<std::byte> image = tools::build_catalog(options, report);
  ASSERT_EQ(image.size(), default_catalog_image().size());
  EXPECT_TRUE(image == default_catalog_image());

  EXPECT_EQ(report.stars_read, 4979u + 21806u + 150826u + 425807u);
  // docs/star-data.md: about 592 000 distinct stars once repeated HIP numbers are merged.
  const std::size_t distinct = report.stars_read - report.hip_repeats_dropped;
  EXPECT_NEAR(static_cast<double>(distinct), 592000.0, 3000.0);
  std::printf(
      "read %zu, HIP repeats dropped %zu, fainter than 10.5 dropped %zu, written %zu, "
      "HIP %zu, with proper motion %zu, with parallax %zu\n",
      report.stars_read, report.hip_repeats_dropped, report.fainter_dropped, report.stars_written,
      report.hip_stars, report.with_proper_motion, report.with_parallax);

  auto view = CatalogView::open(image);
  ASSERT_TRUE(view.ok());
  const double bytes_per_star =
      static_cast<double>(image.size()) / static_cast<double>(view->size());
  std::printf("catalog: %zu bytes, %u stars, %.3f bytes per star\n", image.size(), view->size(),
              bytes_per_star);
  EXPECT_LE(bytes_per_star, 12.0);
  EXPECT_EQ(view->size(), report.stars_written);

  std::map<std::uint32_t, SourceStar> source_by_hip;
  for (const std::string& name : tools::default_star_file_names()) {
    std::vector<SourceStar> stars;
    tools::read_star_file(std::string(ZENITH_STELLARIUM_DIR) + "/" + name, stars);
    for (const SourceStar& s : stars) {
      if (s.hip == 0) continue;
      auto [it, inserted] = source_by_hip.try_emplace(s.hip, s);
      if (!inserted && s.vmag < it->second.vmag) it->second = s;
    }
  }
  double worst_mas = 0.0;
  double worst_vmag = 0.0;
  std::size_t hip_checked = 0;
  for (std::uint32_t id = 0; id < view->size(); ++id) {
    const CatalogStar star = *view->star(id);
    if (star.hip == 0) continue;
    const auto it = source_by_hip.find(star.hip);
    ASSERT_NE(it, source_by_hip.end()) << star.hip;
    worst_mas = std::max(
        worst_mas,
        angle_rad(dir_icrs(star), unit_from_ra_dec(it->second.ra_rad, it->second.dec_rad)) *
            kMasPerRad);
    worst_vmag = std::max(worst_vmag, std::abs(star.vmag - it->second.vmag));
    ++hip_checked;
  }
  std::printf("%zu HIP stars: worst position error %.3f mas, worst V error %.3f mag\n", hip_checked,
              worst_mas, worst_vmag);
  EXPECT_EQ(hip_checked, report.hip_stars);
  EXPECT_LE(worst_mas, 1.0);
  EXPECT_LE(worst_vmag, 0.025 + 1e-9);
}

}  // namespace
}  // namespace zenith::catalog::test
