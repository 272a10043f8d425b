// Dark frames: the sensor's fixed pattern (bias, dark current, hot and warm pixels), taken with
// the shutter closed or as the per-pixel median of several sky frames (the stars move between
// them, the pattern does not), subtracted from each frame before centroiding.
//
// The subtraction adds the dark's median back (its pedestal): corrected = frame - dark +
// median(dark), clamped to the frame's codes. The corrected frame keeps its background level
// and its noise is not clipped at zero; what is removed is the pattern's departure from its
// median: hot and warm pixels, amplifier glow, column offsets. A dark must match the frame's
// size, pixel format and significant bits (the same camera settings); any other is refused.
// Fixed memory: the caller gives every buffer.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "calib/result.h"
#include "hal/camera.h"

namespace zenith::firmware {

enum class DarkError : std::uint8_t {
  kInvalidFrame,    // zero size, stride shorter than a row, data shorter than the frame
  kSizeMismatch,    // the dark's width x height differs from the frame's
  kFormatMismatch,  // the dark's pixel format or significant bits differ from the frame's
  kBufferTooSmall,  // the output cannot hold the frame
  kFrameCount,      // median of zero frames, or more than kMaxDarkFrames
};

const char* to_string(DarkError error);

// Most frames a median dark is made of.
inline constexpr std::size_t kMaxDarkFrames = 15;
// Pixels the pedestal (the dark's median) is estimated from: a regular subsample.
inline constexpr std::size_t kPedestalSamples = 4095;

// The median of a regular subsample of `dark`'s pixels, ADU (the dark's pedestal).
Result<std::uint32_t, DarkError> dark_pedestal_adu(const hal::FrameView& dark);

// The level and noise of a dark frame from the same subsample: median and robust sigma
// (1.4826 x the median absolute deviation, at least 0.5 ADU: quantisation), ADU.
struct DarkLevel {
  std::uint32_t median_adu = 0;
  double sigma_adu = 0.0;
};
Result<DarkLevel, DarkError> dark_level(const hal::FrameView& dark);
// The same of the pixels (col0 + k spacing, row0 + l spacing), k, l = 0, 1, ...: one colour of
// a Bayer mosaic with spacing 2. kInvalidFrame also for a zero spacing or a start outside.
Result<DarkLevel, DarkError> lattice_level(const hal::FrameView& frame, std::size_t col0,
                                           std::size_t row0, std::size_t spacing);

// Whether `frame`'s size, stride and data are consistent; the value of one pixel, ADU.
bool dark_frame_valid(const hal::FrameView& frame);
std::uint32_t pixel_adu(const hal::FrameView& frame, std::size_t col, std::size_t row);

// `frame` - `dark` + `pedestal_adu`, clamped to 0 .. 2^significant_bits - 1, into `out` (rows
// packed, the frame's format); `corrected` views `out` with the frame's metadata (times,
// sequence, exposure).
Status<DarkError> subtract_dark(const hal::FrameView& frame, const hal::FrameView& dark,
                                std::uint32_t pedestal_adu, std::span<std::byte> out,
                                hal::FrameView& corrected);

// The per-pixel median of `frames` (1..kMaxDarkFrames, all of one size and format; for an even
// count the mean of the two middle values, rounded down) into `out` (rows packed); `dark` views
// it with the first frame's geometry and format.
Status<DarkError> median_dark(std::span<const hal::FrameView> frames, std::span<std::byte> out,
                              hal::FrameView& dark);

}  // namespace zenith::firmware
