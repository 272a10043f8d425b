// Internal to the PNG and TIFF readers: RGB rows to luminance and the info of a frame read.
#pragma once

#include <cstring>
#include <span>

#include "hal/frame_file/image_frame_file.h"

namespace zenith::hal {

// Interleaved RGB samples (8-bit, or native-order 16-bit) of `width` x `height` to their
// BT.709 luminance in `out`, rows packed at the same depth.
inline void rgb_rows_to_luminance(std::span<const std::byte> rgb, std::size_t width,
                                  std::size_t height, bool sixteen_bit, std::span<std::byte> out) {
  const std::size_t count = width * height;
  if (!sixteen_bit) {
    for (std::size_t i = 0; i < count; ++i) {
      out[i] =
          static_cast<std::byte>(luminance_bt709(std::to_integer<std::uint32_t>(rgb[3 * i]),
                                                 std::to_integer<std::uint32_t>(rgb[3 * i + 1]),
                                                 std::to_integer<std::uint32_t>(rgb[3 * i + 2])));
    }
    return;
  }
  for (std::size_t i = 0; i < count; ++i) {
    std::uint16_t c[3] = {};
    std::memcpy(c, &rgb[6 * i], sizeof c);
    const auto y = static_cast<std::uint16_t>(luminance_bt709(c[0], c[1], c[2]));
    std::memcpy(&out[2 * i], &y, sizeof y);
  }
}

// A packed 8- or 16-bit frame of `width` x `height` (all bits significant), reduced from RGB
// when `rgb`.
inline void set_image_frame_info(FrameFileInfo& info, std::uint32_t width, std::uint32_t height,
                                 bool sixteen_bit, bool rgb) {
  info.reduced_from_colour = rgb;
  info.width_px = width;
  info.height_px = height;
  info.format = sixteen_bit ? PixelFormat::kMono16 : PixelFormat::kMono8;
  info.significant_bits = sixteen_bit ? 16 : 8;
  info.maxval = sixteen_bit ? 65535 : 255;
  info.stride_bytes = std::size_t{width} * (sixteen_bit ? 2 : 1);
  info.data_bytes = info.stride_bytes * height;
}

}  // namespace zenith::hal
