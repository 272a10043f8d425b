#include "tools/zenith/report/frame_image.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "tools/zenith/cli_support.h"

namespace zenith::tools::report {
namespace {

constexpr int kShrink = 2;

double sample(const hal::FrameView& frame, int col, int row) {
  const std::byte* line = frame.data.data() + static_cast<std::size_t>(row) * frame.stride_bytes;
  if (frame.format == hal::PixelFormat::kMono8) return static_cast<double>(line[col]);
  std::uint16_t value = 0;
  std::memcpy(&value, line + 2 * col, sizeof value);
  return value;
}

// Halved frame, each output pixel the brightest of its 2 x 2 block.
std::vector<double> shrink(const hal::FrameView& frame, int width, int height) {
  std::vector<double> out(static_cast<std::size_t>(width) * height);
  for (int r = 0; r < height; ++r) {
    for (int c = 0; c < width; ++c) {
      double v = 0.0;
      for (int dr = 0; dr < kShrink; ++dr) {
        for (int dc = 0; dc < kShrink; ++dc) {
          v = std::max(v, sample(frame, kShrink * c + dc, kShrink * r + dr));
        }
      }
      out[static_cast<std::size_t>(r) * width + c] = v;
    }
  }
  return out;
}

double percentile(std::vector<double> values, double fraction) {
  const auto k = static_cast<std::size_t>(fraction * static_cast<double>(values.size() - 1));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
  return values[k];
}

void put_u16(std::vector<std::uint8_t>& out, std::size_t at, std::uint32_t v) {
  out[at] = static_cast<std::uint8_t>(v);
  out[at + 1] = static_cast<std::uint8_t>(v >> 8);
}

void put_u32(std::vector<std::uint8_t>& out, std::size_t at, std::uint32_t v) {
  put_u16(out, at, v & 0xFFFFu);
  put_u16(out, at + 2, v >> 16);
}

// An 8-bit palette BMP (BITMAPINFOHEADER, grey ramp, rows bottom-up, padded to 4 bytes).
std::vector<std::uint8_t> grey_bmp(const std::vector<std::uint8_t>& grey, int width, int height) {
  const std::size_t row_bytes = (static_cast<std::size_t>(width) + 3) / 4 * 4;
  const std::size_t offset = 14 + 40 + 256 * 4;
  std::vector<std::uint8_t> bmp(offset + row_bytes * height, 0);
  bmp[0] = 'B';
  bmp[1] = 'M';
  put_u32(bmp, 2, static_cast<std::uint32_t>(bmp.size()));
  put_u32(bmp, 10, static_cast<std::uint32_t>(offset));
  put_u32(bmp, 14, 40);
  put_u32(bmp, 18, static_cast<std::uint32_t>(width));
  put_u32(bmp, 22, static_cast<std::uint32_t>(height));
  put_u16(bmp, 26, 1);  // planes
  put_u16(bmp, 28, 8);  // bits per pixel
  put_u32(bmp, 46, 256);
  for (std::uint32_t i = 0; i < 256; ++i) {
    const std::size_t at = 54 + 4 * i;
    bmp[at] = bmp[at + 1] = bmp[at + 2] = static_cast<std::uint8_t>(i);
  }
  for (int r = 0; r < height; ++r) {
    std::memcpy(&bmp[offset + row_bytes * (height - 1 - r)],
                &grey[static_cast<std::size_t>(r) * width], static_cast<std::size_t>(width));
  }
  return bmp;
}

std::string base64(const std::vector<std::uint8_t>& bytes) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const std::uint32_t b0 = bytes[i];
    const std::uint32_t b1 = i + 1 < bytes.size() ? bytes[i + 1] : 0;
    const std::uint32_t b2 = i + 2 < bytes.size() ? bytes[i + 2] : 0;
    const std::uint32_t triple = (b0 << 16) | (b1 << 8) | b2;
    out += kAlphabet[(triple >> 18) & 63];
    out += kAlphabet[(triple >> 12) & 63];
    out += i + 1 < bytes.size() ? kAlphabet[(triple >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? kAlphabet[triple & 63] : '=';
  }
  return out;
}

}  // namespace

std::optional<std::string> frame_image_data_uri(const std::string& path) {
  LoadedFrame frame;
  try {
    frame = load_frame(path);
  } catch (const CommandError&) {
    return std::nullopt;
  }
  const hal::FrameView view = frame.view();
  const int width = static_cast<int>(view.width_px) / kShrink;
  const int height = static_cast<int>(view.height_px) / kShrink;
  if (width < 1 || height < 1) return std::nullopt;
  const std::vector<double> small = shrink(view, width, height);
  // Black one noise sigma above the sky's median (a quiet background, faint stars still
  // visible), white where a star is well above the noise (the 99.9th percentile is a star
  // core in a star field, the noise tail in an empty one).
  const double median = percentile(small, 0.5);
  const double noise = std::max(1.0, percentile(small, 0.84) - median);
  const double black = median + noise;
  const double white = std::max(percentile(small, 0.999), black + 8.0 * noise);
  std::vector<std::uint8_t> grey(small.size());
  for (std::size_t i = 0; i < small.size(); ++i) {
    const double t = std::clamp((small[i] - black) / (white - black), 0.0, 1.0);
    grey[i] = static_cast<std::uint8_t>(std::lround(255.0 * std::sqrt(t)));
  }
  return "data:image/bmp;base64," + base64(grey_bmp(grey, width, height));
}

}  // namespace zenith::tools::report
