#include "firmware/image/streak_detect.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <span>

namespace zenith::firmware {

const char* to_string(StreakError error) {
  switch (error) {
    case StreakError::kInvalidFrame:
      return "frame size, stride, data, alignment or bit depth cannot be read";
    case StreakError::kFrameTooLarge:
      return "frame larger than the streak workspace";
    case StreakError::kInvalidConfig:
      return "streak configuration value out of range";
    case StreakError::kStreakTooLong:
      return "predicted streak longer than the longest searched";
    case StreakError::kNoStreaks:
      return "no elongated bright star to measure the motion from";
  }
  return "unknown streak error";
}

StreakMotion streak_motion_from_base_rate(const Eigen::Vector3d& rate_base_rad_per_s,
                                          const Eigen::Matrix3d& r_cam_from_base, double exposure_s,
                                          double focal_x_px, double focal_y_px) {
  StreakMotion m;
  m.rate_cam_rad_per_s = r_cam_from_base * rate_base_rad_per_s;
  m.exposure_s = exposure_s;
  m.focal_x_px = focal_x_px;
  m.focal_y_px = focal_y_px;
  return m;
}

Eigen::Vector2d streak_offset_px(const StreakMotion& motion, const Eigen::Vector2d& centred_px,
                                 double t_s) {
  const Eigen::Vector3d s0 =
      Eigen::Vector3d(centred_px.x() / motion.focal_x_px, centred_px.y() / motion.focal_y_px, 1.0)
          .normalized();
  const Eigen::Vector3d angle =
      motion.rate_cam_rad_per_s * t_s + 0.5 * motion.rate_change_cam_rad_per_s2 * t_s * t_s;
  const double a = angle.norm();
  const Eigen::Vector3d s = a > 0.0 ? Eigen::AngleAxisd(-a, angle / a) * s0 : s0;
  if (!(s.z() > 0.0)) return Eigen::Vector2d::Zero();
  return Eigen::Vector2d(motion.focal_x_px * s.x() / s.z(), motion.focal_y_px * s.y() / s.z()) -
         centred_px;
}

double streak_length_px(const StreakMotion& motion, const Eigen::Vector2d& centred_px) {
  const double half = 0.5 * motion.exposure_s;
  return (streak_offset_px(motion, centred_px, half) - streak_offset_px(motion, centred_px, -half))
      .norm();
}

namespace {

static_assert(std::endian::native == std::endian::little, "streak_detect.cpp reads little-endian");

constexpr double kSqrtHalf = 0.7071067811865476;
constexpr double kInvSqrtTwoPi = 0.3989422804014327;
constexpr float kMadToSigma = 1.4826f;
constexpr double kPsfReachSigmas = 3.5;  // template box: beyond it < 5e-4 of the flux
// Template sub-step along the path, in PSF sigmas: a line of Gaussians this far apart ripples by
// exp(-2 pi^2 / 1.5^2) ~ 2e-4 of its level.
constexpr double kFitStepSigmas = 1.5;
constexpr double kKernelStepPx = 0.5;  // matched-filter path sub-step, binned px
constexpr double kMaxFitStepPx = 2.0;  // largest position change of one Gauss-Newton step
constexpr double kConvergedPx = 1e-2;  // the step after it is ~1e-4 px
// Spread of a star's matched-filter response across its streak (PSF, binning, smoothing), px.
constexpr double kResponseSigmaPx = 1.8;
constexpr double kSuppressSlackPx = 2.5;
constexpr double kSpikeSigma = 6.0;         // a pixel this far above the fitted streak is masked
constexpr double kStartSnrFraction = 0.5;   // of min_snr, at the candidate's own position
constexpr double kStartHalfFraction = 0.5;  // of min_half_fraction, at the candidate's position
constexpr int kSettleIterations = 3;
constexpr std::size_t kMaxPsfBox = static_cast<std::size_t>(2.0 * kPsfReachSigmas * 4.0) + 3;
constexpr float kMotionThresholdSigma = 8.0f;  // bright stars for the gyro-free motion
constexpr double kMinElongation = 1.5;
constexpr double kMinMotionLengthPx = 3.0;
constexpr std::size_t kMinMotionStars = 2;
// Mean resultant length of the elongated stars' doubled axis angles: 1 when all agree; 0.8 is
// within about +-18 deg of each other (a curved streak across the frame turns by less).
constexpr double kMinDirectionAgreement = 0.8;

struct Pixels {
  const std::byte* data = nullptr;
  std::size_t stride = 0;
  bool sixteen = false;
  float at(std::int32_t col, std::int32_t row) const {
    const std::byte* p = data + static_cast<std::size_t>(row) * stride;
    if (!sixteen) return static_cast<float>(static_cast<std::uint8_t>(p[col]));
    std::uint16_t v = 0;
    std::memcpy(&v, p + 2 * static_cast<std::size_t>(col), sizeof v);
    return static_cast<float>(v);
  }
};

Status<StreakError> check_frame(const hal::FrameView& frame, Pixels& px) {
  const bool sixteen = frame.format == hal::PixelFormat::kMono16;
  if (frame.format != hal::PixelFormat::kMono8 && !sixteen) return StreakError::kInvalidFrame;
  if (frame.significant_bits < 8 || frame.significant_bits > (sixteen ? 16 : 8)) {
    return StreakError::kInvalidFrame;
  }
  if (frame.width_px < 8 || frame.height_px < 8) {
    return StreakError::kInvalidFrame;
  }
  if (frame.width_px > kMaxWidthPx || frame.height_px > kMaxHeightPx) {
    return StreakError::kFrameTooLarge;
  }
  const std::size_t bpp = sixteen ? 2 : 1;
  if (frame.stride_bytes < frame.width_px * bpp ||
      frame.data.size() < (frame.height_px - 1) * frame.stride_bytes + frame.width_px * bpp) {
    return StreakError::kInvalidFrame;
  }
  if (sixteen && (frame.stride_bytes % 2 != 0 ||
                  reinterpret_cast<std::uintptr_t>(frame.data.data()) % 2 != 0)) {
    return StreakError::kInvalidFrame;
  }
  px = {frame.data.data(), frame.stride_bytes, sixteen};
  return Status<StreakError>::success();
}

float median_in_place(float* v, std::size_t n) {
  std::nth_element(v, v + n / 2, v + n);
  return v[n / 2];
}

// Median and MAD-sigma of n values (reordered).
void robust_level(float* v, std::size_t n, float& level, float& sigma) {
  level = median_in_place(v, n);
  for (std::size_t i = 0; i < n; ++i) v[i] = std::abs(v[i] - level);
  sigma = kMadToSigma * median_in_place(v, n);
}

struct Grid {
  std::int32_t tiles_x = 0, tiles_y = 0, tile_px = 0, width = 0, height = 0;
};

// The tile pair (i0, i0 + 1) around pixel position `pos` and the weight of the second.
void tile_axis(const Grid& g, double pos, std::int32_t tiles, std::int32_t& i0, double& f) {
  const double u = (pos + 0.5) / g.tile_px - 0.5;
  i0 = std::clamp(static_cast<std::int32_t>(std::floor(u)), 0, std::max(0, tiles - 2));
  f = tiles > 1 ? std::clamp(u - i0, 0.0, 1.0) : 0.0;
}

// Bilinear interpolation of a per-tile value between tile centres.
double bilinear(const float* values, const Grid& g, double col, double row) {
  std::int32_t cx = 0, cy = 0;
  double fx = 0.0, fy = 0.0;
  tile_axis(g, col, g.tiles_x, cx, fx);
  tile_axis(g, row, g.tiles_y, cy, fy);
  const std::int32_t cx1 = std::min(cx + 1, g.tiles_x - 1);
  const std::int32_t cy1 = std::min(cy + 1, g.tiles_y - 1);
  const auto at = [&](std::int32_t x, std::int32_t y) {
    return static_cast<double>(values[y * g.tiles_x + x]);
  };
  const double top = (1.0 - fx) * at(cx, cy) + fx * at(cx1, cy);
  const double bottom = (1.0 - fx) * at(cx, cy1) + fx * at(cx1, cy1);
  return (1.0 - fy) * top + fy * bottom;
}

// Per-tile background and noise of the full frame (median / MAD of a pixel subsample), and each
// column's tile pair for the interpolation between tile centres.
void estimate_background(const Pixels& px, const Grid& g, StreakWorkspace& ws) {
  for (std::int32_t ty = 0; ty < g.tiles_y; ++ty) {
    for (std::int32_t tx = 0; tx < g.tiles_x; ++tx) {
      std::size_t n = 0;
      const std::int32_t r1 = std::min(g.height, (ty + 1) * g.tile_px);
      const std::int32_t c1 = std::min(g.width, (tx + 1) * g.tile_px);
      for (std::int32_t r = ty * g.tile_px; r < r1; r += kTileSampleStepRowPx) {
        for (std::int32_t c = tx * g.tile_px; c < c1 && n < kTileSamples;
             c += kTileSampleStepColPx) {
          ws.samples[n++] = px.at(c, r);
        }
      }
      float level = 0.0f, sigma = 0.0f;
      if (n > 0) robust_level(ws.samples.data(), n, level, sigma);
      ws.tile_background_adu[ty * g.tiles_x + tx] = level;
      ws.tile_sigma_adu[ty * g.tiles_x + tx] = std::max(sigma, 0.5f);
    }
  }
  for (std::int32_t c = 0; c < g.width; ++c) {
    double f = 0.0;
    tile_axis(g, c, g.tiles_x, ws.column_tiles[c].first, f);
    ws.column_tiles[c].weight = static_cast<float>(f);
  }
}

// The tile values `values` interpolated to row `row` at each tile column, into `out`.
void tile_row(const float* values, const Grid& g, double row, float* out) {
  std::int32_t cy = 0;
  double fy = 0.0;
  tile_axis(g, row, g.tiles_y, cy, fy);
  const std::int32_t cy1 = std::min(cy + 1, g.tiles_y - 1);
  for (std::int32_t tx = 0; tx < g.tiles_x; ++tx) {
    out[tx] = static_cast<float>((1.0 - fy) * double{values[cy * g.tiles_x + tx]} +
                                 fy * double{values[cy1 * g.tiles_x + tx]});
  }
}

// A tile_row value at column `col`.
float along_row(const float* row_values, const Grid& g, const StreakWorkspace::TileCoord& at) {
  const std::int32_t next = std::min(at.first + 1, g.tiles_x - 1);
  return (1.0f - at.weight) * row_values[at.first] + at.weight * row_values[next];
}

// Streaks shorter than this do not mask spikes: a round PSF of sigma below about 0.8 px has no
// neighbour above half of its peak pixel; drawn along a line, every PSF has.
constexpr double kMinSpikeStreakPx = 2.0;

// Whether the pixel at (c, r), `value` above its background `background`, is a lone spike (a
// hot pixel or a one-pixel particle hit): more than kSpikeSigma of its noise above the
// background, and each of its 8 neighbours below half of it and kSpikeSigma of noise below it.
// A streak's pixel always has a neighbour along the streak about as bright (a PSF of sigma
// >= 0.3 px drawn along kMinSpikeStreakPx or more), so this never takes a star's light.
bool lone_spike(const Pixels& px, const Grid& g, std::int32_t c, std::int32_t r, float value,
                float background, float noise) {
  constexpr auto kSigmas = static_cast<float>(kSpikeSigma);
  if (!(value > kSigmas * noise)) return false;
  const float limit = std::min(0.5f * value, value - kSigmas * noise);
  for (std::int32_t dr = -1; dr <= 1; ++dr) {
    for (std::int32_t dc = -1; dc <= 1; ++dc) {
      const std::int32_t nc = c + dc, nr = r + dr;
      if ((dc == 0 && dr == 0) || nc < 0 || nr < 0 || nc >= g.width || nr >= g.height) continue;
      if (px.at(nc, nr) - background >= limit) return false;
    }
  }
  return true;
}

// The binned, background-subtracted frame, smoothed by a 3 x 3 binomial, into ws.scratch (the
// horizontal pass runs in place through one row of ws.response). Lone spikes (lone_spike, with
// the background's noise) are binned as background: a hot pixel would otherwise answer the
// matched filter along a whole streak's length and be fitted at each maximum of that ridge.
void prepare_binned(const Pixels& px, const Grid& g, std::int32_t bw, std::int32_t bh,
                    bool spikes_out, StreakWorkspace& ws) {
  float* b = ws.scratch.data();
  float* line = ws.response.data();
  constexpr auto kSigmas = static_cast<float>(kSpikeSigma);
  for (std::int32_t j = 0; j < bh; ++j) {
    const std::int32_t r = 2 * j;
    tile_row(ws.tile_background_adu.data(), g, r + 0.5, ws.row_background.data());
    tile_row(ws.tile_sigma_adu.data(), g, r + 0.5, ws.row_sigma.data());
    // Typed loads of one row pair (memcpy: the frame is bytes).
    const auto bin_rows = [&](auto load) {
      const std::byte* top = px.data + static_cast<std::size_t>(r) * px.stride;
      const std::byte* bottom = top + px.stride;
      for (std::int32_t i = 0; i < bw; ++i) {
        const std::int32_t c = 2 * i;
        // The binned pixel's centre lies between columns c and c + 1.
        const float bg = 0.5f * (along_row(ws.row_background.data(), g, ws.column_tiles[c]) +
                                 along_row(ws.row_background.data(), g, ws.column_tiles[c + 1]));
        const std::int32_t v[4] = {load(top, c), load(top, c + 1), load(bottom, c),
                                   load(bottom, c + 1)};
        float sum = static_cast<float>(v[0] + v[1] + v[2] + v[3]) - 4.0f * bg;
        const float sigma = along_row(ws.row_sigma.data(), g, ws.column_tiles[c]);
        const float spike_level = bg + kSigmas * sigma;
        for (std::int32_t q = 0; q < 4; ++q) {
          const auto value = static_cast<float>(v[q]);
          if (spikes_out && value > spike_level &&
              lone_spike(px, g, c + (q & 1), r + (q >> 1), value - bg, bg, sigma)) {
            sum -= value - bg;
          }
        }
        line[i] = sum;
      }
    };
    if (px.sixteen) {
      bin_rows([](const std::byte* row, std::int32_t c) {
        std::uint16_t v = 0;
        std::memcpy(&v, row + 2 * static_cast<std::size_t>(c), sizeof v);
        return std::int32_t{v};
      });
    } else {
      bin_rows([](const std::byte* row, std::int32_t c) {
        return std::int32_t{static_cast<std::uint8_t>(row[c])};
      });
    }
    float* out = b + j * bw;
    for (std::int32_t i = 0; i < bw; ++i) {
      const float l = line[std::max(i - 1, 0)], rr = line[std::min(i + 1, bw - 1)];
      out[i] = 0.25f * (l + 2.0f * line[i] + rr);
    }
  }
  // Vertical pass in place, keeping the unsmoothed row above.
  float* above = ws.response.data();
  float* current = above + bw;
  std::copy_n(b, bw, above);
  for (std::int32_t j = 0; j < bh; ++j) {
    float* row = b + j * bw;
    const float* down = j + 1 < bh ? b + (j + 1) * bw : current;
    std::copy_n(row, bw, current);
    for (std::int32_t i = 0; i < bw; ++i) {
      row[i] = 0.25f * (above[i] + 2.0f * current[i] + down[i]);
    }
    std::swap(above, current);
  }
}

Eigen::Vector2d centred_of(const Grid& g, double col, double row) {
  return {col - 0.5 * (g.width - 1), row - 0.5 * (g.height - 1)};
}

// The matched-filter kernel of the path at full-resolution pixel (col, row).
void build_kernel(const StreakMotion& motion, const Grid& g, double col, double row,
                  StreakWorkspace::Kernel& k) {
  const Eigen::Vector2d at = centred_of(g, col, row);
  const double length_binned = streak_length_px(motion, at) / kStreakBin;
  const std::size_t steps = std::min(
      kMaxTemplateSteps, static_cast<std::size_t>(std::ceil(length_binned / kKernelStepPx)) + 1);
  k.count = 0;
  const float weight = 1.0f / static_cast<float>(steps);
  for (std::size_t s = 0; s < steps; ++s) {
    const double frac = steps > 1 ? static_cast<double>(s) / static_cast<double>(steps - 1) : 0.5;
    const Eigen::Vector2d o = streak_offset_px(motion, at, (frac - 0.5) * motion.exposure_s);
    const auto dc = static_cast<std::int16_t>(std::lround(o.x() / kStreakBin));
    const auto dr = static_cast<std::int16_t>(std::lround(o.y() / kStreakBin));
    bool merged = false;
    for (std::size_t t = k.count; t-- > 0;) {
      if (k.taps[t].dc == dc && k.taps[t].dr == dr) {
        k.taps[t].weight += weight;
        merged = true;
        break;
      }
    }
    if (!merged && k.count < kMaxStreakTaps) k.taps[k.count++] = {dc, dr, weight};
  }
}

// The kernel of tile (tx, ty) of the binned grid, built when its tile row is first needed.
const StreakWorkspace::Kernel& tile_kernel(const StreakMotion& motion, const Grid& g,
                                           const Grid& bg, std::int32_t tx, std::int32_t ty,
                                           StreakWorkspace& ws) {
  StreakWorkspace::Kernel* row = ws.kernels.data() + (ty % 3) * bg.tiles_x;
  if (row[0].tile_row != ty) {
    for (std::int32_t x = 0; x < bg.tiles_x; ++x) {
      const double col = std::min<double>(g.width - 1, (x + 0.5) * kTileSizePx - 0.5);
      const double r = std::min<double>(g.height - 1, (ty + 0.5) * kTileSizePx - 0.5);
      build_kernel(motion, g, col, r, row[x]);
      row[x].tile_row = ty;
    }
  }
  return row[tx];
}

// Matched-filter response of binned row j into `out` (samples outside the frame count as 0, the
// background): per tap a shifted, weighted copy of one smoothed row, tile by tile.
void response_row(const StreakMotion& motion, const Grid& g, const Grid& bg, std::int32_t j,
                  StreakWorkspace& ws, float* out) {
  const std::int32_t bw = bg.width, bh = bg.height;
  const float* s = ws.scratch.data();
  std::fill_n(out, bw, 0.0f);
  const std::int32_t ty = j / bg.tile_px;
  for (std::int32_t tx = 0; tx < bg.tiles_x; ++tx) {
    const StreakWorkspace::Kernel& k = tile_kernel(motion, g, bg, tx, ty, ws);
    const std::int32_t i0 = tx * bg.tile_px, i1 = std::min(bw, (tx + 1) * bg.tile_px);
    for (std::size_t t = 0; t < k.count; ++t) {
      const StreakWorkspace::Tap tap = k.taps[t];
      const std::int32_t r = j + tap.dr;
      if (r < 0 || r >= bh) continue;
      const std::int32_t a = std::max(i0, -tap.dc), b = std::min(i1, bw - tap.dc);
      const float* in = s + r * bw + tap.dc;
      for (std::int32_t i = a; i < b; ++i) out[i] += tap.weight * in[i];
    }
  }
}

// The matched-filter response tile row by tile row (each with the row above and below it for
// the maxima), each tile's robust response sigma, and the local maxima above threshold as
// candidates (sub-pixel peak), best first.
std::size_t collect_candidates(const StreakMotion& motion, const Grid& g, const Grid& bg,
                               float threshold_sigma, StreakWorkspace& ws, bool& truncated) {
  const std::int32_t bw = bg.width, bh = bg.height;
  std::size_t n = 0;
  for (auto& k : ws.kernels) k.tile_row = -1;
  for (std::int32_t ty = 0; ty < bg.tiles_y; ++ty) {
    const std::int32_t j0 = ty * bg.tile_px, j1 = std::min(bh, (ty + 1) * bg.tile_px);
    // Band row b holds binned row j0 - 1 + b.
    const auto band = [&](std::int32_t j) { return ws.response.data() + (j - j0 + 1) * bw; };
    for (std::int32_t j = std::max(0, j0 - 1); j < std::min(bh, j1 + 1); ++j) {
      response_row(motion, g, bg, j, ws, band(j));
    }
    for (std::int32_t tx = 0; tx < bg.tiles_x; ++tx) {
      const std::int32_t i0 = tx * bg.tile_px, i1 = std::min(bw, (tx + 1) * bg.tile_px);
      std::size_t m = 0;
      for (std::int32_t j = j0; j < j1; j += 2) {
        for (std::int32_t i = i0; i < i1 && m < kTileSamples; i += 4) ws.samples[m++] = band(j)[i];
      }
      float level = 0.0f, sigma = 0.0f;
      if (m > 0) robust_level(ws.samples.data(), m, level, sigma);
      ws.tile_response_sigma[ty * bg.tiles_x + tx] = std::max(sigma, 1e-6f);
    }
    for (std::int32_t j = std::max(1, j0); j < std::min(bh - 1, j1); ++j) {
      const float* up = band(j - 1);
      const float* r = band(j);
      const float* down = band(j + 1);
      for (std::int32_t i = 1; i + 1 < bw; ++i) {
        const float sigma = ws.tile_response_sigma[ty * bg.tiles_x + i / bg.tile_px];
        const float v = r[i];
        if (v < threshold_sigma * sigma) continue;
        // Strict towards the preceding neighbours so that a plateau gives one maximum.
        if (!(v > r[i - 1] && v >= r[i + 1] && v > up[i - 1] && v > up[i] && v > up[i + 1] &&
              v >= down[i - 1] && v >= down[i] && v >= down[i + 1])) {
          continue;
        }
        if (n == kMaxStreakCandidates) {
          truncated = true;
          continue;
        }
        // The parabola's vertex through the maximum and its neighbours, per axis.
        const auto vertex = [](float before, float at, float after) {
          const float curvature = before - 2.0f * at + after;
          return curvature < 0.0f ? std::clamp(0.5f * (before - after) / curvature, -0.5f, 0.5f)
                                  : 0.0f;
        };
        ws.candidates[n++] = {static_cast<float>(i) + vertex(r[i - 1], v, r[i + 1]),
                              static_cast<float>(j) + vertex(up[i], v, down[i]), v / sigma};
      }
    }
  }
  std::sort(ws.candidates.begin(), ws.candidates.begin() + static_cast<std::ptrdiff_t>(n),
            [](const auto& a, const auto& b) { return a.score > b.score; });
  return n;
}

double distance_to_segment(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                           const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0.0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (p - (a + t * ab)).norm();
}

// Whether `p` lies where an accepted star's matched-filter response still reaches: its streak
// extended by its length on each side (the correlation of two streaks) and widened by the
// response's spread at its strength.
bool inside_accepted(const Eigen::Vector2d& p, const StreakResult& result) {
  for (const StreakStar& s : result.stars) {
    const Eigen::Vector2d mid(s.col_px, s.row_px);
    const Eigen::Vector2d u(s.direction_x, s.direction_y);
    const double reach =
        kSuppressSlackPx +
        kResponseSigmaPx * std::sqrt(2.0 * std::log(std::max(1.0, double{s.detection_sigma})));
    const double half = double{s.length_px} + reach;
    if (distance_to_segment(p, mid - half * u, mid + half * u) < reach) return true;
  }
  return false;
}

// The PSF (a Gaussian of sigma px) tabulated against the offset u from its centre, 1/16 px
// apart over +-kPsfTableReachPx: its cumulative, its density (per px) and the density's slope.
constexpr std::int32_t kPsfTablePerPx = 16;
constexpr double kPsfTableStepPx = 1.0 / kPsfTablePerPx;
constexpr double kPsfTableReachPx = 0.5 * (kPsfTableSize - 1) * kPsfTableStepPx;
static_assert(kPsfTableReachPx >= kPsfReachSigmas * 4.0 + 2.0, "table covers the widest PSF box");
void fill_psf_table(double sigma, StreakWorkspace& ws) {
  if (ws.psf_sigma_px == sigma) return;  // filled for this PSF already
  ws.psf_sigma_px = sigma;
  for (std::size_t i = 0; i < kPsfTableSize; ++i) {
    const double u = static_cast<double>(i) * kPsfTableStepPx - kPsfTableReachPx;
    ws.psf_cdf[i] = 0.5 * (1.0 + std::erf(u / sigma * kSqrtHalf));
    ws.psf_pdf[i] = kInvSqrtTwoPi / sigma * std::exp(-0.5 * u * u / (sigma * sigma));
    ws.psf_pdf_slope[i] = -u / (sigma * sigma) * ws.psf_pdf[i];
  }
}

// Fractions of the PSF centred at c in pixels first .. first + n - 1 and their derivatives with
// respect to c. The pixel edges are whole pixels apart, so all fall at the same place between
// table points: cubic Hermite with one set of weights (errors below 1e-7).
void pixel_fractions(const StreakWorkspace& ws, double c, std::int32_t first, std::int32_t n,
                     double* frac, double* dfrac) {
  const double x = (first - 0.5 - c + kPsfTableReachPx) * kPsfTablePerPx;
  const double floor_x = std::floor(x);
  const double t = x - floor_x, t2 = t * t, v = 1.0 - t;
  const double h00 = (1.0 + 2.0 * t) * v * v, h01 = t2 * (3.0 - 2.0 * t);
  const double h10 = kPsfTableStepPx * t * v * v, h11 = kPsfTableStepPx * t2 * (t - 1.0);
  // Edges outside the table (not reached by a PSF box) are clamped to its ends.
  const auto at = [&](std::int32_t k, double& cdf, double& pdf) {
    const std::int64_t i = std::clamp<std::int64_t>(
        static_cast<std::int64_t>(floor_x) + std::int64_t{k} * kPsfTablePerPx, 0,
        static_cast<std::int64_t>(kPsfTableSize) - 2);
    const auto u = static_cast<std::size_t>(i);
    cdf = h00 * ws.psf_cdf[u] + h01 * ws.psf_cdf[u + 1] + h10 * ws.psf_pdf[u] +
          h11 * ws.psf_pdf[u + 1];
    pdf = h00 * ws.psf_pdf[u] + h01 * ws.psf_pdf[u + 1] + h10 * ws.psf_pdf_slope[u] +
          h11 * ws.psf_pdf_slope[u + 1];
  };
  double lower = 0.0, g_lower = 0.0;
  at(0, lower, g_lower);
  for (std::int32_t k = 0; k < n; ++k) {
    double upper = 0.0, g_upper = 0.0;
    at(k + 1, upper, g_upper);
    frac[k] = upper - lower;
    dfrac[k] = g_lower - g_upper;
    lower = upper;
    g_lower = g_upper;
  }
}

// The fit window: rows r0 .. r0 + rows - 1, row j holding columns [col_begin[j], col_end[j])
// as cells window_offset[j] ...; its planes in ws.scratch.
struct Window {
  std::int32_t r0 = 0, rows = 0;
  std::size_t cells = 0;
  float* model = nullptr;
  float* d_model_x = nullptr;
  float* d_model_y = nullptr;
  float* half_model = nullptr;
  float* value = nullptr;     // minus background
  float* variance = nullptr;  // the background's
};

// The window of the pixels within `margin` (a square's half side) of the path through `start`
// (ws.path[0, steps)); false when it exceeds the window's capacity.
bool build_window(const Grid& g, const Eigen::Vector2d& start, std::size_t steps, double margin,
                  StreakWorkspace& ws, Window& win) {
  double lo = start.y(), hi = start.y();
  for (std::size_t s = 0; s < steps; ++s) {
    lo = std::min(lo, start.y() + ws.path[s].y());
    hi = std::max(hi, start.y() + ws.path[s].y());
  }
  win.r0 = std::max(0, static_cast<std::int32_t>(std::floor(lo - margin)));
  const std::int32_t r1 = std::min(g.height - 1, static_cast<std::int32_t>(std::ceil(hi + margin)));
  win.rows = r1 - win.r0 + 1;
  if (win.rows <= 0 || static_cast<std::size_t>(win.rows) > kMaxStreakWindowRows) return false;
  std::fill_n(ws.window_col_begin.begin(), win.rows, g.width);
  std::fill_n(ws.window_col_end.begin(), win.rows, 0);
  for (std::size_t s = 0; s < steps; ++s) {
    const Eigen::Vector2d c = start + ws.path[s];
    const std::int32_t c0 = std::max(0, static_cast<std::int32_t>(std::floor(c.x() - margin)));
    const std::int32_t c1 =
        std::min(g.width, static_cast<std::int32_t>(std::ceil(c.x() + margin)) + 1);
    const std::int32_t j0 = std::max(win.r0, static_cast<std::int32_t>(std::floor(c.y() - margin)));
    const std::int32_t j1 = std::min(r1, static_cast<std::int32_t>(std::ceil(c.y() + margin)));
    for (std::int32_t r = j0; r <= j1; ++r) {
      const std::size_t j = static_cast<std::size_t>(r - win.r0);
      ws.window_col_begin[j] = std::min(ws.window_col_begin[j], c0);
      ws.window_col_end[j] = std::max(ws.window_col_end[j], c1);
    }
  }
  win.cells = 0;
  for (std::size_t j = 0; j < static_cast<std::size_t>(win.rows); ++j) {
    ws.window_col_end[j] = std::max(ws.window_col_end[j], ws.window_col_begin[j]);
    ws.window_offset[j] = static_cast<std::uint32_t>(win.cells);
    win.cells += static_cast<std::size_t>(ws.window_col_end[j] - ws.window_col_begin[j]);
  }
  if (win.cells == 0 || win.cells > kMaxStreakWindowCells) return false;
  float* plane = ws.scratch.data();
  for (float** p :
       {&win.model, &win.d_model_x, &win.d_model_y, &win.half_model, &win.value, &win.variance}) {
    *p = plane;
    plane += kMaxStreakWindowCells;
  }
  return true;
}

// The template (unit flux along the path through `mid`) and its position derivatives over the
// window; half_model holds the first half of the exposure.
void render_template(std::size_t steps, const Eigen::Vector2d& mid, double sigma, const Window& win,
                     StreakWorkspace& ws) {
  std::fill_n(win.model, win.cells, 0.0f);
  std::fill_n(win.d_model_x, win.cells, 0.0f);
  std::fill_n(win.d_model_y, win.cells, 0.0f);
  std::fill_n(win.half_model, win.cells, 0.0f);
  const double reach = kPsfReachSigmas * sigma;
  const double weight = 1.0 / static_cast<double>(steps);
  std::array<double, kMaxPsfBox> fc{}, dfc{}, fr{}, dfr{};
  for (std::size_t s = 0; s < steps; ++s) {
    const Eigen::Vector2d c = mid + ws.path[s];
    const auto i0 = static_cast<std::int32_t>(std::floor(c.x() - reach));
    const auto i1 = static_cast<std::int32_t>(std::ceil(c.x() + reach));
    const std::int32_t j0 = std::max(win.r0, static_cast<std::int32_t>(std::floor(c.y() - reach)));
    const std::int32_t j1 =
        std::min(win.r0 + win.rows - 1, static_cast<std::int32_t>(std::ceil(c.y() + reach)));
    if (j0 > j1) continue;
    const std::int32_t nc = i1 - i0 + 1, nr = j1 - j0 + 1;
    pixel_fractions(ws, c.x(), i0, nc, fc.data(), dfc.data());
    pixel_fractions(ws, c.y(), j0, nr, fr.data(), dfr.data());
    const bool first_half = 2 * s + 1 < steps;
    for (std::int32_t j = 0; j < nr; ++j) {
      const std::size_t wj = static_cast<std::size_t>(j0 - win.r0 + j);
      const std::int32_t a = std::max(i0, ws.window_col_begin[wj]);
      const std::int32_t b = std::min(i1 + 1, ws.window_col_end[wj]);
      if (a >= b) continue;
      const std::size_t cell = ws.window_offset[wj] + (a - ws.window_col_begin[wj]);
      const double wr = weight * fr[j], wdr = weight * dfr[j];
      float* model = win.model + cell;
      float* dx = win.d_model_x + cell;
      float* dy = win.d_model_y + cell;
      float* half = win.half_model + cell;
      for (std::int32_t i = a; i < b; ++i) {
        const std::int32_t f = i - i0;
        const auto m = static_cast<float>(wr * fc[f]);
        *model++ += m;
        *dx++ += static_cast<float>(wr * dfc[f]);
        *dy++ += static_cast<float>(wdr * fc[f]);
        if (first_half) *half += m;
        ++half;
      }
    }
  }
}

constexpr std::uint8_t kMaskedBit = 1;     // left out of the fit (a spike)
constexpr std::uint8_t kSaturatedBit = 2;  // at the saturation level

// The window's background-subtracted values and background variances, once per fit; the mask
// cleared, saturated pixels and lone spikes marked (a spike left in drags the fit: it is
// masked after convergence otherwise, too late for a fit it pulled away).
void load_window(const Pixels& px, const Grid& g, const Window& win, float saturation_adu,
                 double gain, bool spikes_out, StreakWorkspace& ws) {
  for (std::int32_t j = 0; j < win.rows; ++j) {
    const std::int32_t r = win.r0 + j;
    tile_row(ws.tile_background_adu.data(), g, r, ws.row_background.data());
    tile_row(ws.tile_sigma_adu.data(), g, r, ws.row_sigma.data());
    std::size_t k = ws.window_offset[j];
    for (std::int32_t c = ws.window_col_begin[j]; c < ws.window_col_end[j]; ++c, ++k) {
      const float raw = px.at(c, r);
      const StreakWorkspace::TileCoord& at = ws.column_tiles[c];
      const float background = along_row(ws.row_background.data(), g, at);
      const float value = raw - background;
      win.value[k] = value;
      const float sig = along_row(ws.row_sigma.data(), g, at);
      win.variance[k] = sig * sig;
      ws.masked[k] = raw >= saturation_adu ? kSaturatedBit : 0;
      // Only a pixel above kSpikeSigma of the background's noise can be a spike.
      if (spikes_out && value > static_cast<float>(kSpikeSigma) * sig &&
          lone_spike(px, g, c, r, value, background,
                     std::sqrt(sig * sig + value / static_cast<float>(gain)))) {
        ws.masked[k] |= kMaskedBit;
      }
    }
  }
}

// Noise variance of window cell k under a model of `model_adu` (its shot noise added).
double variance_at(const Window& win, std::size_t k, double model_adu, double gain) {
  return double{win.variance[k]} + std::max(0.0, model_adu) / gain;
}

// Masks the window pixels whose data exceed the fitted streak by more than kSpikeSigma of their
// noise; their count.
std::size_t mask_spikes(const Window& win, double flux, double back, double gain,
                        StreakWorkspace& ws) {
  std::size_t count = 0;
  for (std::size_t k = 0; k < win.cells; ++k) {
    const double t = win.model[k];
    if (t <= 0.0 || (ws.masked[k] & kMaskedBit) != 0) continue;
    const double var = variance_at(win, k, flux * t, gain);
    if (double{win.value[k]} - flux * t - back > kSpikeSigma * std::sqrt(var)) {
      ws.masked[k] |= kMaskedBit;
      ++count;
    }
  }
  return count;
}

struct FitOutcome {
  bool ok = false;
  bool one_sided = false;  // the halves test failed at the start already
  Eigen::Vector2d mid = Eigen::Vector2d::Zero();
  double flux = 0.0;
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  double flux_sigma = 0.0;
  double half_fraction = 0.0;
  bool saturated = false;
};

// The smaller half's share of the flux fitted to each half of the template separately.
struct HalfSums {
  double hh = 0.0, dh = 0.0, gg = 0.0, dg = 0.0;
  void add(double w, double data, double t, double h) {
    const double g = t - h;
    hh += w * h * h;
    dh += w * data * h;
    gg += w * g * g;
    dg += w * data * g;
  }
  double fraction() const {
    const double a1 = hh > 0.0 ? dh / hh : 0.0;
    const double a2 = gg > 0.0 ? dg / gg : 0.0;
    return a1 + a2 > 0.0 ? std::min(a1, a2) / (a1 + a2) : 0.0;
  }
};

// The halves test of the fitted streak (the template as rendered, shot-noise weights).
double half_fraction(const Window& win, double flux, double back, double gain,
                     const StreakWorkspace& ws) {
  HalfSums halves;
  for (std::size_t k = 0; k < win.cells; ++k) {
    const double t = win.model[k];
    if (t <= 0.0 || (ws.masked[k] & kMaskedBit) != 0) continue;
    halves.add(1.0 / variance_at(win, k, flux * t, gain), double{win.value[k]} - back, t,
               win.half_model[k]);
  }
  return halves.fraction();
}

// Gauss-Newton fit of position, flux and a residual background to the streak near `start`.
FitOutcome fit_streak(const Pixels& px, const Grid& g, const StreakConfig& config,
                      const StreakMotion& motion, const Eigen::Vector2d& start,
                      float saturation_adu, StreakWorkspace& ws) {
  FitOutcome out;
  const Eigen::Vector2d at = centred_of(g, start.x(), start.y());
  const double length = streak_length_px(motion, at);
  const double sigma = config.psf_sigma_px;
  // An even number of points, each in the middle of its equal share of the exposure (so the
  // template is as long as the streak, and its halves are the exposure's).
  const std::size_t steps = std::min(
      kMaxTemplateSteps,
      2 * static_cast<std::size_t>(std::ceil(0.5 * length / (kFitStepSigmas * sigma))) + 2);
  for (std::size_t s = 0; s < steps; ++s) {
    const double frac = (static_cast<double>(s) + 0.5) / static_cast<double>(steps);
    ws.path[s] = streak_offset_px(motion, at, (frac - 0.5) * motion.exposure_s);
  }
  Window win;
  if (!build_window(g, start, steps, kPsfReachSigmas * sigma + kMaxFitStepPx + 1.0, ws, win)) {
    return out;
  }
  const double gain = std::max(1e-3, double{config.gain_e_per_adu});
  Eigen::Vector2d mid = start;
  double flux = 0.0, back = 0.0;
  bool first = true;
  load_window(px, g, win, saturation_adu, gain, length >= kMinSpikeStreakPx, ws);
  // Two passes: the second after masking the pixels the first one could not explain (a hot
  // pixel or a particle hit on the streak).
  bool masked_pass = false;
  for (int iter = 0; iter < config.max_iterations; ++iter) {
    render_template(steps, mid, sigma, win, ws);
    if (first) {
      // Linear start for the flux at the detected position (background-limited weights); a
      // candidate whose flux there is far below min_snr, or whose light is nearly all in one
      // half of the streak (a hot pixel, a particle hit), is not worth the iterations.
      double st = 0.0, tt = 0.0;
      HalfSums halves;
      for (std::size_t k = 0; k < win.cells; ++k) {
        const double t = win.model[k];
        if (t <= 0.0 || (ws.masked[k] & kMaskedBit) != 0) continue;
        const double w = 1.0 / double{win.variance[k]};
        st += w * double{win.value[k]} * t;
        tt += w * t * t;
        halves.add(w, win.value[k], t, win.half_model[k]);
      }
      if (!(tt > 0.0) || st / std::sqrt(tt) < kStartSnrFraction * double{config.min_snr}) {
        return out;
      }
      if (halves.fraction() < kStartHalfFraction * double{config.min_half_fraction}) {
        out.one_sided = true;
        return out;
      }
      flux = st / tt;
      first = false;
    }
    // The normal equations of (x, y, flux, background), lower triangle.
    double n[4][4] = {};
    double rhs[4] = {};
    out.saturated = false;
    for (std::size_t k = 0; k < win.cells; ++k) {
      const double t = win.model[k];
      if (t <= 0.0 || (ws.masked[k] & kMaskedBit) != 0) continue;
      if ((ws.masked[k] & kSaturatedBit) != 0) out.saturated = true;
      const double d = win.value[k];
      const double w = 1.0 / variance_at(win, k, flux * t, gain);
      const double jac[4] = {flux * double{win.d_model_x[k]}, flux * double{win.d_model_y[k]}, t,
                             1.0};
      const double wres = w * (d - flux * t - back);
      for (int a = 0; a < 4; ++a) {
        const double wa = w * jac[a];
        for (int b = 0; b <= a; ++b) n[a][b] += wa * jac[b];
        rhs[a] += wres * jac[a];
      }
    }
    Eigen::Matrix4d full;
    for (int a = 0; a < 4; ++a) {
      for (int b = 0; b <= a; ++b) full(a, b) = full(b, a) = n[a][b];
    }
    const Eigen::LDLT<Eigen::Matrix4d> ldlt(full);
    if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().array() > 0.0).all()) return out;
    Eigen::Vector4d step = ldlt.solve(Eigen::Vector4d(rhs[0], rhs[1], rhs[2], rhs[3]));
    const double move = step.head<2>().norm();
    if (move > kMaxFitStepPx) step.head<2>() *= kMaxFitStepPx / move;
    mid += step.head<2>();
    flux += step(2);
    back += step(3);
    if (!(flux > 0.0) || (mid - start).norm() > 0.5 * length + 3.0 * kMaxFitStepPx) return out;
    const Eigen::Matrix4d cov = ldlt.solve(Eigen::Matrix4d::Identity());
    out.mid = mid;
    out.flux = flux;
    out.cov = cov.topLeftCorner<2, 2>();
    out.flux_sigma = std::sqrt(std::max(0.0, cov(2, 2)));
    // A candidate still below min_snr after kSettleIterations would be dropped anyway.
    if (iter >= kSettleIterations && out.flux < double{config.min_snr} * out.flux_sigma) return out;
    // Converged: the step is below kConvergedPx or a fifth of the position's own uncertainty.
    if (move < kConvergedPx || move * move < 0.04 * out.cov.trace()) {
      if (masked_pass || mask_spikes(win, flux, back, gain, ws) == 0) {
        out.half_fraction = half_fraction(win, flux, back, gain, ws);
        out.ok = true;
        return out;
      }
      masked_pass = true;
      iter = -1;
    }
  }
  return out;
}

