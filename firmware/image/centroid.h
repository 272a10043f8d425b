// Centroiding: finds the stars of one camera frame (8- or 16-bit hal::FrameView) and measures
// their positions, fluxes and SNRs in fixed memory (a CentroidWorkspace the caller allocates once).
//
// Pipeline: per-tile background and noise (median/MAD, then clipped mean/std of a pixel
// subsample, or the upper tail where the noise is clipped at zero;
// bilinear between tile centres, linear beyond the outer ones) -> 3x3 binomial smoothing and a
// k-sigma threshold (raised until the run and blob tables hold every blob, so the brightest are
// kept) -> run-length connected components (8-connected, union-find over a fixed run table) ->
// isolated hot pixels rejected (single-pixel peaks), hot pixels on stars left out of the sums ->
// Gaussian- windowed iterative centre of gravity on the background-subtracted frame -> flags
// (saturated, border, elongated, multi-peaked) -> the brightest kMaxStars, brightest first. Assumes
// a defocused PSF (sigma >= 0.8 px), as the sensor's optics give.
//
// Position of a trailed star: the windowed centre of gravity converges on the point about which
// the star image is symmetric, which for a uniform drift is the position at mid-exposure (the
// frame's time, frames.md).
//
// SNR (reported): flux / sqrt(flux / gain + n * sigma^2), in ADU, where flux is the background-
// subtracted sum over the measurement aperture of n pixels (the blob's bounding box grown by
// kApertureMarginPx), sigma the local background noise per pixel (tile estimate) and gain the
// configured e-/ADU (the star's own shot noise term). It is lower than the ideal SNR of the
// simulator truth (hal::sim::expected_snr, noise-equivalent area) by the aperture's extra pixels.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "calib/fixed_vector.h"
#include "calib/result.h"
#include "hal/camera.h"
#include "hal/frame_capacity.h"

