// The pattern database format: a small database built by the builder from a small catalog files
// every pattern where the solver's key finds it, names stars of that catalog, builds the same
// bytes twice; the reader refuses every truncation, random byte flips, and structural damage
// hidden behind recomputed CRCs. Under ASan this also shows the reader stays inside the image.
// The default database the build made is checked against the default catalog. The key itself
// against a hand-worked one (not the builder's calls): a known pattern, and scaled and noisy
// copies of it in the bucket the solver probes.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <optional>
#include <random>

#include "calib/crc32c.h"
#include "catalog/catalog_format.h"
#include "catalog/lost_in_space/lost_in_space.h"
#include "catalog/lost_in_space/pattern_database.h"
#include "catalog/lost_in_space/pattern_format.h"
#include "catalog_test_support.h"
#include "tools/catalog_builder/catalog_builder.h"
#include "tools/pattern_builder/pattern_builder.h"

namespace zenith::catalog::test {
namespace {

namespace fmt = format;
namespace pf = pattern_format;

// 400 stars within 4 deg of one direction and a coarse lattice, so the database stays small
// (a few kB) and every truncation can be tried.
struct SmallDatabase {
  std::vector<std::byte> catalog_image;
  CatalogView catalog;
  tools::PatternBuildOptions options;
  std::vector<std::byte> image;
};

tools::PatternBuildOptions small_options() {
  tools::PatternBuildOptions o;
  o.cell_spacing_deg = 2.0;
  o.cell_radius_deg = 1.5;
  o.stars_per_cell = 5;
  o.min_edge_deg = 0.2;
  o.max_edge_deg = 3.0;
  o.ratio_bins = 16;
  return o;
}

const SmallDatabase& small_database() {
  static const SmallDatabase db = [] {
    SmallDatabase d;
    std::mt19937 rng(17);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<tools::SourceStar> stars;
    for (int i = 0; i < 400; ++i) {
      tools::SourceStar s;
      s.ra_rad = (40.0 + 8.0 * (u(rng) - 0.5)) * kRadPerDeg;
      s.dec_rad = (20.0 + 8.0 * (u(rng) - 0.5)) * kRadPerDeg;
      s.vmag = 4.0 + 6.0 * u(rng);
      stars.push_back(s);
    }
    tools::BuildReport report;
    d.catalog_image = tools::encode_catalog(stars, {}, 10.5, 6, report);
    d.catalog = *CatalogView::open(d.catalog_image);
    d.options = small_options();
    tools::PatternBuildReport pattern_report;
    d.image = tools::build_pattern_database(d.catalog, d.options, pattern_report);
    return d;
  }();
  return db;
}

TEST(SmallPatternDatabase, FilesEveryPatternUnderItsKey) {
  const SmallDatabase& d = small_database();
  auto view = PatternDatabaseView::open(d.image);
  ASSERT_TRUE(view.ok()) << to_string(view.error());
  const PatternDatabaseInfo& info = view->info();
  ASSERT_GT(info.pattern_count, 50u);
  EXPECT_EQ(info.ratio_bins, d.options.ratio_bins);
  EXPECT_EQ(info.stars_per_cell, d.options.stars_per_cell);
  EXPECT_EQ(info.catalog_payload_crc32c, d.catalog.info().payload_crc32c);
  EXPECT_EQ(info.catalog_star_count, d.catalog.size());
  EXPECT_NEAR(info.max_edge_rad, d.options.max_edge_deg * kRadPerDeg, 1e-9);
  EXPECT_NEAR(info.min_edge_rad, d.options.min_edge_deg * kRadPerDeg, 1e-9);
  EXPECT_NEAR(info.cell_radius_rad, d.options.cell_radius_deg * kRadPerDeg, 1e-9);
  EXPECT_EQ(info.size_bytes, d.image.size());

  // Pattern stars are the catalog's stars at float precision (a few mas).
  for (std::uint32_t s = 0; s < info.star_count; ++s) {
    const PatternStar star = view->star(s);
    auto catalog_star = d.catalog.star(star.catalog_id);
    ASSERT_TRUE(catalog_star.ok());
    EXPECT_LT(
        angle_rad(star.dir_icrs.cast<double>().normalized(), dir_icrs(*catalog_star)) * kMasPerRad,
        30.0);
  }
  // The key the solver computes from a pattern's stars leads to the pattern's bucket, and the
  // fingerprint and sub-bins match; every pattern is within the edge limits.
  const double max_chord = 2.0 * std::sin(0.5 * info.max_edge_rad);
  const double min_chord = 2.0 * std::sin(0.5 * info.min_edge_rad);
  for (std::uint32_t b = 0; b < info.bucket_count; ++b) {
    const auto range = view->bucket(b);
    for (std::uint32_t p = range.first; p < range.last; ++p) {
      std::array<Eigen::Vector3d, 4> dirs;
      const std::array<std::uint32_t, 4> stars = view->pattern(p);
      for (int j = 0; j < 4; ++j) dirs[j] = view->star(stars[j]).dir_icrs.cast<double>();
      const pf::PatternGeometry g = pf::geometry_of(pf::chords(dirs));
      std::array<std::uint32_t, pf::kRatios> bins{};
      for (int r = 0; r < pf::kRatios; ++r) bins[r] = pf::ratio_bin(g.ratios[r], info.ratio_bins);
      const std::uint64_t hash = pf::hash_key(pf::pattern_key(bins));
      EXPECT_EQ(pf::bucket_of(hash, info.bucket_count), b);
      EXPECT_EQ(pf::fingerprint_of(hash), view->fingerprint(p));
      EXPECT_EQ(pf::sub_bins_of(g.ratios, info.ratio_bins), view->sub_bins(p));
      EXPECT_LE(g.largest_chord(), max_chord * (1.0 + 1e-6));
      EXPECT_GE(g.largest_chord(), min_chord * (1.0 - 1e-6));
    }
  }
}

// A known 4-star pattern and its key worked out from the key's definition (FORMAT.md,
// "Patterns and their key") in Python, not with this code: the stars are the points (x, y) rad
// of the tangent plane at the z axis, d = (x, y, 1) / sqrt(x^2 + y^2 + 1):
//   A (0, 0), B (0.020, 0), C (0.005, 0.012), D (0.016, 0.021).
// Chords |d_a - d_b|: AB 0.019997000774766, AC 0.012999176214911, AD 0.026393860171478,
//   BC 0.019206293738118, BD 0.021371182696936, CD 0.014207144090227.
// Sorted, over the largest (AD): r_1..r_5 = AC/AD 0.492507580568, CD/AD 0.538274583480,
//   BC/AD 0.727680362529, AB/AD 0.757638353952, BD/AD 0.809702808081.
// B = 64 bins (the default database's): r B = 31.52, 34.45, 46.57, 48.49, 51.82, so the bins
//   are 31, 34, 46, 48, 51, each ratio at least 0.18 bin from a bin edge;
//   key = 31 | 34 << 8 | 46 << 16 | 48 << 24 | 51 << 32 = 0x33302e221f;
//   hash = SplitMix64 finaliser of key + 0x9E3779B97F4A7C15 = 0xe34252bae6ddb2fd;
//   bucket among 2^21 (the default database's count) = hash & 0x1fffff = 0x1db2fd = 1946365;
//   fingerprint = hash >> 56 = 0xe3 = 227;
//   quarters floor(4 r B) mod 4 of r_1..r_4 = 2, 1, 2, 1: sub-bins 2 | 1 << 2 | 2 << 4 | 1 << 6
//   = 102.
constexpr std::array<std::array<double, 2>, 4> kKnownPatternPlaneRad = {
    {{0.0, 0.0}, {0.020, 0.0}, {0.005, 0.012}, {0.016, 0.021}}};
constexpr std::uint32_t kKnownPatternBins = 64;
constexpr std::array<std::uint32_t, pf::kRatios> kKnownPatternKeyBins = {31, 34, 46, 48, 51};

// The pattern's stars with the tangent plane scaled by `scale` (a focal length error) and each
// point moved by `offsets_rad`, turned by `rotation` (elsewhere on the sky, any roll).
std::array<Eigen::Vector3d, 4> known_pattern(double scale,
                                             const std::array<Eigen::Vector2d, 4>& offsets_rad,
                                             const Eigen::Matrix3d& rotation) {
  std::array<Eigen::Vector3d, 4> dirs;
  for (int j = 0; j < 4; ++j) {
    const Eigen::Vector2d p =
        scale * Eigen::Vector2d(kKnownPatternPlaneRad[j][0], kKnownPatternPlaneRad[j][1]) +
        offsets_rad[j];
    dirs[j] = rotation * Eigen::Vector3d(p.x(), p.y(), 1.0).normalized();
  }
  return dirs;
}

TEST(PatternKey, AKnownPatternHasItsHandWorkedKey) {
  std::array<Eigen::Vector2d, 4> no_offsets;
  no_offsets.fill(Eigen::Vector2d::Zero());
  const std::array<Eigen::Vector3d, 4> dirs =
      known_pattern(1.0, no_offsets, Eigen::Matrix3d::Identity());
  const std::array<double, pf::kEdges> c = pf::chords(dirs);
  const std::array<double, pf::kEdges> expected_chords = {
      0.019997000774766, 0.012999176214911, 0.026393860171478,
      0.019206293738118, 0.021371182696936, 0.014207144090227};  // AB AC AD BC BD CD
  for (int e = 0; e < pf::kEdges; ++e) EXPECT_NEAR(c[e], expected_chords[e], 1e-15) << e;
  const pf::PatternGeometry g = pf::geometry_of(c);
  const std::array<double, pf::kRatios> expected_ratios = {
      0.492507580568, 0.538274583480, 0.727680362529, 0.757638353952, 0.809702808081};
  std::array<std::uint32_t, pf::kRatios> bins{};
  for (int r = 0; r < pf::kRatios; ++r) {
    EXPECT_NEAR(g.ratios[r], expected_ratios[r], 1e-12) << r;
    bins[r] = pf::ratio_bin(g.ratios[r], kKnownPatternBins);
  }
  EXPECT_EQ(bins, kKnownPatternKeyBins);
  EXPECT_EQ(pf::pattern_key(bins), 0x33302e221full);
  const std::uint64_t hash = pf::hash_key(pf::pattern_key(bins));
  EXPECT_EQ(hash, 0xe34252bae6ddb2fdull);
  EXPECT_EQ(pf::bucket_of(hash, 1u << 21), 1946365u);
  EXPECT_EQ(pf::fingerprint_of(hash), 227u);
  EXPECT_EQ(pf::sub_bins_of(g.ratios, kKnownPatternBins), 102u);
}

// Copies of the known pattern as a frame shows it: anywhere on the sky at any roll, the focal
// length off by up to 1 % (the solver's focal tolerance) and each star moved by up to 0.5 px.
// Scale alone keeps the key (the ratios are scale-invariant). With the displacement each chord
// changes by at most 1 px, so each ratio by at most 1 px (1 + r) / (largest chord - 1 px),
// inside the solver's tolerance of 1.5 px (1 + r) / largest chord (README, step 2): the bins it
// probes, from bin(r - tolerance) to bin(r + tolerance) for every ratio, always hold the known
// key, whose bucket is then scanned.
TEST(PatternKey, ScaledAndNoisyCopiesLandInAProbedBucket) {
  const IdentificationCamera camera;
  const double rad_per_px = 1.0 / std::min(camera.focal_x_px, camera.focal_y_px);
  const LostInSpaceConfig config;
  std::mt19937_64 rng(18);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int same_key = 0, neighbouring_key = 0;
  constexpr int kCopies = 500;
  for (int copy = 0; copy < kCopies; ++copy) {
    const Eigen::Vector3d axis = Eigen::Vector3d(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5);
    const Eigen::Matrix3d rotation =
        Eigen::AngleAxisd(2.0 * std::numbers::pi * u(rng), axis.normalized()).toRotationMatrix();
    const double scale = 1.0 + config.focal_tolerance * (2.0 * u(rng) - 1.0);
    std::array<Eigen::Vector2d, 4> offsets;
    offsets.fill(Eigen::Vector2d::Zero());
    // The scaled copy, exactly at the known bins.
    std::array<std::uint32_t, pf::kRatios> bins{};
    const pf::PatternGeometry scaled =
        pf::geometry_of(pf::chords(known_pattern(scale, offsets, rotation)));
    for (int r = 0; r < pf::kRatios; ++r)
      bins[r] = pf::ratio_bin(scaled.ratios[r], kKnownPatternBins);
    EXPECT_EQ(bins, kKnownPatternKeyBins) << "scale " << scale;
    // Each star moved by up to 0.5 px in a uniform direction.
    for (Eigen::Vector2d& o : offsets) {
      const double angle = 2.0 * std::numbers::pi * u(rng);
      o = 0.5 * rad_per_px * std::sqrt(u(rng)) * Eigen::Vector2d(std::cos(angle), std::sin(angle));
    }
    const pf::PatternGeometry g =
        pf::geometry_of(pf::chords(known_pattern(scale, offsets, rotation)));
    const double chord_tolerance = config.pattern_tolerance_px * rad_per_px;
    bool same = true;
    for (int r = 0; r < pf::kRatios; ++r) {
      const double tolerance = chord_tolerance * (1.0 + g.ratios[r]) / g.largest_chord();
      const std::uint32_t lo = pf::ratio_bin(g.ratios[r] - tolerance, kKnownPatternBins);
      const std::uint32_t hi = pf::ratio_bin(g.ratios[r] + tolerance, kKnownPatternBins);
      EXPECT_LE(lo, kKnownPatternKeyBins[r]) << "copy " << copy << " ratio " << r;
      EXPECT_GE(hi, kKnownPatternKeyBins[r]) << "copy " << copy << " ratio " << r;
      same = same && pf::ratio_bin(g.ratios[r], kKnownPatternBins) == kKnownPatternKeyBins[r];
    }
    ++(same ? same_key : neighbouring_key);
  }
  std::printf("known pattern, %d noisy copies: %d under its key, %d under a neighbouring key\n",
              kCopies, same_key, neighbouring_key);
  // Every ratio of this pattern is at least 0.18 bin from a bin edge and 0.5 px moves it by
  // at most 0.23 bin (the bound above): random displacements, which rarely line up, keep all
  // copies under the key here; the probed range is what must hold the key in any case.
  EXPECT_GT(same_key, kCopies / 2);
}

TEST(SmallPatternDatabase, BuildIsDeterministic) {
  const SmallDatabase& d = small_database();
  tools::PatternBuildReport report;
  EXPECT_EQ(tools::build_pattern_database(d.catalog, d.options, report), d.image);
}

TEST(SmallPatternDatabase, EveryTruncationIsRefused) {
  const std::span<const std::byte> image(small_database().image);
  for (std::size_t n = 0; n < image.size(); ++n) {
    auto view = PatternDatabaseView::open(image.first(n));
    ASSERT_FALSE(view.ok()) << n;
    EXPECT_EQ(view.error(), n < pf::kHeaderSize ? PatternDatabaseError::kTooSmall
                                                : PatternDatabaseError::kSizeMismatch)
        << n;
  }
  std::vector<std::byte> longer(image.begin(), image.end());
  longer.push_back(std::byte{0});
  EXPECT_EQ(PatternDatabaseView::open(longer).error(), PatternDatabaseError::kSizeMismatch);
}

TEST(SmallPatternDatabase, EveryRandomByteFlipIsRefused) {
  const std::vector<std::byte>& image = small_database().image;
  std::mt19937 rng(23);
  std::uniform_int_distribution<std::size_t> where(0, image.size() - 1);
  std::uniform_int_distribution<int> bits(1, 255);
  std::vector<std::byte> damaged = image;
  for (int trial = 0; trial < 3000; ++trial) {
    const std::size_t at = where(rng);
    damaged[at] ^= static_cast<std::byte>(bits(rng));
    EXPECT_FALSE(PatternDatabaseView::open(damaged).ok()) << "flip at " << at;
    damaged[at] = image[at];
  }
  EXPECT_TRUE(PatternDatabaseView::open(damaged).ok());
}

// Rewrites both CRCs after a change, so that only the structural checks can catch it.
void reseal(std::vector<std::byte>& image) {
  const std::span<const std::byte> all(image);
  fmt::store_u32(image.data() + pf::kOffPayloadCrc, crc32c(all.subspan(pf::kHeaderSize)));
  fmt::store_u32(image.data() + pf::kHeaderCrcOffset, crc32c(all.first(pf::kHeaderCrcOffset)));
}

TEST(SmallPatternDatabase, StructuralDamageBehindValidChecksumsIsRefused) {
  const SmallDatabase& d = small_database();
  const PatternDatabaseInfo info = PatternDatabaseView::open(d.image)->info();
  const std::size_t stars_at = pf::kHeaderSize + (info.bucket_count + 1) * pf::kBucketEntrySize;
  const std::size_t patterns_at = stars_at + info.star_count * pf::kStarSize;
  auto damaged_with = [&](auto change) {
    std::vector<std::byte> image = d.image;
    change(image);
    reseal(image);
    auto result = PatternDatabaseView::open(image);
    return result.ok() ? std::optional<PatternDatabaseError>() : std::optional(result.error());
  };
  // A bucket starting beyond the last pattern.
  EXPECT_EQ(damaged_with([&](std::vector<std::byte>& im) {
              fmt::store_u32(im.data() + pf::kHeaderSize + pf::kBucketEntrySize,
                             info.pattern_count + 1);
            }),
            PatternDatabaseError::kBadIndex);
  // A pattern naming a star beyond the star table.
  EXPECT_EQ(damaged_with([&](std::vector<std::byte>& im) {
              fmt::store_i24(im.data() + patterns_at + 9,
                             static_cast<std::int32_t>(info.star_count));
            }),
            PatternDatabaseError::kBadRecord);
  // A pattern whose stars are not in ascending order (a star repeated).
  EXPECT_EQ(damaged_with([&](std::vector<std::byte>& im) {
              std::copy_n(im.data() + patterns_at, 3, im.data() + patterns_at + 3);
            }),
            PatternDatabaseError::kBadRecord);
  // A star naming a catalog id the catalog does not have.
  EXPECT_EQ(damaged_with([&](std::vector<std::byte>& im) {
              fmt::store_u32(im.data() + stars_at, info.catalog_star_count);
            }),
            PatternDatabaseError::kBadRecord);
  // A star direction that is no unit vector.
  EXPECT_EQ(damaged_with([&](std::vector<std::byte>& im) {
              fmt::store_u32(im.data() + stars_at + 4, std::bit_cast<std::uint32_t>(2.0f));
            }),
            PatternDatabaseError::kBadRecord);
  // Header fields: a bucket count that is no power of two, a non-zero reserved byte, a version
  // this reader does not know, an edge limit below the minimum.
  EXPECT_EQ(damaged_with([&](std::vector<std::byte>& im) {
              fmt::store_u32(im.data() + pf::kOffBucketCount, info.bucket_count + 1);
            }),
            PatternDatabaseError::kBadHeader);
  EXPECT_EQ(damaged_with([&](std::vector<std::byte>& im) { im[pf::kOffReserved] = std::byte{1}; }),
            PatternDatabaseError::kBadHeader);
  EXPECT_EQ(damaged_with([&](std::vector<std::byte>& im) {
              fmt::store_u16(im.data() + pf::kOffVersion, pf::kVersion + 1);
            }),
            PatternDatabaseError::kBadVersion);
  EXPECT_EQ(damaged_with([&](std::vector<std::byte>& im) {
              fmt::store_u32(im.data() + pf::kOffMaxEdge, 0);
            }),
            PatternDatabaseError::kBadHeader);
  // Not a pattern database at all: the catalog image.
  EXPECT_EQ(PatternDatabaseView::open(d.catalog_image).error(), PatternDatabaseError::kBadMagic);
}

TEST(DefaultPatternDatabase, BelongsToTheDefaultCatalog) {
  const std::vector<std::byte> image = read_file(ZENITH_DEFAULT_PATTERNS);
  auto view = PatternDatabaseView::open(image);
  ASSERT_TRUE(view.ok()) << to_string(view.error());
  const CatalogView catalog = default_catalog();
  EXPECT_EQ(view->info().catalog_payload_crc32c, catalog.info().payload_crc32c);
  EXPECT_EQ(view->info().catalog_star_count, catalog.size());
  EXPECT_LE(view->info().size_bytes, std::size_t{64} << 20);  // the size target
  EXPECT_GT(view->info().pattern_count, 1000000u);
}

}  // namespace
}  // namespace zenith::catalog::test