bool config_valid(const StreakConfig& c) {
  return c.threshold_sigma > 0.0f && c.psf_sigma_px >= 0.3f && c.psf_sigma_px <= 4.0f &&
         c.gain_e_per_adu > 0.0f && c.min_half_fraction >= 0.0f && c.min_half_fraction < 0.5f &&
         c.min_snr >= 0.0f && c.max_iterations > 0 && c.max_iterations <= 50;
}

Grid frame_grid(const hal::FrameView& frame) {
  Grid g;
  g.width = static_cast<std::int32_t>(frame.width_px);
  g.height = static_cast<std::int32_t>(frame.height_px);
  g.tile_px = static_cast<std::int32_t>(kTileSizePx);
  g.tiles_x = (g.width + g.tile_px - 1) / g.tile_px;
  g.tiles_y = (g.height + g.tile_px - 1) / g.tile_px;
  return g;
}

Grid binned_grid(const Grid& g) {
  Grid b;
  b.width = g.width / static_cast<std::int32_t>(kStreakBin);
  b.height = g.height / static_cast<std::int32_t>(kStreakBin);
  b.tile_px = static_cast<std::int32_t>(kStreakTileBinnedPx);
  b.tiles_x = (b.width + b.tile_px - 1) / b.tile_px;
  b.tiles_y = (b.height + b.tile_px - 1) / b.tile_px;
  return b;
}

}  // namespace

