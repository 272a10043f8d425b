// A small catalog made by the builder's encoder round-trips its fields, and the reader refuses
// every truncation, every single random byte flip, and structural damage hidden behind a
// recomputed CRC (the reader must not trust the CRC alone). Under ASan this also shows the
// reader never reads outside the image.
#include <gtest/gtest.h>

#include <random>

#include "calib/crc32c.h"
#include "catalog/catalog_format.h"
#include "catalog_test_support.h"
#include "tools/catalog_builder/catalog_builder.h"

namespace zenith::catalog::test {
namespace {

namespace fmt = format;

// 300 stars spread over the sphere (poles included), a third with HIP numbers, proper motions
// and parallaxes, on a 6-band index so the image stays small.
struct SmallCatalog {
  std::vector<tools::SourceStar> stars;
  std::map<std::uint32_t, tools::ProperMotion> motions;
  std::vector<std::byte> image;
};

SmallCatalog make_small_catalog() {
  SmallCatalog c;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (std::uint32_t i = 0; i < 300; ++i) {
    tools::SourceStar s;
    s.ra_rad = 2.0 * std::numbers::pi * u(rng);
    s.dec_rad = std::asin(2.0 * u(rng) - 1.0);
    if (i == 0) s.dec_rad = std::numbers::pi / 2;
    if (i == 1) s.dec_rad = -std::numbers::pi / 2;
    s.vmag = -1.0 + 11.0 * u(rng);
    if (i % 3 == 0) {
      s.hip = 1000 + i;
      s.parallax_mas = 100.0 * u(rng);
      c.motions[s.hip] = {2000.0 * u(rng) - 1000.0, 2000.0 * u(rng) - 1000.0};
    }
    c.stars.push_back(s);
  }
  tools::BuildReport report;
  c.image = tools::encode_catalog(c.stars, c.motions, 10.5, 6, report);
  return c;
}

TEST(SmallCatalog, RoundTripsEveryField) {
  const SmallCatalog c = make_small_catalog();
  auto view = CatalogView::open(c.image);
  ASSERT_TRUE(view.ok());
  ASSERT_EQ(view->size(), 300u);
  EXPECT_EQ(view->info().band_count, 6u);
  std::vector<CatalogStar> found(4);
  for (const tools::SourceStar& s : c.stars) {
    auto result = view->cone_search(unit_from_ra_dec(s.ra_rad, s.dec_rad), 1e-8, found);
    ASSERT_TRUE(result.ok());
    ASSERT_EQ(result->count, 1u);
    const CatalogStar& star = found[0];
    EXPECT_LE(angle_rad(dir_icrs(star), unit_from_ra_dec(s.ra_rad, s.dec_rad)) * kMasPerRad, 0.22);
    EXPECT_NEAR(star.vmag, s.vmag, 0.025 + 1e-9);
    EXPECT_EQ(star.hip, s.hip);
    EXPECT_EQ(star.has_proper_motion, s.hip != 0);
    if (s.hip != 0) {
      EXPECT_NEAR(star.pm_ra_cosdec_mas_per_yr, c.motions.at(s.hip).pm_ra_cosdec_mas_per_yr, 0.005);
      EXPECT_NEAR(star.pm_dec_mas_per_yr, c.motions.at(s.hip).pm_dec_mas_per_yr, 0.005);
      EXPECT_NEAR(star.parallax_mas, s.parallax_mas, 0.005);
    }
  }
}

TEST(SmallCatalog, EveryTruncationIsRefused) {
  const SmallCatalog c = make_small_catalog();
  const std::span<const std::byte> image(c.image);
  for (std::size_t n = 0; n < image.size(); ++n) {
    auto view = CatalogView::open(image.first(n));
    ASSERT_FALSE(view.ok()) << n;
    if (n < fmt::kHeaderSize) {
      EXPECT_EQ(view.error(), CatalogError::kTooSmall);
    } else {
      EXPECT_EQ(view.error(), CatalogError::kSizeMismatch) << n;
    }
  }
  std::vector<std::byte> longer = c.image;
  longer.push_back(std::byte{0});
  EXPECT_EQ(CatalogView::open(longer).error(), CatalogError::kSizeMismatch);
}

TEST(SmallCatalog, EveryRandomByteFlipIsRefused) {
  const SmallCatalog c = make_small_catalog();
  std::mt19937 rng(5);
  std::uniform_int_distribution<std::size_t> where(0, c.image.size() - 1);
  std::uniform_int_distribution<int> bits(1, 255);
  std::vector<std::byte> damaged = c.image;
  for (int trial = 0; trial < 5000; ++trial) {
    const std::size_t at = where(rng);
    damaged[at] ^= static_cast<std::byte>(bits(rng));
    EXPECT_FALSE(CatalogView::open(damaged).ok()) << "flip at " << at;
    damaged[at] = c.image[at];
  }
  EXPECT_TRUE(CatalogView::open(damaged).ok());
}

// Rewrites both CRCs after a change, so that only the structural checks can catch it.
void reseal(std::vector<std::byte>& image) {
  const std::span<const std::byte> all(image);
  fmt::store_u32(image.data() + fmt::kOffPayloadCrc, crc32c(all.subspan(fmt::kHeaderSize)));
  fmt::store_u32(image.data() + fmt::kHeaderCrcOffset, crc32c(all.first(fmt::kHeaderCrcOffset)));
}

TEST(SmallCatalog, StructuralDamageBehindValidChecksumsIsRefused) {
  const SmallCatalog c = make_small_catalog();
  auto view = CatalogView::open(c.image);
  ASSERT_TRUE(view.ok());
  const CatalogInfo info = view->info();
  const std::size_t cells_at = fmt::kHeaderSize + info.band_count * fmt::kBandEntrySize;
  const std::size_t stars_at = cells_at + (info.cell_count + 1) * fmt::kCellEntrySize;

  auto damaged_with = [&](auto change) {
    std::vector<std::byte> image = c.image;
    change(image);
    reseal(image);
    auto result = CatalogView::open(image);
    return result.ok() ? std::optional<CatalogError>() : std::optional(result.error());
  };
  // A star moved to the opposite declination: outside its cell.
  EXPECT_EQ(damaged_with([&](std::vector<std::byte>& im) {
              const std::int32_t dec = fmt::load_i32(im.data() + stars_at + 4);
              fmt::store_u32(im.data() + stars_at + 4, static_cast<std::uint32_t>(-dec + 1000000));
            }),
            CatalogError::kBadStar);
  // A cell that starts beyond the next one.
  EXPECT_EQ(damaged_with([&](std::vector<std::byte>& im) {
              fmt::store_u32(im.data() + cells_at + fmt::kCellEntrySize, info.star_count);
            }),
            CatalogError::kBadIndex);
  // A band that claims one more cell than the index has.
  EXPECT_EQ(damaged_with([&](std::vector<std::byte>& im) {
              std::byte* band = im.data() + fmt::kHeaderSize;
              fmt::store_u32(band, fmt::load_u32(band) + 1);
            }),
            CatalogError::kBadIndex);
  // A star count that disagrees with the payload size.
  EXPECT_EQ(damaged_with([&](std::vector<std::byte>& im) {
              fmt::store_u32(im.data() + fmt::kOffStarCount, info.star_count + 1);
            }),
            CatalogError::kBadHeader);
  // A blend bit past the last star (300 stars: the top four bits of the image's last byte).
  const std::size_t last_byte = c.image.size() - 1;
  EXPECT_EQ(damaged_with([&](std::vector<std::byte>& im) { im.at(last_byte) |= std::byte{0x80}; }),
            CatalogError::kBadStar);
  // Reserved bytes must be zero, the epoch plausible.
  EXPECT_EQ(damaged_with([&](std::vector<std::byte>& im) { im[fmt::kOffReserved] = std::byte{1}; }),
            CatalogError::kBadHeader);
  EXPECT_EQ(damaged_with([&](std::vector<std::byte>& im) {
              fmt::store_u32(im.data() + fmt::kOffEpochMilliJyear, 3000000);
            }),
            CatalogError::kBadHeader);
  // Magic and version are checked before anything else.
  EXPECT_EQ(damaged_with([&](std::vector<std::byte>& im) { im[0] ^= std::byte{0x40}; }),
            CatalogError::kBadMagic);
  EXPECT_EQ(damaged_with([&](std::vector<std::byte>& im) {
              fmt::store_u16(im.data() + fmt::kOffVersion, fmt::kVersion + 1);
            }),
            CatalogError::kBadVersion);
  // The untouched image, resealed, is still fine.
  EXPECT_EQ(damaged_with([](std::vector<std::byte>&) {}), std::nullopt);
}

}  // namespace
}  // namespace zenith::catalog::test
