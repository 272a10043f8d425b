#include "firmware/image/centroid.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

namespace zenith::firmware {

const char* to_string(CentroidError error) {
  switch (error) {
    case CentroidError::kInvalidFrame:
      return "invalid frame (size, stride or data length)";
    case CentroidError::kFrameTooLarge:
      return "frame larger than this build's frame capacity (ZENITH_FRAME_MAX_WIDTH x "
             "ZENITH_FRAME_MAX_HEIGHT)";
    case CentroidError::kUnsupportedBits:
      return "unsupported pixel format or significant bits";
    case CentroidError::kMisaligned:
      return "16-bit frame rows not 2-byte aligned";
    case CentroidError::kInvalidConfig:
      return "centroid configuration out of range";
  }
  return "unknown centroid error";
}

namespace {

// Noise of the 3x3 binomial kernel ([1 2 1] x [1 2 1], weights summing to 16) relative to the
// per-pixel noise, for uncorrelated pixels: sqrt(sum w^2) / sum w = 6 / 16.
constexpr float kSmoothNoiseFactor = 0.375f;
constexpr float kSmoothWeightSum = 16.0f;
constexpr float kMadToSigma = 1.4826f;
// A flat, noiseless tile (or one with all samples equal after quantisation) still gets a
// threshold above its background: the quantisation noise of one ADU, rounded up.
constexpr float kMinSigmaAdu = 0.5f;
constexpr float kClipSigma = 3.0f;  // background and noise from samples within this of the level
constexpr int kClipPasses = 3;
// Labelling again with the threshold times kThresholdRaise when the tables fill, at most this
// often (5 sigma becomes 5, 7.5, ..., 38 sigma).
constexpr float kThresholdRaise = 1.5f;
constexpr int kMaxThresholdRaises = 5;
// A tile whose samples are this often exactly 0 has its noise clipped at the black level.
constexpr double kClippedFraction = 0.05;
// One Gaussian sigma above the median (the upper tail's measure on clipped tiles).
constexpr double kUpperQuantile = 0.8413;
constexpr std::size_t kGuessStride = 4;
// Standard deviation of a unit Gaussian clipped at +-kClipSigma.
constexpr float kClipStdFactor = 0.98658f;
constexpr int kMaxCentroidIterations = 20;
constexpr double kConvergedStepPx = 1e-3;
constexpr float kMaxWindowSigmaPx = 5.0f;
constexpr float kMinWindowSigmaPx = 0.5f;
constexpr int kWindowRadiusSigmas = 4;
constexpr int kMaxWindowRadiusPx = 20;  // kWindowRadiusSigmas * kMaxWindowSigmaPx
constexpr double kBorderWindowSigmas = 3.0;
constexpr std::size_t kMaxSpikesPerStar = 4;
constexpr float kSpikeSigmas = 5.0f;
// A hot pixel lights at most the 3 x 3 smoothed pixels around it; a blob with more holds a star.
constexpr std::uint32_t kMaxHotPixelAreaPx = 9;
constexpr auto kTile = static_cast<std::int32_t>(kTileSizePx);
constexpr auto kStepCol = static_cast<std::int32_t>(kTileSampleStepColPx);
constexpr auto kStepRow = static_cast<std::int32_t>(kTileSampleStepRowPx);

template <typename Pixel>
class FrameRows {
 public:
  explicit FrameRows(const hal::FrameView& frame) : frame_(frame) {}
  const Pixel* row(std::int32_t j) const {
    return reinterpret_cast<const Pixel*>(frame_.data.data() +
                                          static_cast<std::size_t>(j) * frame_.stride_bytes);
  }
  std::int32_t at(std::int32_t i, std::int32_t j) const { return row(j)[i]; }