Status<StreakError> find_streaks(const hal::FrameView& frame, const StreakMotion& motion,
                                 const StreakConfig& config, StreakWorkspace& ws,
                                 StreakResult& result) {
  result = StreakResult{};
  if (!config_valid(config) || !(motion.exposure_s > 0.0) || !(motion.focal_x_px > 0.0) ||
      !(motion.focal_y_px > 0.0) || !motion.rate_cam_rad_per_s.allFinite() ||
      !motion.rate_change_cam_rad_per_s2.allFinite()) {
    return StreakError::kInvalidConfig;
  }
  Pixels px;
  if (const auto checked = check_frame(frame, px); !checked.ok()) return checked.error();
  const Grid g = frame_grid(frame);
  const Grid bg = binned_grid(g);
  for (const double col : {0.0, g.width - 1.0}) {
    for (const double row : {0.0, g.height - 1.0}) {
      if (streak_length_px(motion, centred_of(g, col, row)) > kMaxStreakLengthPx) {
        return StreakError::kStreakTooLong;
      }
    }
  }
  const float saturation = config.saturation_adu != 0
                               ? static_cast<float>(config.saturation_adu)
                               : static_cast<float>((1u << frame.significant_bits) - 1u);

  estimate_background(px, g, ws);
  // Lone spikes are told from stars by the streak's length (see lone_spike).
  prepare_binned(px, g, bg.width, bg.height,
                 streak_length_px(motion, Eigen::Vector2d::Zero()) >= kMinSpikeStreakPx, ws);
  fill_psf_table(config.psf_sigma_px, ws);
  std::array<float, kMaxStreakTiles> noise{};
  const auto tiles = static_cast<std::size_t>(g.tiles_x * g.tiles_y);
  std::copy_n(ws.tile_sigma_adu.begin(), tiles, noise.begin());
  result.median_noise_adu = median_in_place(noise.data(), tiles);

  const std::size_t n =
      collect_candidates(motion, g, bg, config.threshold_sigma, ws, result.truncated);
  result.candidates = static_cast<std::uint32_t>(n);
  const double margin = config.border_margin_px;
  for (std::size_t c = 0; c < n; ++c) {
    const StreakWorkspace::Candidate& cand = ws.candidates[c];
    const Eigen::Vector2d start(kStreakBin * double{cand.col} + 0.5,
                                kStreakBin * double{cand.row} + 0.5);
    if (inside_accepted(start, result)) {
      ++result.suppressed;
      continue;
    }
    const FitOutcome fit = fit_streak(px, g, config, motion, start, saturation, ws);
    if (fit.one_sided) {
      ++result.one_sided_dropped;
      continue;
    }
    if (!fit.ok || fit.flux_sigma <= 0.0 || fit.flux / fit.flux_sigma < double{config.min_snr}) {
      ++result.fit_failed;
      continue;
    }
    if (fit.half_fraction < double{config.min_half_fraction}) {
      ++result.one_sided_dropped;
      continue;
    }
    if (inside_accepted(fit.mid, result)) {
      ++result.suppressed;
      continue;
    }
    if (result.stars.full()) {
      result.truncated = true;
      break;
    }
    StreakStar s;
    s.col_px = fit.mid.x();
    s.row_px = fit.mid.y();
    const Eigen::Vector2d at = centred_of(g, s.col_px, s.row_px);
    s.x_px = at.x();
    s.y_px = at.y();
    const double half_t = 0.5 * motion.exposure_s;
    const Eigen::Vector2d a = streak_offset_px(motion, at, -half_t);
    const Eigen::Vector2d b = streak_offset_px(motion, at, half_t);
    const Eigen::Vector2d chord = b - a;
    s.length_px = static_cast<float>(chord.norm());
    const Eigen::Vector2d u =
        chord.norm() > 0.0 ? Eigen::Vector2d(chord / chord.norm()) : Eigen::Vector2d::UnitX();
    s.direction_x = static_cast<float>(u.x());
    s.direction_y = static_cast<float>(u.y());
    const Eigen::Vector2d v(-u.y(), u.x());
    s.cov_xx_px2 = fit.cov(0, 0);
    s.cov_xy_px2 = fit.cov(0, 1);
    s.cov_yy_px2 = fit.cov(1, 1);
    s.sigma_along_px = std::sqrt(std::max(0.0, u.dot(fit.cov * u)));
    s.sigma_across_px = std::sqrt(std::max(0.0, v.dot(fit.cov * v)));
    s.flux_adu = static_cast<float>(fit.flux);
    s.snr = static_cast<float>(fit.flux / fit.flux_sigma);
    s.detection_sigma = cand.score;
    if (fit.saturated) s.flags |= kFlagSaturated;
    for (const Eigen::Vector2d& end :
         {Eigen::Vector2d(fit.mid + a), Eigen::Vector2d(fit.mid + b)}) {
      if (end.x() < margin || end.y() < margin || end.x() > g.width - 1 - margin ||
          end.y() > g.height - 1 - margin) {
        s.flags |= kFlagBorder;
      }
    }
    if (!result.stars.push_back(s)) break;
  }
  std::sort(result.stars.begin(), result.stars.end(),
            [](const StreakStar& l, const StreakStar& r) { return l.flux_adu > r.flux_adu; });
  return Status<StreakError>::success();
}

