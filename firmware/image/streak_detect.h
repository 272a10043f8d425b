// Streak detection and centroiding: finds the stars of a frame taken while the base turns, where
// each star is a streak (straight or curved) rather than a round spot, and measures each star's
// position at mid-exposure with its uncertainty. Fixed memory (a StreakWorkspace the caller
// allocates once), no exceptions. The method is described in docs/streaks.md.
//
// The image motion is predicted from the angular rate of the camera (StreakMotion, from a given
// base rate or estimated from the frame by estimate_streak_motion): the path each star draws
// over the exposure follows from the rate and its change. Detection is a matched filter along
// that path on a 2x2-binned, background-subtracted, binomially smoothed frame, normalised by the
// filter's own robust noise per tile; each detection is then fitted at full resolution with the
// streak template (the predicted path convolved with the pixel-integrated Gaussian PSF), whose
// position parameter is the star at mid-exposure, so a non-uniform rate does not bias it.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>

#include "calib/fixed_vector.h"
#include "calib/result.h"
#include "firmware/image/centroid.h"
#include "hal/camera.h"

namespace zenith::firmware {

// The image motion of one exposure: the camera's angular rate (w.r.t. the stars) at mid-
// exposure and its change, in `cam` axes (frames.md), and the exposure and focal lengths that
// turn it into pixels. Star directions in `cam` turn by -angle(t), angle(t) = rate t +
// rate_change t^2 / 2, t from mid-exposure.
struct StreakMotion {
  Eigen::Vector3d rate_cam_rad_per_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d rate_change_cam_rad_per_s2 = Eigen::Vector3d::Zero();
  double exposure_s = 0.0;
  double focal_x_px = 1.0;
  double focal_y_px = 1.0;
};

// The motion of a camera mounted by `r_cam_from_base` on a base turning at `rate_base`
// (rad/s, `base` axes).
StreakMotion streak_motion_from_base_rate(const Eigen::Vector3d& rate_base_rad_per_s,
                                          const Eigen::Matrix3d& r_cam_from_base, double exposure_s,
                                          double focal_x_px, double focal_y_px);

// Where a star that images at `centred_px` (frames.md centred coordinates) at mid-exposure is at
// time t_s from mid-exposure, relative to `centred_px`.
Eigen::Vector2d streak_offset_px(const StreakMotion& motion, const Eigen::Vector2d& centred_px,
                                 double t_s);
// Chord length of that star's streak over the exposure, px.
double streak_length_px(const StreakMotion& motion, const Eigen::Vector2d& centred_px);

enum class StreakError : std::uint8_t {
  kInvalidFrame,   // as CentroidError::kInvalidFrame (size, stride, data, alignment, bits)
  kFrameTooLarge,  // wider or taller than kMaxWidthPx / kMaxHeightPx
  kInvalidConfig,  // a StreakConfig value out of range
  kStreakTooLong,  // the predicted streak exceeds kMaxStreakLengthPx
  kNoStreaks,      // estimate_streak_motion: no elongated bright star to measure
};

const char* to_string(StreakError error);

// Longest streak searched (a 5 deg/s rate over 100 ms is 165 px).
inline constexpr double kMaxStreakLengthPx = 200.0;
inline constexpr std::uint32_t kStreakBin = 2;  // the detection frame is binned 2 x 2
inline constexpr std::size_t kMaxBinnedWidthPx = kMaxWidthPx / kStreakBin;
inline constexpr std::size_t kMaxBinnedHeightPx = kMaxHeightPx / kStreakBin;
inline constexpr std::size_t kStreakTileBinnedPx = kTileSizePx / kStreakBin;
inline constexpr std::size_t kMaxStreakTiles = kMaxTilesX * kMaxTilesY;
// Taps of the matched filter of one tile: one per binned pixel the path crosses.
inline constexpr std::size_t kMaxStreakTaps =
    static_cast<std::size_t>(kMaxStreakLengthPx / kStreakBin) + 8;
inline constexpr std::size_t kMaxStreakCandidates = 8192;
// Full-resolution fit window: the pixels within reach of the predicted path, row by row (rows:
// the longest streak plus the PSF and the fit's movement; cells: ample for a 200 px straight
// streak at the widest PSF, about 8000).
inline constexpr std::size_t kMaxStreakWindowRows =
    static_cast<std::size_t>(kMaxStreakLengthPx) + 56;
inline constexpr std::size_t kMaxStreakWindowCells = 16384;
// Points along the path of the template (the fit's sub-steps).
inline constexpr std::size_t kMaxTemplateSteps = 2 * static_cast<std::size_t>(kMaxStreakLengthPx);
// The tabulated PSF (cumulative, density, its slope): +-16 px, 1/16 px apart.
inline constexpr std::size_t kPsfTableSize = 513;
// The binned frame's memory also holds the fit window once the search is done (the fit does
// not read the binned frame): its size is the larger of the two.
inline constexpr std::size_t kStreakScratchFloats =
    std::max(kMaxBinnedWidthPx * kMaxBinnedHeightPx, 6 * kMaxStreakWindowCells);

struct StreakConfig {
  float threshold_sigma = 5.0f;  // matched-filter detection threshold, sigma of the filter
  float psf_sigma_px = 1.0f;     // Gaussian PSF sigma of the template
  float gain_e_per_adu = 1.0f;   // electrons per ADU, for the shot-noise weights
  // Each half of a streak (first and second half of the exposure) must hold at least this
  // fraction of its flux: a hot pixel or a cosmic ray puts everything in one.
  float min_half_fraction = 0.2f;
  float min_snr = 5.0f;                // fitted stars below this SNR are dropped
  std::uint32_t border_margin_px = 2;  // streaks closer to the edge are flagged border
  std::uint32_t saturation_adu = 0;    // 0: the largest code of significant_bits
  int max_iterations = 8;              // Gauss-Newton steps of each of the fit's two passes
};

// Flags of a StreakStar: kFlagSaturated, kFlagBorder, kFlagNotConverged of centroid.h.
struct StreakStar {
  double x_px = 0.0;  // centred image coordinates at mid-exposure
  double y_px = 0.0;
  double col_px = 0.0;  // raw pixel coordinates at mid-exposure
  double row_px = 0.0;
  // 1-sigma of the position along and across the streak (from the fit's information matrix),
  // and the 2 x 2 covariance in (x, y), px^2.
  double sigma_along_px = 0.0;
  double sigma_across_px = 0.0;
  double cov_xx_px2 = 0.0, cov_xy_px2 = 0.0, cov_yy_px2 = 0.0;
  float flux_adu = 0.0f;
  float detection_sigma = 0.0f;  // matched-filter response in its noise sigmas
  float snr = 0.0f;              // flux / its fitted sigma
  float length_px = 0.0f;        // predicted chord length
  float direction_x = 1.0f;      // unit chord direction in the image
  float direction_y = 0.0f;
  std::uint8_t flags = 0;
};

struct StreakResult {
  FixedVector<StreakStar, kMaxStars> stars;  // brightest first
  std::uint32_t candidates = 0;              // matched-filter maxima above threshold
  std::uint32_t suppressed = 0;              // maxima inside a brighter streak
  std::uint32_t one_sided_dropped = 0;       // failed the halves test (hot pixels, hits)
  std::uint32_t fit_failed = 0;              // fit diverged or below min_snr
  bool truncated = false;                    // candidate table or star list full
  float median_noise_adu = 0.0f;             // per-pixel sigma, median over tiles
};

// All working memory of find_streaks and estimate_streak_motion (about 0.70 MB at 768 x 576,
// 2.28 MB at 1600 x 1200); allocate once.
struct StreakWorkspace {
  struct Tap {
    std::int16_t dc = 0, dr = 0;  // binned offset from mid-exposure
    float weight = 0.0f;
  };
  struct Kernel {
    std::array<Tap, kMaxStreakTaps> taps{};
    std::size_t count = 0;
    std::int32_t tile_row = -1;  // the tile row it was built for
  };
  struct Candidate {
    float col = 0.0f, row = 0.0f;  // binned, sub-pixel
    float score = 0.0f;            // response / its sigma
  };
  struct TileCoord {
    std::int32_t first = 0;  // tile pair (first, first + 1) around the pixel
    float weight = 0.0f;     // of the second
  };
  std::array<float, kMaxTilesX * kMaxTilesY> tile_background_adu{};
  std::array<float, kMaxTilesX * kMaxTilesY> tile_sigma_adu{};
  std::array<float, kMaxStreakTiles> tile_response_sigma{};
  std::array<float, kTileSamples> samples{};
  std::array<TileCoord, kMaxWidthPx> column_tiles{};  // each full-resolution column's tiles
  std::array<float, kMaxTilesX> row_background{};
  std::array<float, kMaxTilesX> row_sigma{};
  // The binned frame (background-subtracted, smoothed); then the fit window's six planes.
  std::array<float, kStreakScratchFloats> scratch{};
  // The matched-filter response of one binned tile row and the row above and below it.
  std::array<float, (kStreakTileBinnedPx + 2) * kMaxBinnedWidthPx> response{};
  // The kernels of three consecutive tile rows (the response's rows need their own tile's).
  std::array<Kernel, 3 * kMaxTilesX> kernels{};
  std::array<Candidate, kMaxStreakCandidates> candidates{};
  // Fit window: per row its first and one-past-last column and where its cells start.
  std::array<std::int32_t, kMaxStreakWindowRows> window_col_begin{};
  std::array<std::int32_t, kMaxStreakWindowRows> window_col_end{};
  std::array<std::uint32_t, kMaxStreakWindowRows> window_offset{};
  std::array<std::uint8_t, kMaxStreakWindowCells> masked{};  // left out, saturated
  std::array<double, kPsfTableSize> psf_cdf{};
  std::array<double, kPsfTableSize> psf_pdf{};
  std::array<double, kPsfTableSize> psf_pdf_slope{};
  double psf_sigma_px = 0.0;  // the sigma the table holds (0: not filled)
  std::array<Eigen::Vector2d, kMaxTemplateSteps> path{};
  std::array<std::uint32_t, kMaxStreakCandidates> stack{};
};

// Finds the streaked stars of `frame` under `motion` into `result` (cleared first).
[[nodiscard]] Status<StreakError> find_streaks(const hal::FrameView& frame,
                                               const StreakMotion& motion,
                                               const StreakConfig& config,
                                               StreakWorkspace& workspace, StreakResult& result);

// Gyro-free: the image motion of `frame` from its own streaks — the direction and length of the
// brightest elongated stars (second moments, median over up to kMotionStars of them), as a
// constant rate about the camera's x and y axes (rotation about the boresight, which barely
// streaks a 2 deg field, is taken as 0). The sign of the rate is not observable from one frame
// (a uniform streak is symmetric); the positive-x-first one is returned. kNoStreaks unless most of
// the brightest kMotionStars stars are elongated and agree in direction (the frame is not
// streaked, or is empty: a few blends on a still frame are no motion).
inline constexpr std::size_t kMotionStars = 16;
[[nodiscard]] Status<StreakError> estimate_streak_motion(const hal::FrameView& frame,
                                                         double exposure_s, double focal_x_px,
                                                         double focal_y_px,
                                                         StreakWorkspace& workspace,
                                                         StreakMotion& motion);

}  // namespace zenith::firmware