 private:
  const hal::FrameView& frame_;
};

struct TileGrid {
  std::int32_t tiles_x = 0;
  std::int32_t tiles_y = 0;
};

// Tile index and weight of the upper neighbour for interpolation between tile centres along one
// axis, extrapolated linearly beyond the outer centres (weight below 0 or above 1): under a
// vignetted lens the background falls fastest at the edges, and holding the outer tiles' level
// over the last half tile put it 3-5 % high there (faint stars at the edge were missed).
struct Lerp {
  std::int32_t lower = 0;
  std::int32_t upper = 0;
  float weight_upper = 0.0f;
};

Lerp lerp_axis(double pos_px, std::int32_t tiles) {
  Lerp l;
  if (tiles < 2) return l;
  const double t = (pos_px - (0.5 * kTile - 0.5)) / kTile;
  l.lower = std::clamp(static_cast<std::int32_t>(std::floor(t)), 0, tiles - 2);
  l.upper = l.lower + 1;
  l.weight_upper = static_cast<float>(t - l.lower);
  return l;
}

float bilinear(const float* grid, const TileGrid& g, double col_px, double row_px) {
  const Lerp lx = lerp_axis(col_px, g.tiles_x);
  const Lerp ly = lerp_axis(row_px, g.tiles_y);
  const auto at = [&](std::int32_t tx, std::int32_t ty) { return grid[ty * g.tiles_x + tx]; };
  const float top =
      at(lx.lower, ly.lower) * (1.0f - lx.weight_upper) + at(lx.upper, ly.lower) * lx.weight_upper;
  const float bottom =
      at(lx.lower, ly.upper) * (1.0f - lx.weight_upper) + at(lx.upper, ly.upper) * lx.weight_upper;
  return top * (1.0f - ly.weight_upper) + bottom * ly.weight_upper;
}

// Background level and noise of one tile's samples: a first robust guess from the median and MAD
// of every kGuessStride-th sample, then kClipPasses passes of a kClipSigma-clipped mean and
// standard deviation over all samples (which, unlike the MAD, are not quantised to whole ADU on
// low-noise 8-bit frames). When the lower tail is cut off (kClippedFraction of the samples at
// code 0, a black level at zero), the tail above the median is measured instead: level the
// median, noise its distance to the 84.13th percentile, which is what the detection threshold
// must clear (a clipped standard deviation would understate it).
void estimate_level(const std::int32_t* samples, std::int32_t* scratch, std::size_t n,
                    float& level_adu, float& sigma_adu) {
  std::size_t m = 0;
  for (std::size_t k = 0; k < n; k += kGuessStride) scratch[m++] = samples[k];
  const auto mid = static_cast<std::ptrdiff_t>(m / 2);
  std::nth_element(scratch, scratch + mid, scratch + m);
  const std::int32_t median = scratch[mid];
  for (std::size_t k = 0; k < m; ++k) scratch[k] = std::abs(scratch[k] - median);
  std::nth_element(scratch, scratch + mid, scratch + m);
  float level = static_cast<float>(median);
  float sigma = std::max(kMinSigmaAdu, kMadToSigma * static_cast<float>(scratch[mid]));
  std::size_t zeros = 0;
  for (std::size_t k = 0; k < n; ++k) zeros += samples[k] == 0;
  if (static_cast<double>(zeros) >= kClippedFraction * static_cast<double>(n)) {
    std::copy(samples, samples + n, scratch);
    const auto half = static_cast<std::ptrdiff_t>(n / 2);
    std::nth_element(scratch, scratch + half, scratch + n);
    const std::int32_t full_median = scratch[half];
    const auto upper = static_cast<std::ptrdiff_t>(static_cast<double>(n) * kUpperQuantile);
    std::nth_element(scratch, scratch + upper, scratch + n);
    level_adu = static_cast<float>(full_median);
    sigma_adu = std::max(kMinSigmaAdu, static_cast<float>(scratch[upper] - full_median));
    return;
  }
  for (int pass = 0; pass < kClipPasses; ++pass) {
    const float clip = kClipSigma * sigma;
    float sum = 0.0f;
    float sum2 = 0.0f;
    float used = 0.0f;
    for (std::size_t k = 0; k < n; ++k) {
      const float d = static_cast<float>(samples[k]) - level;
      const float in = std::abs(d) <= clip ? 1.0f : 0.0f;
      sum += in * d;
      sum2 += in * d * d;
      used += in;
    }
    if (used < 2.0f) break;
    const float mean = sum / used;
    const float var = sum2 / used - mean * mean;
    level += mean;
    sigma = std::max(kMinSigmaAdu, std::sqrt(std::max(var, 0.0f)) / kClipStdFactor);
  }
  level_adu = level;
  sigma_adu = sigma;
}

template <typename Pixel>
void estimate_tiles(const FrameRows<Pixel>& rows, std::int32_t width, std::int32_t height,
                    const TileGrid& g, CentroidWorkspace& ws) {
  constexpr std::int32_t kStartCol = kStepCol / 2;
  constexpr std::int32_t kStartRow = kStepRow / 2;
  for (std::int32_t ty = 0; ty < g.tiles_y; ++ty) {
    for (std::int32_t tx = 0; tx < g.tiles_x; ++tx) {
      const std::int32_t col_end = std::min<std::int32_t>(width, (tx + 1) * kTile);
      const std::int32_t row_end = std::min<std::int32_t>(height, (ty + 1) * kTile);
      const std::int32_t col_begin = std::min(tx * kTile + kStartCol, col_end - 1);
      const std::int32_t row_begin = std::min(ty * kTile + kStartRow, row_end - 1);
      std::size_t n = 0;
      for (std::int32_t j = row_begin; j < row_end; j += kStepRow) {
        const Pixel* r = rows.row(j);
        for (std::int32_t i = col_begin; i < col_end; i += kStepCol) ws.samples[n++] = r[i];
      }
      const std::size_t t = static_cast<std::size_t>(ty * g.tiles_x + tx);
      estimate_level(ws.samples.data(), ws.sample_scratch.data(), n, ws.tile_background_adu[t],
                     ws.tile_sigma_adu[t]);
    }
  }
}

// Threshold of the smoothed frame (in kernel-sum units) at each column, interpolated along x
// for tile row `ty`.
void threshold_columns(const CentroidWorkspace& ws, const TileGrid& g, std::int32_t ty,
                       std::int32_t width, float k_sigma, float* out) {
  for (std::int32_t i = 0; i < width; ++i) {
    const Lerp lx = lerp_axis(i, g.tiles_x);
    const auto thr = [&](std::int32_t tx) {
      const std::size_t t = static_cast<std::size_t>(ty * g.tiles_x + tx);
      return kSmoothWeightSum *
             (ws.tile_background_adu[t] + k_sigma * kSmoothNoiseFactor * ws.tile_sigma_adu[t]);
    };
    out[i] = thr(lx.lower) * (1.0f - lx.weight_upper) + thr(lx.upper) * lx.weight_upper;
  }
}

std::uint32_t find_root(std::array<std::uint32_t, kMaxRuns>& parent, std::uint32_t x) {
  while (parent[x] != x) {
    parent[x] = parent[parent[x]];
    x = parent[x];
  }
  return x;
}

void unite(std::array<std::uint32_t, kMaxRuns>& parent, std::uint32_t a, std::uint32_t b) {
  a = find_root(parent, a);
  b = find_root(parent, b);
  if (a == b) return;
  // The smaller run index stays the root, so a component's root is its first run.
  if (a < b) {
    parent[b] = a;
  } else {
    parent[a] = b;
  }
}

// The run scan reads eight mask bytes as one word, first byte lowest.
static_assert(std::endian::native == std::endian::little, "centroid.cpp assumes little-endian");

// Smooths, thresholds and labels; returns the number of runs (sets truncated when full).
template <typename Pixel>
std::size_t label_runs(const FrameRows<Pixel>& rows, std::int32_t width, std::int32_t height,
                       const TileGrid& g, float k_sigma, CentroidWorkspace& ws, bool& truncated) {
  std::size_t n_runs = 0;
  // No row has an inner pixel (and GCC 12 at -O3 then sees mask[width - 1] as out of range).
  if (width < 3 || height < 3) return n_runs;
  std::size_t prev_begin = 0;
  std::size_t prev_end = 0;
  // The tile rows the two threshold rows hold (both change where a band starts).
  std::int32_t band_lower = -1;
  std::int32_t band_upper = -1;
  std::int32_t* vs = ws.vertical_sum.data();
  std::uint8_t* mask = ws.row_mask.data();
  std::fill(ws.row_mask.begin(), ws.row_mask.end(), std::uint8_t{0});
  for (std::int32_t j = 0; j < height; ++j) {
    const Lerp ly = lerp_axis(j, g.tiles_y);
    if (ly.lower != band_lower || ly.upper != band_upper) {
      band_lower = ly.lower;
      band_upper = ly.upper;
      threshold_columns(ws, g, ly.lower, width, k_sigma, ws.threshold_top.data());
      threshold_columns(ws, g, ly.upper, width, k_sigma, ws.threshold_bottom.data());
    }
    if (j == 0 || j == height - 1) {
      // The outermost rows and columns are not thresholded: their smoothed value repeats edge
      // pixels and is noisier than the threshold assumes. Stars there are border stars anyway.
      prev_begin = prev_end = n_runs;
      continue;
    }
    const float wy = ly.weight_upper;
    const float* top = ws.threshold_top.data();
    const float* bottom = ws.threshold_bottom.data();
    const Pixel* r0 = rows.row(j - 1);
    const Pixel* r1 = rows.row(j);
    const Pixel* r2 = rows.row(j + 1);
    for (std::int32_t i = 0; i < width; ++i) {
      vs[i + 1] = static_cast<std::int32_t>(r0[i]) + 2 * static_cast<std::int32_t>(r1[i]) +
                  static_cast<std::int32_t>(r2[i]);
    }
    vs[0] = vs[1];
    vs[width + 1] = vs[width];
    for (std::int32_t i = 0; i < width; ++i) {
      const auto thr = static_cast<std::int32_t>(top[i] + (bottom[i] - top[i]) * wy);
      mask[i] = static_cast<std::uint8_t>(vs[i] + 2 * vs[i + 1] + vs[i + 2] > thr);
    }
    mask[0] = 0;
    mask[width - 1] = 0;
    const std::size_t row_begin = n_runs;
    std::int32_t i = 0;
    while (i < width) {
      // Skip eight columns at a time while none is above threshold (mask is zero-padded).
      std::uint64_t word = 0;
      std::memcpy(&word, mask + i, sizeof word);
      if (word == 0) {
        i += 8;
        continue;
      }
      i += std::countr_zero(word) / 8;
      const std::int32_t begin = i;
      while (mask[i] != 0) ++i;
      if (n_runs == kMaxRuns) {
        truncated = true;
        return n_runs;
      }
      auto& run = ws.runs[n_runs];
      run.row = static_cast<std::uint16_t>(j);
      run.col_begin = static_cast<std::uint16_t>(begin);
      run.col_end = static_cast<std::uint16_t>(i);
      ws.parent[n_runs] = static_cast<std::uint32_t>(n_runs);
      ++n_runs;
    }
    // 8-connected overlap with the previous row's runs (both lists sorted by column).
    std::size_t p = prev_begin;
    for (std::size_t c = row_begin; c < n_runs; ++c) {
      const auto& cur = ws.runs[c];
      while (p < prev_end && ws.runs[p].col_end < cur.col_begin) ++p;
      for (std::size_t q = p; q < prev_end && ws.runs[q].col_begin <= cur.col_end; ++q) {
        unite(ws.parent, static_cast<std::uint32_t>(q), static_cast<std::uint32_t>(c));
      }
    }
    prev_begin = row_begin;
    prev_end = n_runs;
  }
  return n_runs;
}

// Gathers the runs into blobs (bounding box, peak, moments); returns the number of blobs.
template <typename Pixel>
std::size_t collect_blobs(const FrameRows<Pixel>& rows, std::size_t n_runs, CentroidWorkspace& ws,
                          bool& truncated) {
  std::size_t n_blobs = 0;
  for (std::size_t r = 0; r < n_runs; ++r) {
    const auto& run = ws.runs[r];
    const std::uint32_t root = find_root(ws.parent, static_cast<std::uint32_t>(r));
    if (root == r) {
      if (n_blobs == kMaxBlobs) {
        truncated = true;
        ws.blob_of_root[r] = -1;
        continue;
      }
      auto& b = ws.blobs[n_blobs];
      b = CentroidWorkspace::Blob{};
      b.col_min = b.col_max = b.origin_col = run.col_begin;
      b.row_min = b.row_max = b.origin_row = run.row;
      b.peak_col = run.col_begin;
      b.peak_row = run.row;
      b.peak_value = rows.at(run.col_begin, run.row);
      ws.blob_of_root[r] = static_cast<std::int32_t>(n_blobs++);
    }
    const std::int32_t index = ws.blob_of_root[root];
    if (index < 0) continue;
    auto& b = ws.blobs[static_cast<std::size_t>(index)];
    b.col_min = std::min<std::int32_t>(b.col_min, run.col_begin);
    b.col_max = std::max<std::int32_t>(b.col_max, run.col_end - 1);
    b.row_min = std::min<std::int32_t>(b.row_min, run.row);
    b.row_max = std::max<std::int32_t>(b.row_max, run.row);
    b.area += static_cast<std::uint32_t>(run.col_end - run.col_begin);
    const Pixel* row = rows.row(run.row);
    const double dr = run.row - b.origin_row;
    for (std::int32_t i = run.col_begin; i < run.col_end; ++i) {
      const std::int32_t v = row[i];
      if (v > b.peak_value) {
        b.peak_value = v;
        b.peak_col = i;
        b.peak_row = run.row;
      }
      const double dc = i - b.origin_col;
      const double vd = v;
      b.m0 += vd;
      b.m_c += vd * dc;
      b.m_r += vd * dr;
      b.m_cc += vd * dc * dc;
      b.m_rr += vd * dr * dr;
      b.m_cr += vd * dc * dr;
      b.g_c += dc;
      b.g_r += dr;
      b.g_cc += dc * dc;
      b.g_rr += dr * dr;
      b.g_cr += dc * dr;
    }
  }
  return n_blobs;
}

// True when the blob's peak is a single bright pixel: its four neighbours together hold less
// than `ratio` times the peak (a PSF of sigma ~1 px puts about 2.5 times the peak there).
template <typename Pixel>
bool is_hot_pixel(const FrameRows<Pixel>& rows, std::int32_t width, std::int32_t height,
                  const CentroidWorkspace::Blob& b, float ratio) {
  const float peak = static_cast<float>(b.peak_value) - b.background_adu;
  if (peak <= 0.0f) return false;
  constexpr std::int32_t kDc[4] = {-1, 1, 0, 0};
  constexpr std::int32_t kDr[4] = {0, 0, -1, 1};
  float sum = 0.0f;
  int n = 0;
  for (int k = 0; k < 4; ++k) {
    const std::int32_t c = b.peak_col + kDc[k];
    const std::int32_t r = b.peak_row + kDr[k];
    if (c < 0 || r < 0 || c >= width || r >= height) continue;
    sum += static_cast<float>(rows.at(c, r)) - b.background_adu;
    ++n;
  }
  if (n == 0) return true;
  return sum * (4.0f / static_cast<float>(n)) < ratio * peak;
}

// Single-pixel spikes (hot pixels, cosmic-ray hits) inside a star's aperture, replaced by the
// mean of their four neighbours in every sum of the measurement.
struct Spikes {
  std::array<std::int32_t, kMaxSpikesPerStar> col{};
  std::array<std::int32_t, kMaxSpikesPerStar> row{};
  std::array<double, kMaxSpikesPerStar> excess_adu{};  // pixel value minus its replacement
  std::size_t count = 0;
};

struct Box {
  std::int32_t c_begin = 0, c_end = 0, r_begin = 0, r_end = 0;  // half-open
};

// Finds the spikes of `box` and the highest remaining pixel: a spike stands above the mean of its
// 4-neighbours by more than kSpikeSigmas noise and by more than `spike_fraction` of its own
// background-subtracted value. A PSF of sigma 1 px peaks 37 % above that mean, one of 0.8 px 50 %.
// Pixels on the frame edge are not checked (their stars are flagged border).
template <typename Pixel>
void find_spikes(const FrameRows<Pixel>& rows, std::int32_t width, std::int32_t height,
                 const Box& box, float background, float sigma, float spike_fraction,
                 Spikes& spikes, std::int32_t& peak_value) {
  peak_value = std::numeric_limits<std::int32_t>::min();
  // Interior pixels compare in integers, scaled by their four neighbours: 4 v - sum > 4 x limit.
  const float min_excess4 = 4.0f * kSpikeSigmas * sigma;
  const float fraction4 = 4.0f * spike_fraction;
  for (std::int32_t j = box.r_begin; j < box.r_end; ++j) {
    const Pixel* p = rows.row(j);
    const bool row_inside = j > 0 && j + 1 < height;
    const Pixel* above = row_inside ? rows.row(j - 1) : p;
    const Pixel* below = row_inside ? rows.row(j + 1) : p;
    for (std::int32_t i = box.c_begin; i < box.c_end; ++i) {
      const std::int32_t v = p[i];
      if (!row_inside || i == 0 || i + 1 == width) {
        peak_value = std::max(peak_value, v);  // edge pixels: border stars, not checked
        continue;
      }
      const std::int32_t sum_nb = p[i - 1] + p[i + 1] + above[i] + below[i];
      const auto excess4 = static_cast<float>(4 * v - sum_nb);
      if (excess4 > min_excess4 && excess4 > fraction4 * (static_cast<float>(v) - background) &&
          spikes.count < kMaxSpikesPerStar) {
        spikes.col[spikes.count] = i;
        spikes.row[spikes.count] = j;
        spikes.excess_adu[spikes.count] = 0.25 * static_cast<double>(excess4);
        ++spikes.count;
        continue;
      }
      peak_value = std::max(peak_value, v);
    }
  }
}

// Gaussian window weights exp(-(first + k - centre)^2 * a) for k < n, by the recurrence
// w[k+1] = w[k] r[k], r[k+1] = r[k] q (three exponentials instead of n).
void window_weights(double centre, std::int32_t first, std::int32_t n, double a, double q,
                    double* w) {
  const double d0 = first - centre;
  double wk = std::exp(-d0 * d0 * a);
  double rk = std::exp(-(2.0 * d0 + 1.0) * a);
  for (std::int32_t k = 0; k < n; ++k) {
    w[k] = wk;
    wk *= rk;
    rk *= q;
  }
}

struct WindowedCentroid {
  double col_px = 0.0;
  double row_px = 0.0;
  bool converged = false;
};

// Iterative Gaussian-windowed centre of gravity (the window follows the estimate; the step is
// doubled, which makes one step exact for a Gaussian star as wide as the window).
template <typename Pixel>
WindowedCentroid windowed_centroid(const FrameRows<Pixel>& rows, std::int32_t width,
                                   std::int32_t height, double col0, double row0, float background,
                                   float window_sigma_px, const Spikes& spikes) {
  WindowedCentroid out{col0, row0, false};
  const std::int32_t radius =
      static_cast<std::int32_t>(std::ceil(kWindowRadiusSigmas * window_sigma_px));
  const double inv_two_var =
      1.0 / (2.0 * static_cast<double>(window_sigma_px) * static_cast<double>(window_sigma_px));
  std::array<double, 2 * kMaxWindowRadiusPx + 1> wc{};
  std::array<double, 2 * kMaxWindowRadiusPx + 1> wr{};
  const double q = std::exp(-2.0 * inv_two_var);
  double col = col0;
  double row = row0;
  for (int it = 0; it < kMaxCentroidIterations; ++it) {
    const auto ic = static_cast<std::int32_t>(std::lround(col));
    const auto ir = static_cast<std::int32_t>(std::lround(row));
    const std::int32_t c_begin = std::max(ic - radius, 0);
    const std::int32_t c_end = std::min(ic + radius + 1, width);
    const std::int32_t r_begin = std::max(ir - radius, 0);
    const std::int32_t r_end = std::min(ir + radius + 1, height);
    if (c_begin >= c_end || r_begin >= r_end) return out;
    window_weights(col, c_begin, c_end - c_begin, inv_two_var, q, wc.data());
    window_weights(row, r_begin, r_end - r_begin, inv_two_var, q, wr.data());
    double s = 0.0;
    double sc = 0.0;
    double sr = 0.0;
    for (std::int32_t j = r_begin; j < r_end; ++j) {
      const Pixel* p = rows.row(j);
      double row_s = 0.0;
      double row_sc = 0.0;
      for (std::int32_t i = c_begin; i < c_end; ++i) {
        const double wv = wc[static_cast<std::size_t>(i - c_begin)] *
                          (static_cast<double>(p[i]) - static_cast<double>(background));
        row_s += wv;
        row_sc += wv * (i - col);
      }
      const double w = wr[static_cast<std::size_t>(j - r_begin)];
      s += w * row_s;
      sc += w * row_sc;
      sr += w * row_s * (j - row);
    }
    for (std::size_t k = 0; k < spikes.count; ++k) {
      const std::int32_t i = spikes.col[k];
      const std::int32_t j = spikes.row[k];
      if (i < c_begin || i >= c_end || j < r_begin || j >= r_end) continue;
      const double wv = wc[static_cast<std::size_t>(i - c_begin)] *
                        wr[static_cast<std::size_t>(j - r_begin)] * spikes.excess_adu[k];
      s -= wv;
      sc -= wv * (i - col);
      sr -= wv * (j - row);
    }
    if (s <= 0.0) return out;
    const double dc = 2.0 * sc / s;
    const double dr = 2.0 * sr / s;
    col += dc;
    row += dr;
    // A window that wandered off the blob has locked onto something else.
    if (std::abs(col - col0) > radius || std::abs(row - row0) > radius) return out;
    if (dc * dc + dr * dr < kConvergedStepPx * kConvergedStepPx) {
      out.col_px = col;
      out.row_px = row;
      out.converged = true;
      return out;
    }
  }
  return out;
}

// Whether the blob has a second peak: a local maximum of the 3x3-binomial-smoothed frame
// (spikes replaced) inside the blob's box, other than the highest one, that rises above the
// lowest point on the straight line to the highest one by more than config.peak_dip_sigma times
// the noise of that difference (background noise and the shot noise of both values, smoothed),
// with that lowest point still above the detection threshold (both peaks in one blob, not a
// separate star in a corner of the box). Pixels within two of the frame edge are not tested
// (their stars are flagged border).
template <typename Pixel>
bool has_second_peak(const FrameRows<Pixel>& rows, std::int32_t width, std::int32_t height,
                     const CentroidWorkspace::Blob& b, const Spikes& spikes,
                     const CentroidConfig& config, float* smoothed) {
  const std::int32_t c0 = std::max(b.col_min - 1, 1);
  const std::int32_t c1 = std::min(b.col_max + 1, width - 2);
  const std::int32_t r0 = std::max(b.row_min - 1, 1);
  const std::int32_t r1 = std::min(b.row_max + 1, height - 2);
  const std::int32_t nc = c1 - c0 + 1;
  const std::int32_t nr = r1 - r0 + 1;
  constexpr auto kMaxSide = static_cast<std::int32_t>(kMaxPeakBoxPx + 2);
  if (nc < 3 || nr < 3 || nc > kMaxSide || nr > kMaxSide) return false;
  const auto pixel = [&](std::int32_t i, std::int32_t j) {
    double v = rows.at(i, j);
    for (std::size_t k = 0; k < spikes.count; ++k) {
      if (spikes.col[k] == i && spikes.row[k] == j) v -= spikes.excess_adu[k];
    }
    return v;
  };
  const auto at = [&](std::int32_t i, std::int32_t j) -> float& {
    return smoothed[(j - r0) * nc + (i - c0)];
  };
  std::int32_t main_c = c0;
  std::int32_t main_r = r0;
  for (std::int32_t j = r0; j <= r1; ++j) {
    for (std::int32_t i = c0; i <= c1; ++i) {
      double sum = 0.0;
      for (std::int32_t dj = -1; dj <= 1; ++dj) {
        const double wj = dj == 0 ? 2.0 : 1.0;
        sum += wj * (pixel(i - 1, j + dj) + 2.0 * pixel(i, j + dj) + pixel(i + 1, j + dj));
      }
      at(i, j) = static_cast<float>(sum / static_cast<double>(kSmoothWeightSum)) - b.background_adu;
      if (at(i, j) > at(main_c, main_r)) {
        main_c = i;
        main_r = j;
      }
    }
  }
  const float var_background = 2.0f * b.sigma_adu * b.sigma_adu;
  const float threshold = config.threshold_sigma * kSmoothNoiseFactor * b.sigma_adu;
  for (std::int32_t j = r0 + 1; j < r1; ++j) {
    for (std::int32_t i = c0 + 1; i < c1; ++i) {
      if (i == main_c && j == main_r) continue;
      const float v = at(i, j);
      // A local maximum: above its neighbours before it in raster order, not below the others.
      bool is_max = true;
      for (std::int32_t dj = -1; dj <= 1 && is_max; ++dj) {
        for (std::int32_t di = -1; di <= 1; ++di) {
          if (di == 0 && dj == 0) continue;
          const float n = at(i + di, j + dj);
          if ((dj < 0 || (dj == 0 && di < 0)) ? n >= v : n > v) {
            is_max = false;
            break;
          }
        }
      }
      if (!is_max) continue;
      const std::int32_t dc = i - main_c;
      const std::int32_t dr = j - main_r;
      const std::int32_t steps = std::max(std::abs(dc), std::abs(dr));
      float lowest = v;
      for (std::int32_t k = 1; k < steps; ++k) {
        const auto ci =
            main_c + static_cast<std::int32_t>(std::lround(static_cast<double>(dc) * k / steps));
        const auto ri =
            main_r + static_cast<std::int32_t>(std::lround(static_cast<double>(dr) * k / steps));
        lowest = std::min(lowest, at(ci, ri));
      }
      const float shot = (std::max(v, 0.0f) + std::max(lowest, 0.0f)) / config.gain_e_per_adu;
      const float sigma_dip = kSmoothNoiseFactor * std::sqrt(var_background + shot);
      if (lowest > threshold && v - lowest > config.peak_dip_sigma * sigma_dip) return true;
    }
  }
  return false;
}

template <typename Pixel>
Centroid measure(const FrameRows<Pixel>& rows, std::int32_t width, std::int32_t height,
                 const CentroidWorkspace::Blob& b, const CentroidConfig& config,
                 std::int32_t saturation_adu, float* smoothed_box) {
  Centroid c;
  const double bg = b.background_adu;
  Box aperture;
  aperture.c_begin = std::max(b.col_min - kApertureMarginPx, 0);
  aperture.c_end = std::min(b.col_max + kApertureMarginPx + 1, width);
  aperture.r_begin = std::max(b.row_min - kApertureMarginPx, 0);
  aperture.r_end = std::min(b.row_max + kApertureMarginPx + 1, height);
  Spikes spikes;
  std::int32_t peak_value = b.peak_value;
  find_spikes(rows, width, height, aperture, b.background_adu, b.sigma_adu, config.spike_fraction,
              spikes, peak_value);

  // Background-subtracted moments of the above-threshold pixels (spikes inside the blob's box
  // taken out): the start of the windowed centroid, its fallback, and the elongation.
  double m0 = b.m0 - bg * b.area;
  double m_c = b.m_c - bg * b.g_c;
  double m_r = b.m_r - bg * b.g_r;
  double m_cc = b.m_cc - bg * b.g_cc;
  double m_rr = b.m_rr - bg * b.g_rr;
  double m_cr = b.m_cr - bg * b.g_cr;
  for (std::size_t k = 0; k < spikes.count; ++k) {
    if (spikes.col[k] < b.col_min || spikes.col[k] > b.col_max || spikes.row[k] < b.row_min ||
        spikes.row[k] > b.row_max) {
      continue;
    }
    const double e = spikes.excess_adu[k];
    const double dc = spikes.col[k] - b.origin_col;
    const double dr = spikes.row[k] - b.origin_row;
    m0 -= e;
    m_c -= e * dc;
    m_r -= e * dr;
    m_cc -= e * dc * dc;
    m_rr -= e * dr * dr;
    m_cr -= e * dc * dr;
  }
  double col = b.peak_col;
  double row = b.peak_row;
  if (m0 > 0.0) {
    const double mc = m_c / m0;
    const double mr = m_r / m0;
    col = b.origin_col + mc;
    row = b.origin_row + mr;
    const double vcc = m_cc / m0 - mc * mc;
    const double vrr = m_rr / m0 - mr * mr;
    const double vcr = m_cr / m0 - mc * mr;
    const double half_trace = 0.5 * (vcc + vrr);
    const double root = std::sqrt(0.25 * (vcc - vrr) * (vcc - vrr) + vcr * vcr);
    const double major = half_trace + root;
    const double minor = half_trace - root;
    c.elongation =
        minor > 0.0 ? static_cast<float>(std::sqrt(major / minor)) : static_cast<float>(b.area);
  }
  const WindowedCentroid w = windowed_centroid(rows, width, height, col, row, b.background_adu,
                                               config.window_sigma_px, spikes);
  if (w.converged) {
    col = w.col_px;
    row = w.row_px;
  } else {
    c.flags |= kFlagNotConverged;
  }
  c.col_px = col;
  c.row_px = row;
  c.x_px = col - 0.5 * (width - 1);
  c.y_px = row - 0.5 * (height - 1);

  double raw = 0.0;
  for (std::int32_t j = aperture.r_begin; j < aperture.r_end; ++j) {
    const Pixel* p = rows.row(j);
    std::int64_t row_sum = 0;
    for (std::int32_t i = aperture.c_begin; i < aperture.c_end; ++i) row_sum += p[i];
    raw += static_cast<double>(row_sum);
  }
  for (std::size_t k = 0; k < spikes.count; ++k) raw -= spikes.excess_adu[k];
  const double n =
      static_cast<double>(aperture.c_end - aperture.c_begin) * (aperture.r_end - aperture.r_begin);
  const double flux = raw - bg * n;
  const double sigma = b.sigma_adu;
  const double var =
      std::max(flux, 0.0) / static_cast<double>(config.gain_e_per_adu) + n * sigma * sigma;
  c.flux_adu = static_cast<float>(flux);
  c.snr = static_cast<float>(flux / std::sqrt(var));
  c.peak_adu = static_cast<float>(peak_value - bg);
  c.background_adu = b.background_adu;
  c.area_px = static_cast<std::uint16_t>(std::min<std::uint32_t>(b.area, 0xFFFFu));

  if (peak_value >= saturation_adu) c.flags |= kFlagSaturated;
  const auto margin = static_cast<std::int32_t>(config.border_margin_px);
  const double window_edge = kBorderWindowSigmas * static_cast<double>(config.window_sigma_px);
  if (b.col_min < margin || b.row_min < margin || b.col_max >= width - margin ||
      b.row_max >= height - margin || col < window_edge - 0.5 || row < window_edge - 0.5 ||
      col > width - 0.5 - window_edge || row > height - 0.5 - window_edge) {
    c.flags |= kFlagBorder;
  }
  if (c.elongation > config.max_elongation) c.flags |= kFlagElongated;
  if (has_second_peak(rows, width, height, b, spikes, config, smoothed_box)) {
    c.flags |= kFlagMultiPeak;
  }
  return c;
}

float median_of(const float* values, std::size_t n) {
  std::array<float, kMaxTilesX * kMaxTilesY> copy{};
  std::copy(values, values + n, copy.begin());
  const auto mid = copy.begin() + static_cast<std::ptrdiff_t>(n / 2);
  std::nth_element(copy.begin(), mid, copy.begin() + static_cast<std::ptrdiff_t>(n));
  return *mid;
}

template <typename Pixel>
void run_pipeline(const hal::FrameView& frame, const CentroidConfig& config, CentroidWorkspace& ws,
                  CentroidResult& result) {
  const FrameRows<Pixel> rows(frame);
  const auto width = static_cast<std::int32_t>(frame.width_px);
  const auto height = static_cast<std::int32_t>(frame.height_px);
  TileGrid g;
  g.tiles_x = (width + kTile - 1) / kTile;
  g.tiles_y = (height + kTile - 1) / kTile;
  estimate_tiles(rows, width, height, g, ws);
  const auto n_tiles = static_cast<std::size_t>(g.tiles_x * g.tiles_y);
  result.median_background_adu = median_of(ws.tile_background_adu.data(), n_tiles);
  result.median_noise_adu = median_of(ws.tile_sigma_adu.data(), n_tiles);

  // When the run or blob table fills (a frame of noise, a bright sky, a threshold far too low),
  // the blobs found first would be kept, whatever their brightness: label again at a higher
  // threshold until they fit, so that the brightest are the ones kept.
  bool truncated = false;
  bool full = false;
  float k_sigma = config.threshold_sigma;
  std::size_t n_blobs = 0;
  for (int attempt = 0;; ++attempt) {
    full = false;
    const std::size_t n_runs = label_runs(rows, width, height, g, k_sigma, ws, full);
    n_blobs = collect_blobs(rows, n_runs, ws, full);
    if (!full || attempt == kMaxThresholdRaises) break;
    truncated = true;
    k_sigma *= kThresholdRaise;
    ++result.threshold_raises;
  }
  truncated = truncated || full;
  result.blobs_found = static_cast<std::uint32_t>(n_blobs);

  std::size_t n_candidates = 0;
  for (std::size_t k = 0; k < n_blobs; ++k) {
    auto& b = ws.blobs[k];
    if (b.area < config.min_area_px) {
      ++result.small_blobs_dropped;
      continue;
    }
    b.background_adu = bilinear(ws.tile_background_adu.data(), g, b.peak_col, b.peak_row);
    b.sigma_adu = bilinear(ws.tile_sigma_adu.data(), g, b.peak_col, b.peak_row);
    b.sum_adu = static_cast<float>(b.m0 - static_cast<double>(b.background_adu) * b.area);
    if (b.area <= kMaxHotPixelAreaPx &&
        is_hot_pixel(rows, width, height, b, config.hot_neighbour_ratio)) {
      ++result.hot_pixels_rejected;
      continue;
    }
    ws.order[n_candidates++] = static_cast<std::uint32_t>(k);
  }
  const auto by_sum = [&ws](std::uint32_t a, std::uint32_t b) {
    return ws.blobs[a].sum_adu > ws.blobs[b].sum_adu;
  };
  const std::size_t n_measured = std::min(n_candidates, kMaxStars);
  if (n_candidates > kMaxStars) truncated = true;
  std::partial_sort(ws.order.begin(), ws.order.begin() + static_cast<std::ptrdiff_t>(n_measured),
                    ws.order.begin() + static_cast<std::ptrdiff_t>(n_candidates), by_sum);

  const std::int32_t saturation_adu = config.saturation_adu != 0
                                          ? static_cast<std::int32_t>(config.saturation_adu)
                                          : (1 << frame.significant_bits) - 1;
  for (std::size_t k = 0; k < n_measured; ++k) {
    const Centroid c = measure(rows, width, height, ws.blobs[ws.order[k]], config, saturation_adu,
                               ws.smoothed_box.data());
    if (!(c.snr >= config.min_snr)) {
      ++result.low_snr_dropped;
      continue;
    }
    const bool added = result.stars.push_back(c);
    assert(added);
    static_cast<void>(added);
  }
  std::sort(result.stars.begin(), result.stars.end(),
            [](const Centroid& a, const Centroid& b) { return a.flux_adu > b.flux_adu; });
  result.truncated = truncated;
}

bool config_valid(const CentroidConfig& c) {
  return c.threshold_sigma > 0.0f && c.window_sigma_px >= kMinWindowSigmaPx &&
         c.window_sigma_px <= kMaxWindowSigmaPx && c.max_elongation >= 1.0f &&
         c.peak_dip_sigma > 0.0f && c.gain_e_per_adu > 0.0f && c.hot_neighbour_ratio >= 0.0f &&
         c.spike_fraction > 0.0f && c.min_snr >= 0.0f;
}

}  // namespace

Status<CentroidError> find_centroids(const hal::FrameView& frame, const CentroidConfig& config,
                                     CentroidWorkspace& workspace, CentroidResult& result) {
  result = CentroidResult{};
  if (!config_valid(config)) return CentroidError::kInvalidConfig;
  const bool mono16 = frame.format == hal::PixelFormat::kMono16;
  if (mono16 ? (frame.significant_bits < 8 || frame.significant_bits > 16)
             : frame.significant_bits != 8) {
    return CentroidError::kUnsupportedBits;
  }
  if (frame.width_px < 3 || frame.height_px < 3) return CentroidError::kInvalidFrame;
  if (frame.width_px > kMaxWidthPx || frame.height_px > kMaxHeightPx) {
    return CentroidError::kFrameTooLarge;
  }
  const std::size_t row_bytes = frame.width_px * (mono16 ? 2u : 1u);
  if (frame.stride_bytes < row_bytes ||
      frame.data.size() < (frame.height_px - 1) * frame.stride_bytes + row_bytes) {
    return CentroidError::kInvalidFrame;
  }
  if (mono16) {
    if (reinterpret_cast<std::uintptr_t>(frame.data.data()) % 2 != 0 ||
        frame.stride_bytes % 2 != 0) {
      return CentroidError::kMisaligned;
    }
    run_pipeline<std::uint16_t>(frame, config, workspace, result);
  } else {
    run_pipeline<std::uint8_t>(frame, config, workspace, result);
  }
  return Status<CentroidError>::success();
}

}  // namespace zenith::firmware