Status<StreakError> estimate_streak_motion(const hal::FrameView& frame, double exposure_s,
                                           double focal_x_px, double focal_y_px,
                                           StreakWorkspace& ws, StreakMotion& motion) {
  if (!(exposure_s > 0.0) || !(focal_x_px > 0.0) || !(focal_y_px > 0.0)) {
    return StreakError::kInvalidConfig;
  }
  Pixels px;
  if (const auto checked = check_frame(frame, px); !checked.ok()) return checked.error();
  const Grid g = frame_grid(frame);
  const Grid bg = binned_grid(g);
  estimate_background(px, g, ws);
  // A round star that lone_spike takes for a spike (a PSF of sigma < 0.8 px unstreaked) is no
  // streak either.
  prepare_binned(px, g, bg.width, bg.height, true, ws);
  // The smoothed binned noise per tile: binning adds 4 pixel variances, the binomial
  // smoothing keeps (3/8)^2 of them.
  constexpr float kSmoothedNoise = 2.0f * 0.375f;
  const std::int32_t bw = bg.width, bh = bg.height;
  const auto threshold_at = [&](std::int32_t c, std::int32_t r) {
    return kMotionThresholdSigma * kSmoothedNoise *
           static_cast<float>(
               bilinear(ws.tile_sigma_adu.data(), g, kStreakBin * c + 0.5, kStreakBin * r + 0.5));
  };
  // The binned frame minus the threshold: a pixel is above it when >= 0, and visited ones are
  // marked by -1 - value (so below it).
  float* s = ws.scratch.data();
  for (std::int32_t j = 0; j < bh; ++j) {
    tile_row(ws.tile_sigma_adu.data(), g, kStreakBin * j + 0.5, ws.row_sigma.data());
    for (std::int32_t i = 0; i < bw; ++i) {
      const std::int32_t c = kStreakBin * i;
      const float sigma = 0.5f * (along_row(ws.row_sigma.data(), g, ws.column_tiles[c]) +
                                  along_row(ws.row_sigma.data(), g, ws.column_tiles[c + 1]));
      s[j * bw + i] -= kMotionThresholdSigma * kSmoothedNoise * sigma;
    }
  }
  struct Blob {
    double sum = 0.0, length_px = 0.0, angle2_c = 0.0, angle2_s = 0.0;
    bool elongated = false;
  };
  std::array<Blob, kMotionStars> best{};
  std::size_t best_count = 0;
  for (std::int32_t j = 0; j < bh; ++j) {
    for (std::int32_t i = 0; i < bw; ++i) {
      if (s[j * bw + i] < 0.0f) continue;
      // Flood fill (4-connected) with the fixed stack; a blob too large for it is left out.
      double m0 = 0.0, mc = 0.0, mr = 0.0, mcc = 0.0, mrr = 0.0, mcr = 0.0;
      std::size_t top = 0, area = 0;
      bool overflow = false;
      ws.stack[top++] = static_cast<std::uint32_t>(j * bw + i);
      s[j * bw + i] = -1.0f - s[j * bw + i];
      while (top > 0) {
        const std::uint32_t at = ws.stack[--top];
        const auto c = static_cast<std::int32_t>(at % bw), r = static_cast<std::int32_t>(at / bw);
        const double v = double{-1.0f - s[at]} + double{threshold_at(c, r)};
        const double dc = c - i, dr = r - j;
        m0 += v;
        mc += v * dc;
        mr += v * dr;
        mcc += v * dc * dc;
        mrr += v * dr * dr;
        mcr += v * dc * dr;
        ++area;
        const std::int32_t nc[4] = {c - 1, c + 1, c, c};
        const std::int32_t nr[4] = {r, r, r - 1, r + 1};
        for (int k = 0; k < 4; ++k) {
          if (nc[k] < 0 || nc[k] >= bw || nr[k] < 0 || nr[k] >= bh) continue;
          const std::uint32_t n = static_cast<std::uint32_t>(nr[k] * bw + nc[k]);
          if (s[n] < 0.0f) continue;
          s[n] = -1.0f - s[n];
          if (top == ws.stack.size()) {
            overflow = true;
            continue;
          }
          ws.stack[top++] = n;
        }
      }
      if (overflow || area < 4 || !(m0 > 0.0)) continue;
      const double cc = mcc / m0 - (mc / m0) * (mc / m0);
      const double rr = mrr / m0 - (mr / m0) * (mr / m0);
      const double cr = mcr / m0 - (mc / m0) * (mr / m0);
      const double half_trace = 0.5 * (cc + rr);
      const double root = std::sqrt(std::max(0.0, 0.25 * (cc - rr) * (cc - rr) + cr * cr));
      const double major = half_trace + root, minor = std::max(half_trace - root, 1e-9);
      // A uniform streak of length L adds L^2 / 12 along it; binned px to px: x 2.
      const double length_px = kStreakBin * std::sqrt(12.0 * std::max(0.0, major - minor));
      const bool elongated =
          std::sqrt(major / minor) >= kMinElongation && length_px >= kMinMotionLengthPx;
      const double angle2 = std::atan2(2.0 * cr, cc - rr);  // twice the major axis angle
      const Blob blob{m0, length_px, std::cos(angle2), std::sin(angle2), elongated};
      // Keep the brightest kMotionStars, round or not (insertion into a sorted list).
      std::size_t pos = best_count;
      while (pos > 0 && best[pos - 1].sum < blob.sum) --pos;
      if (pos >= kMotionStars) continue;
      for (std::size_t k = std::min(best_count, kMotionStars - 1); k > pos; --k)
        best[k] = best[k - 1];
      best[pos] = blob;
      best_count = std::min(best_count + 1, kMotionStars);
    }
  }
  // A streaked frame streaks every star the same way; a frame of round stars has a few elongated
  // blobs too (blends, a star beside a hot pixel), each its own way. Motion needs most of the
  // brightest stars elongated and their directions to agree: before this rule, two blends on a
  // still frame were taken for a 4-8 px streak, and the streak search then measured round stars
  // as streaks (a level factory calibration with the gyro-free search: 39 stars, 8.1" residual
  // RMS, against 56 stars and 1.0").
  std::array<double, kMotionStars> lengths{};
  std::size_t elongated_count = 0;
  double c2 = 0.0, s2 = 0.0;
  for (std::size_t k = 0; k < best_count; ++k) {
    if (!best[k].elongated) continue;
    lengths[elongated_count++] = best[k].length_px;
    c2 += best[k].angle2_c;
    s2 += best[k].angle2_s;
  }
  if (elongated_count < kMinMotionStars || 2 * elongated_count <= best_count ||
      std::hypot(c2, s2) < kMinDirectionAgreement * static_cast<double>(elongated_count)) {
    return StreakError::kNoStreaks;
  }
  std::nth_element(lengths.begin(), lengths.begin() + elongated_count / 2,
                   lengths.begin() + elongated_count);
  const double length = lengths[elongated_count / 2];
  const double angle = 0.5 * std::atan2(s2, c2);
  Eigen::Vector2d u(std::cos(angle), std::sin(angle));
  if (u.x() < 0.0 || (u.x() == 0.0 && u.y() < 0.0)) u = -u;
  const Eigen::Vector2d velocity = u * (length / exposure_s);
  motion = StreakMotion{};
  // At the boresight x' = -F_x w_y and y' = F_y w_x (directions turn by -w).
  motion.rate_cam_rad_per_s = {velocity.y() / focal_y_px, -velocity.x() / focal_x_px, 0.0};
  motion.exposure_s = exposure_s;
  motion.focal_x_px = focal_x_px;
  motion.focal_y_px = focal_y_px;
  return Status<StreakError>::success();
}

}  // namespace zenith::firmware
