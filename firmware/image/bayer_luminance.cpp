#include "firmware/image/bayer_luminance.h"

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
  }
  return "unknown Bayer error";
}

namespace {

// Index `i` mirrored into 0..n-1 about the border pixel (-1 -> 1, n -> n - 2): the same colour.
std::size_t mirrored(std::ptrdiff_t i, std::size_t n) {
  if (i < 0) return static_cast<std::size_t>(-i);
  if (static_cast<std::size_t>(i) >= n) return 2 * n - 2 - static_cast<std::size_t>(i);
  return static_cast<std::size_t>(i);
}

}  // namespace

Status<BayerError> bayer_luminance(const hal::FrameView& frame, std::span<std::byte> out,
                                   hal::FrameView& luminance) {
  if (!dark_frame_valid(frame)) return BayerError::kInvalidFrame;
  const std::size_t width = frame.width_px, height = frame.height_px;
  if (width < 2 || height < 2) return BayerError::kTooSmall;
  const bool mono16 = frame.format == hal::PixelFormat::kMono16;
  const std::size_t row_bytes = width * (mono16 ? 2u : 1u);
  if (out.size() < row_bytes * height) return BayerError::kBufferTooSmall;
  constexpr std::uint32_t kWeight[3] = {1, 2, 1};
  for (std::size_t row = 0; row < height; ++row) {
    for (std::size_t col = 0; col < width; ++col) {
      std::uint32_t sum = 0;
      for (std::ptrdiff_t dr = -1; dr <= 1; ++dr) {
        const std::size_t r = mirrored(static_cast<std::ptrdiff_t>(row) + dr, height);
        for (std::ptrdiff_t dc = -1; dc <= 1; ++dc) {
          const std::size_t c = mirrored(static_cast<std::ptrdiff_t>(col) + dc, width);
          sum += kWeight[dr + 1] * kWeight[dc + 1] * pixel_adu(frame, c, r);
        }
      }
      const std::uint32_t value = (sum + 8u) / 16u;
      const std::size_t index = row * width + col;
      if (mono16) {
        const auto v = static_cast<std::uint16_t>(value);
        std::memcpy(&out[2 * index], &v, sizeof v);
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
