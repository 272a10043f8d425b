// Bayer mosaics to one grey image (firmware/image/bayer_luminance.h): a flat field behind any of
// the four filter orders with unequal channel gains comes out flat (no colour pattern left), and
// the stars of a rendered frame, mosaicked with gains R 0.5, G 1.0, B 0.35, centroid where the mono
// frame's do within their noise; bad frames are refused.
#include "firmware/image/bayer_luminance.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <memory>
#include <vector>

#include "firmware/image/centroid.h"
#include "tests/firmware/dark_frame_scene.h"

namespace zenith::firmware {
namespace {

using testing::at;
using testing::filled;
using testing::Frame16;

// The gain of pixel (col, row) behind a filter whose 2 x 2 cell starts with `order` (the
// channels of (0,0), (1,0), (0,1), (1,1): 0 red, 1 green, 2 blue).
double gain(const std::array<int, 4>& order, const std::array<double, 3>& gains, std::size_t col,
            std::size_t row) {
  return gains[static_cast<std::size_t>(order[(row % 2) * 2 + col % 2])];
}

constexpr std::array<std::array<int, 4>, 4> kOrders = {{
    {0, 1, 1, 2},  // RGGB
    {2, 1, 1, 0},  // BGGR
    {1, 0, 2, 1},  // GRBG
    {1, 2, 0, 1},  // GBRG
}};
constexpr std::array<calib::SensorLayout, 4> kLayouts = {
    calib::SensorLayout::kBayerRggb, calib::SensorLayout::kBayerBggr,
    calib::SensorLayout::kBayerGrbg, calib::SensorLayout::kBayerGbrg};
constexpr std::array<double, 3> kGains = {0.5, 1.0, 0.35};

// `mono` behind the filter: the signal above `bias_adu` scaled by each pixel's channel gain.
Frame16 mosaic(const Frame16& mono, const std::array<int, 4>& order, double bias_adu) {
  Frame16 out = mono;
  for (std::size_t row = 0; row < mono.height; ++row) {
    for (std::size_t col = 0; col < mono.width; ++col) {
      std::uint16_t& s = out.samples[row * mono.width + col];
      s = static_cast<std::uint16_t>(
          std::lround(bias_adu + gain(order, kGains, col, row) * (s - bias_adu)));
    }
  }
  return out;
}

TEST(BayerLuminance, FlatFieldBehindAnyFilterOrderComesOutFlat) {
  for (std::size_t k = 0; k < kOrders.size(); ++k) {
    const Frame16 flat = mosaic(filled(37, 23, 1600), kOrders[k], 0.0);
    std::vector<std::byte> out(flat.samples.size() * 2);
    hal::FrameView luminance;
    ASSERT_TRUE(bayer_luminance(flat.view(), kLayouts[k], out, luminance).ok());
    // The green channels' level at every pixel, the borders included.
    for (std::size_t row = 0; row < flat.height; ++row) {
      for (std::size_t col = 0; col < flat.width; ++col) {
        ASSERT_EQ(at(luminance, col, row), 1600) << "col " << col << " row " << row;
      }
    }
  }
}

TEST(BayerLuminance, StarsCentroidWhereTheMonoFramesDo) {
  hal::sim::RenderParams params = testing::sensor_params(11);
  params.hot_pixel_count = 0;
  const testing::WarmScene scene = testing::warm_scene();
  const Frame16 mono = testing::render(params, scene.scene, {});
  auto workspace = std::make_unique<CentroidWorkspace>();
  auto mono_stars = std::make_unique<CentroidResult>();
  auto bayer_stars = std::make_unique<CentroidResult>();
  const CentroidConfig config;
  ASSERT_TRUE(find_centroids(mono.view(12), config, *workspace, *mono_stars).ok());
  ASSERT_EQ(mono_stars->stars.size(), scene.stars.size());
  for (std::size_t k = 0; k < kOrders.size(); ++k) {
    const Frame16 raw = mosaic(mono, kOrders[k], params.bias_adu);
    std::vector<std::byte> out(raw.samples.size() * 2);
    hal::FrameView luminance;
    ASSERT_TRUE(bayer_luminance(raw.view(12), kLayouts[k], out, luminance).ok());
    ASSERT_TRUE(find_centroids(luminance, config, *workspace, *bayer_stars).ok());
    EXPECT_EQ(bayer_stars->stars.size(), mono_stars->stars.size());
    for (const Centroid& m : mono_stars->stars) {
      const Centroid* nearest = nullptr;
      for (const Centroid& b : bayer_stars->stars) {
        if (nearest == nullptr ||
            std::hypot(b.col_px - m.col_px, b.row_px - m.row_px) <
                std::hypot(nearest->col_px - m.col_px, nearest->row_px - m.row_px)) {
          nearest = &b;
        }
      }
      ASSERT_NE(nearest, nullptr);
      // Per axis the centroid noise is about the PSF's sigma over the SNR; the two frames share
      // their noise only in part: 4 sigma of both.
      const double sigma_mono = params.psf_sigma_px / static_cast<double>(m.snr);
      const double sigma_bayer = params.psf_sigma_px / static_cast<double>(nearest->snr);
      const double tolerance = 4.0 * std::hypot(sigma_mono, sigma_bayer);
      EXPECT_NEAR(nearest->col_px, m.col_px, tolerance)
          << "star at " << m.col_px << ", " << m.row_px;
      EXPECT_NEAR(nearest->row_px, m.row_px, tolerance)
          << "star at " << m.col_px << ", " << m.row_px;
    }
  }
}

TEST(BayerLuminance, RefusesBadFramesAndSmallBuffers) {
  std::vector<std::byte> out(64);
  hal::FrameView luminance;
  constexpr auto kRggb = calib::SensorLayout::kBayerRggb;
  EXPECT_EQ(bayer_luminance(hal::FrameView{}, kRggb, out, luminance).error(),
            BayerError::kInvalidFrame);
  const Frame16 single = filled(1, 4, 10);
  EXPECT_EQ(bayer_luminance(single.view(), kRggb, out, luminance).error(), BayerError::kTooSmall);
  const Frame16 large = filled(8, 8, 10);
  EXPECT_EQ(bayer_luminance(large.view(), calib::SensorLayout::kMono, out, luminance).error(),
            BayerError::kNotBayer);
  EXPECT_EQ(bayer_luminance(large.view(), kRggb, out, luminance).error(),
            BayerError::kBufferTooSmall);
}

}  // namespace
}  // namespace zenith::firmware