namespace zenith::firmware {

enum class CentroidError : std::uint8_t {
  kInvalidFrame,     // zero size, stride shorter than a row, data shorter than the frame
  kFrameTooLarge,    // wider than kMaxWidthPx or taller than kMaxHeightPx
  kUnsupportedBits,  // significant_bits outside 8 (Mono8) or 8..16 (Mono16)
  kMisaligned,       // 16-bit rows not on a 2-byte boundary
  kInvalidConfig,    // a CentroidConfig value out of its range
};

const char* to_string(CentroidError error);

// Capacities of the fixed working memory; the frame size is the build's frame capacity.
inline constexpr std::uint32_t kMaxWidthPx = hal::kFrameMaxWidthPx;
inline constexpr std::uint32_t kMaxHeightPx = hal::kFrameMaxHeightPx;
inline constexpr std::uint32_t kTileSizePx = 64;          // background/noise tile edge
inline constexpr std::uint32_t kTileSampleStepColPx = 8;  // subsample steps inside a tile
inline constexpr std::uint32_t kTileSampleStepRowPx = 4;
inline constexpr std::size_t kMaxTilesX = (kMaxWidthPx + kTileSizePx - 1) / kTileSizePx;
inline constexpr std::size_t kMaxTilesY = (kMaxHeightPx + kTileSizePx - 1) / kTileSizePx;
inline constexpr std::size_t kTileSamples =
    (kTileSizePx / kTileSampleStepColPx) * (kTileSizePx / kTileSampleStepRowPx);
inline constexpr std::size_t kMaxRuns = 16384;  // above-threshold row runs per frame
inline constexpr std::size_t kMaxBlobs = 4096;  // connected components per frame
inline constexpr std::size_t kMaxStars = 256;   // stars reported per frame
inline constexpr int kApertureMarginPx = 2;     // flux aperture = blob box grown by this
// Blobs up to this size (each side) are tested for a second peak; larger ones (saturated or
// trailed stars, flagged otherwise) are not.
inline constexpr std::size_t kMaxPeakBoxPx = 62;

// Flags of a reported star (bits of Centroid::flags).
enum CentroidFlag : std::uint8_t {
  kFlagSaturated = 1u << 0,     // a pixel of the blob reached the saturation level
  kFlagBorder = 1u << 1,        // the blob or its measurement window touches the frame margin
  kFlagElongated = 1u << 2,     // second-moment axis ratio above CentroidConfig::max_elongation
  kFlagNotConverged = 1u << 3,  // windowed centroid did not converge; position is the plain CoG
  kFlagMultiPeak = 1u << 4,     // the smoothed blob has a second significant peak (a blend)
};

struct CentroidConfig {
  float threshold_sigma = 5.0f;        // detection threshold, in sigma of the smoothed frame
  float window_sigma_px = 1.5f;        // Gaussian window of the centroid (about the PSF sigma)
  float max_elongation = 1.6f;         // axis ratio above which a blob is flagged elongated
  std::uint32_t border_margin_px = 2;  // blobs closer than this to the edge are flagged border
  std::uint32_t saturation_adu = 0;    // 0: the largest code of significant_bits
  float gain_e_per_adu = 1.0f;         // electrons per ADU, for the shot-noise term of the SNR
  float hot_neighbour_ratio = 0.8f;    // hot pixel: 4-neighbour sum below this times the peak
  // A pixel inside a star's aperture that exceeds the mean of its 4 neighbours by more than this
  // fraction of its value (and by 5 sigma) is a spike (a hot pixel on the star) and is left out.
  float spike_fraction = 0.6f;
  float min_snr = 3.0f;  // measured stars below this SNR are dropped as noise
  // Blobs of fewer smoothed-frame pixels are noise: a star of SNR 10 covers about ten.
  std::uint32_t min_area_px = 3;
  // A second local maximum of the 3x3-smoothed blob that rises above the lowest point on the
  // line to the main peak by more than this many sigma (background and both values' shot noise,
  // smoothed) flags the blob multi-peaked.
  float peak_dip_sigma = 5.0f;
};

struct Centroid {
  double x_px = 0.0;    // centred image coordinates (frames.md): x = col - (W-1)/2
  double y_px = 0.0;    // y = row - (H-1)/2
  double col_px = 0.0;  // raw pixel coordinates: pixel (i, j) has its centre at (i, j)
  double row_px = 0.0;
  float flux_adu = 0.0f;        // background-subtracted sum over the aperture
  float peak_adu = 0.0f;        // highest background-subtracted pixel
  float background_adu = 0.0f;  // local background level per pixel
  float snr = 0.0f;             // see the header comment
  float elongation = 1.0f;      // second-moment axis ratio (>= 1)
  std::uint16_t area_px = 0;    // pixels above threshold in the smoothed frame
  std::uint8_t flags = 0;       // CentroidFlag bits
};

struct CentroidResult {
  FixedVector<Centroid, kMaxStars> stars;  // brightest first
  std::uint32_t blobs_found = 0;           // connected components above threshold
  std::uint32_t small_blobs_dropped = 0;   // below min_area_px
  std::uint32_t low_snr_dropped = 0;       // measured SNR below min_snr
  std::uint32_t hot_pixels_rejected = 0;   // single-pixel peaks dropped
  // Times the threshold was raised because the run or blob table filled (the brightest blobs
  // are kept; the faint ones are lost).
  std::uint32_t threshold_raises = 0;
  bool truncated = false;  // run or blob table full, or more than kMaxStars stars: faint ones lost
  float median_background_adu = 0.0f;
  float median_noise_adu = 0.0f;  // per-pixel sigma, median over tiles
};

// All working memory of find_centroids: 966 672 bytes (0.92 MiB) on x86-64 and aarch64, mostly
// the run and blob tables. Allocate it once (static or at start-up); its contents between calls
// are irrelevant. A CentroidResult is 14 376 bytes.
struct CentroidWorkspace {
  struct Run {
    std::uint16_t row = 0;
    std::uint16_t col_begin = 0;  // first pixel
    std::uint16_t col_end = 0;    // one past the last pixel
    std::uint32_t label = 0;
  };
  // Moments are sums over the blob's above-threshold pixels, about its first pixel (origin):
  // m_* weight the raw ADU values, g_* count pixels, so that background-subtracted moments are
  // m_* - background * g_*.
  struct Blob {
    std::int32_t col_min = 0, col_max = 0, row_min = 0, row_max = 0;
    std::int32_t origin_col = 0, origin_row = 0;
    std::int32_t peak_col = 0, peak_row = 0;
    std::int32_t peak_value = 0;  // raw ADU
    std::uint32_t area = 0;
    double m0 = 0.0, m_c = 0.0, m_r = 0.0, m_cc = 0.0, m_rr = 0.0, m_cr = 0.0;
    double g_c = 0.0, g_r = 0.0, g_cc = 0.0, g_rr = 0.0, g_cr = 0.0;
    float sum_adu = 0.0f;  // background-subtracted sum over the blob pixels
    float background_adu = 0.0f;
    float sigma_adu = 0.0f;
  };
  std::array<float, kMaxTilesX * kMaxTilesY> tile_background_adu{};
  std::array<float, kMaxTilesX * kMaxTilesY> tile_sigma_adu{};
  std::array<std::int32_t, kTileSamples> samples{};
  std::array<std::int32_t, kTileSamples> sample_scratch{};
  std::array<float, kMaxWidthPx> threshold_top{};     // smoothed-frame threshold, upper tile row
  std::array<float, kMaxWidthPx> threshold_bottom{};  // and lower tile row, at each column
  std::array<std::int32_t, kMaxWidthPx + 2> vertical_sum{};
  std::array<std::uint8_t, kMaxWidthPx + 8> row_mask{};  // above threshold; zero-padded
  std::array<Run, kMaxRuns> runs{};
  std::array<std::uint32_t, kMaxRuns> parent{};
  std::array<std::int32_t, kMaxRuns> blob_of_root{};
  std::array<Blob, kMaxBlobs> blobs{};
  std::array<std::uint32_t, kMaxBlobs> order{};
  // The smoothed blob box (grown by one pixel) of the multi-peak test.
  std::array<float, (kMaxPeakBoxPx + 2) * (kMaxPeakBoxPx + 2)> smoothed_box{};
};

// Finds and measures the stars of `frame` into `result` (cleared first). Fails only on a frame or
// configuration it cannot read; a full table is not an error but sets result.truncated.
[[nodiscard]] Status<CentroidError> find_centroids(const hal::FrameView& frame,
                                                   const CentroidConfig& config,
                                                   CentroidWorkspace& workspace,
                                                   CentroidResult& result);

}  // namespace zenith::firmware
