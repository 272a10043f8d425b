// Centroiding under what real frames have and the sky renderer leaves out: a vignetted lens
// (background and stars falling to 45 % at the corners, cos^4 of the field angle) under a steep
// sky gradient (the background 3x brighter at one edge than the other), with the noise of that
// varying background. The stars are the renderer's (noiseless), the sky and the noise are added
// here, so the truth of every pixel is known.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <numbers>
#include <random>
#include <vector>

#include "firmware/image/centroid.h"
#include "hal/camera/sim/sky_render.h"

namespace zenith::firmware {
namespace {

constexpr std::uint32_t kWidthPx = 768, kHeightPx = 576;
constexpr double kPsfSigmaPx = 1.0;
constexpr double kReadNoiseE = 8.0;
constexpr double kBiasAdu = 100.0;  // gain 1 e-/ADU

// The lens: cos^4 of the field angle, 45 % at the corners (480 px from the centre).
double vignetting(double col_px, double row_px) {
  const double r_px = std::hypot(col_px - 0.5 * (kWidthPx - 1), row_px - 0.5 * (kHeightPx - 1));
  const double corner_angle_rad = std::acos(std::pow(0.45, 0.25));
  const double focal_px = 480.0 / std::tan(corner_angle_rad);
  const double c = std::cos(std::atan(r_px / focal_px));
  return c * c * c * c;
}

// The sky before the lens: 300 e- at the left edge rising to 900 e- at the right.
double sky_e(double col_px) { return 300.0 + 600.0 * col_px / (kWidthPx - 1); }

double background_e(double col_px, double row_px) {
  return sky_e(col_px) * vignetting(col_px, row_px);
}

// A star's SNR in its noise-equivalent area (4 pi sigma^2 for a Gaussian PSF) on the local sky.
double snr_of(double flux_e, double col_px, double row_px) {
  const double nea_px = 4.0 * std::numbers::pi * kPsfSigmaPx * kPsfSigmaPx;
  const double variance = background_e(col_px, row_px) + kReadNoiseE * kReadNoiseE;
  return flux_e / std::sqrt(flux_e + nea_px * variance);
}

// The flux (after the lens) that gives `snr` at a position.
double flux_for(double snr, double col_px, double row_px) {
  const double nea_px = 4.0 * std::numbers::pi * kPsfSigmaPx * kPsfSigmaPx;
  const double variance = background_e(col_px, row_px) + kReadNoiseE * kReadNoiseE;
  // flux^2 = snr^2 (flux + nea var): the positive root.
  const double s2 = snr * snr;
  return 0.5 * (s2 + std::sqrt(s2 * s2 + 4.0 * s2 * nea_px * variance));
}

struct VignettedFrame {
  hal::sim::Scene scene;
  std::vector<double> snr;  // of each scene star
  std::vector<std::uint16_t> pixels;
  hal::FrameView view;
};

// `stars` stars at random places (12 px from the edges), SNR uniform in 6..60, on the vignetted
// gradient sky with photon and read noise.
void make_frame(std::uint64_t seed, std::size_t stars, VignettedFrame& f) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> col(12.0, kWidthPx - 13.0), row(12.0, kHeightPx - 13.0);
  std::uniform_real_distribution<double> snr(6.0, 60.0);
  f.scene.clear();
  f.snr.clear();
  for (std::size_t i = 0; i < stars; ++i) {
    hal::sim::SceneStar s;
    s.col_px = col(rng);
    s.row_px = row(rng);
    const double wanted = snr(rng);
    s.flux_e = flux_for(wanted, s.col_px, s.row_px);
    ASSERT_TRUE(f.scene.add(s));
    f.snr.push_back(snr_of(s.flux_e, s.col_px, s.row_px));
  }
  hal::sim::RenderParams p;
  p.width_px = kWidthPx;
  p.height_px = kHeightPx;
  p.psf_sigma_px = kPsfSigmaPx;
  p.background_e = 0.0;
  p.read_noise_e = 0.0;
  p.bias_adu = 0.0;
  p.bit_depth = 16;
  p.noise = false;
  std::vector<float> charge(hal::sim::render_workspace_floats(p));
  std::vector<std::uint16_t> stars_e(std::size_t{kWidthPx} * kHeightPx);
  ASSERT_EQ(hal::sim::render_sky(p, f.scene, charge, std::as_writable_bytes(std::span(stars_e)),
                                 kWidthPx * sizeof(std::uint16_t)),
            hal::HalError::kNone);
  std::normal_distribution<double> unit(0.0, 1.0);
  f.pixels.resize(stars_e.size());
  for (std::uint32_t r = 0; r < kHeightPx; ++r) {
    for (std::uint32_t c = 0; c < kWidthPx; ++c) {
      const std::size_t i = std::size_t{r} * kWidthPx + c;
      const double expected_e = background_e(c, r) + stars_e[i];
      const double value =
          kBiasAdu + expected_e + std::sqrt(expected_e + kReadNoiseE * kReadNoiseE) * unit(rng);
      f.pixels[i] = static_cast<std::uint16_t>(std::clamp(std::lround(value), 0L, 65535L));
    }
  }
  f.view = hal::FrameView{};
  f.view.width_px = kWidthPx;
  f.view.height_px = kHeightPx;
  f.view.format = hal::PixelFormat::kMono16;
  f.view.significant_bits = 16;
  f.view.stride_bytes = kWidthPx * sizeof(std::uint16_t);
  f.view.data = std::as_bytes(std::span(f.pixels));
}

// About 0.9 MB: static, as on the device.
CentroidWorkspace& workspace() {
  static CentroidWorkspace ws;
  return ws;
}

// Over three frames of 80 stars: every star of SNR >= 15 found and 97 % of those of SNR >= 10,
// positions within 4 sigma of the truth (sigma = sqrt(2) psf_sigma / SNR per axis for a windowed
// centroid, floored at 0.05 px), backgrounds within 3 % of the truth, and no detection away from
// a star, though the background spans 135..900 e-. Before the fixes of this test's commit the
// threshold of rows 32-95 was tile row 0's alone (8 false detections of up to 771 px in the
// brightening band, a star of SNR 45 lost in one) and the outer half tiles held the outer
// tiles' level (edge backgrounds 3-5 % high, 4 edge stars of SNR 13-17 missed).
TEST(CentroidVignetting, VignettingAndASkyGradientNeitherHideStarsNorMakeFalseOnes) {
  std::size_t eligible = 0, found = 0, false_detections = 0, far_off = 0, background_off = 0;
  std::size_t bright = 0, bright_found = 0;  // SNR >= 15
  CentroidConfig config;
  config.saturation_adu = 65535;
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    VignettedFrame f;
    make_frame(seed, 80, f);
    CentroidResult result;
    ASSERT_TRUE(find_centroids(f.view, config, workspace(), result).ok());
    const auto stars = f.scene.stars();
    for (std::size_t i = 0; i < stars.size(); ++i) {
      if (f.snr[i] < 10.0) continue;
      ++eligible;
      bright += f.snr[i] >= 15.0;
      const Centroid* nearest = nullptr;
      double best_px = 2.0;
      for (const Centroid& c : result.stars) {
        const double d = std::hypot(c.col_px - stars[i].col_px, c.row_px - stars[i].row_px);
        if (d < best_px) {
          best_px = d;
          nearest = &c;
        }
      }
      if (nearest == nullptr) continue;
      ++found;
      bright_found += f.snr[i] >= 15.0;
      const double sigma_px = std::max(0.05, std::sqrt(2.0) * kPsfSigmaPx / f.snr[i]);
      if (std::abs(nearest->col_px - stars[i].col_px) > 4.0 * sigma_px ||
          std::abs(nearest->row_px - stars[i].row_px) > 4.0 * sigma_px) {
        ++far_off;
      }
      const double truth_adu = kBiasAdu + background_e(stars[i].col_px, stars[i].row_px);
      if (std::abs(double{nearest->background_adu} - truth_adu) > 0.03 * (truth_adu - kBiasAdu)) {
        ++background_off;
      }
    }
    for (const Centroid& c : result.stars) {
      bool near_a_star = false;
      for (const auto& s : stars)
        near_a_star |= std::hypot(c.col_px - s.col_px, c.row_px - s.row_px) < 3.0;
      false_detections += near_a_star ? 0 : 1;
    }
  }
  std::printf(
      "vignetting + gradient: %zu of %zu stars of SNR >= 10 found (%zu of %zu of SNR >= 15), "
      "%zu beyond 4 sigma, %zu with the background off by > 3 %%, %zu false detections "
      "in 3 frames\n",
      found, eligible, bright_found, bright, far_off, background_off, false_detections);
  ASSERT_GT(eligible, 150u);
  EXPECT_EQ(bright_found, bright);
  // SNR 10-15: the 3x3 detection filter's peak is 5-8 sigma; a star at its low end can fall
  // below the 5-sigma threshold, a few per cent of them.
  EXPECT_GE(found * 100, eligible * 97);
  EXPECT_LE(far_off, 1u);
  EXPECT_EQ(background_off, 0u);
  EXPECT_EQ(false_detections, 0u);
}

}  // namespace
}  // namespace zenith::firmware
