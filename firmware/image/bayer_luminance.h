// Raw Bayer mosaic frames (a mono file whose pixels sit behind an RGGB, BGGR, GRBG or GBRG colour
// filter) to one grey image at full resolution, before dark-corrected frames are centroided.
//
// Each of the mosaic's four colour sub-lattices (a pixel in four) is scaled to the green ones'
// background level and noise: out = (v - level_c) * sigma_green / sigma_c + level_green, with
// level and sigma the median and 1.4826 x MAD of a regular subsample of that channel
// (lattice_level, firmware/image/dark_frame.h), green the mean of the two green sub-lattices. So
// the channels' different gains leave no checkerboard in the background and the noise stays
// what the centroider assumes: independent from pixel to pixel, one sigma for the tile. An
// interpolating demosaic does not: a bilinear one ([1 2 1] x [1 2 1] / 16, luminance R/4 + G/2 +
// B/4) correlates neighbouring pixels' noise, so that the centroider's smoothed threshold of 5
// sigma was 2.6 true sigma and a rendered 25-star frame gave 120-214 detections. What stays is a
// star's own colour cell pattern (its channels' signal weighed by their gain over their noise);
// a period of 2 px moves the centroid of a PSF of sigma s by about exp(-pi^2 s^2 / 2) of its
// contrast: 4 % at the centroider's smallest s = 0.8 px, 1e-5 at 1.5 px. Fixed memory: the
// caller gives the output.
#pragma once

#include <cstdint>
#include <span>

#include "calib/optics_file.h"
#include "calib/result.h"
#include "hal/camera.h"

namespace zenith::firmware {

enum class BayerError : std::uint8_t {
  kInvalidFrame,    // zero size, stride shorter than a row, data shorter than the frame
  kTooSmall,        // fewer than 2 x 2 pixels: not one colour cell
  kBufferTooSmall,  // the output cannot hold the frame
  kNotBayer,        // the layout is mono
};

const char* to_string(BayerError error);

// The mosaic `frame` behind the filter `layout` with its channels equalised into `out` (rows
// packed, the frame's format and bit depth, rounded and clamped to its codes); `luminance`
// views it with the frame's metadata.
Status<BayerError> bayer_luminance(const hal::FrameView& frame, calib::SensorLayout layout,
                                   std::span<std::byte> out, hal::FrameView& luminance);

}  // namespace zenith::firmware
