#include "firmware/image/bayer_luminance.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>

#include "firmware/image/dark_frame.h"

namespace zenith::firmware {

const char* to_string(BayerError error) {
  switch (error) {
    case BayerError::kInvalidFrame:
      return "invalid frame (size, stride or data length)";
    case BayerError::kTooSmall:
      return "a Bayer frame needs at least 2 x 2 pixels";
    case BayerError::kBufferTooSmall:
      return "the output buffer cannot hold the frame";
    case BayerError::kNotBayer:
      return "the sensor is mono, not a Bayer mosaic";
  }
  return "unknown Bayer error";
}

namespace {

// The sub-lattice of pixel (col, row): 0 (even row, even column), 1, 2, 3 (odd, odd).
std::size_t channel_of(std::size_t col, std::size_t row) { return (row % 2) * 2 + col % 2; }

}  // namespace

Status<BayerError> bayer_luminance(const hal::FrameView& frame, calib::SensorLayout layout,
                                   std::span<std::byte> out, hal::FrameView& luminance) {
  if (layout == calib::SensorLayout::kMono) return BayerError::kNotBayer;
  if (!dark_frame_valid(frame)) return BayerError::kInvalidFrame;
  const std::size_t width = frame.width_px, height = frame.height_px;
  if (width < 2 || height < 2) return BayerError::kTooSmall;
  const bool mono16 = frame.format == hal::PixelFormat::kMono16;
  const std::size_t row_bytes = width * (mono16 ? 2u : 1u);
  if (out.size() < row_bytes * height) return BayerError::kBufferTooSmall;
  std::array<DarkLevel, 4> levels{};
  for (std::size_t c = 0; c < 4; ++c) {
    // Valid: the frame is, and every sub-lattice starts inside it.
    levels[c] = *lattice_level(frame, c % 2, c / 2, 2);
  }
  // Green is off the cell's diagonal (sub-lattices 1 and 2) in RGGB and BGGR, on it in GRBG and
  // GBRG.
  const bool green_off_diagonal =
      layout == calib::SensorLayout::kBayerRggb || layout == calib::SensorLayout::kBayerBggr;
  const DarkLevel& g1 = levels[green_off_diagonal ? 1 : 0];
  const DarkLevel& g2 = levels[green_off_diagonal ? 2 : 3];
  const double green_level = 0.5 * (g1.median_adu + g2.median_adu);
  const double green_sigma = 0.5 * (g1.sigma_adu + g2.sigma_adu);
  std::array<double, 4> scale{};
  for (std::size_t c = 0; c < 4; ++c) scale[c] = green_sigma / levels[c].sigma_adu;
  const double max_code = static_cast<double>((std::uint32_t{1} << frame.significant_bits) - 1u);
  for (std::size_t row = 0; row < height; ++row) {
    for (std::size_t col = 0; col < width; ++col) {
      const std::size_t c = channel_of(col, row);
      const double v =
          (static_cast<double>(pixel_adu(frame, col, row)) - levels[c].median_adu) * scale[c] +
          green_level;
      const auto value = static_cast<std::uint32_t>(std::lround(std::clamp(v, 0.0, max_code)));
      const std::size_t index = row * width + col;
      if (mono16) {
        const auto v16 = static_cast<std::uint16_t>(value);
        std::memcpy(&out[2 * index], &v16, sizeof v16);
      } else {
        out[index] = static_cast<std::byte>(value);
      }
    }
  }
  luminance = frame;
  luminance.stride_bytes = row_bytes;
  luminance.data = out.first(row_bytes * height);
  return Status<BayerError>::success();
}

}  // namespace zenith::firmware
