// Raw Bayer mosaic frames (a mono file whose pixels sit behind an RGGB, BGGR, GRBG or GBRG colour
// filter) to luminance at full resolution, before dark-corrected frames are centroided.
//
// The mosaic is filtered with the separable kernel [1 2 1] x [1 2 1] / 16. Every 3 x 3 window of
// a Bayer mosaic, wherever it is centred, weighs its red samples 4/16, its green 8/16 and its
// blue 4/16, each channel as a bilinear demosaic interpolates it (green at a green site is also
// averaged with its four diagonal greens): the luminance R/4 + G/2 + B/4 of a bilinear demosaic.
// These are the only weights for which it has no residual colour pattern: a star of any colour is
// imaged the same wherever it falls on the 2 x 2 colour cell, so its centroid carries no
// cell-phase bias (BT.709's 0.2126/0.7152/0.0722 would leave a checkerboard of the channels'
// different gains), and the filter order itself does not matter. The kernel is symmetric, so a
// centroid is not shifted; it widens the PSF by 0.5 px^2 of variance per axis and averages the
// noise of nearby pixels. Edges are mirrored about the border pixel, which keeps the colour
// pattern. Fixed memory: the caller gives the output.
#pragma once

#include <cstdint>
#include <span>

#include "calib/result.h"
#include "hal/camera.h"

namespace zenith::firmware {

enum class BayerError : std::uint8_t {
  kInvalidFrame,    // zero size, stride shorter than a row, data shorter than the frame
  kTooSmall,        // fewer than 2 x 2 pixels: not one colour cell
  kBufferTooSmall,  // the output cannot hold the frame
};

const char* to_string(BayerError error);

// The luminance of the mosaic `frame` into `out` (rows packed, the frame's format and bit
// depth, rounded); `luminance` views it with the frame's metadata.
Status<BayerError> bayer_luminance(const hal::FrameView& frame, std::span<std::byte> out,
                                   hal::FrameView& luminance);

}  // namespace zenith::firmware
