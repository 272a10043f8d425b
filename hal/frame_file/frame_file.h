// Frame files: reading and writing recorded or simulated frames as binary PGM (P5, our own
// code) and FITS (primary HDU, through cfitsio). Used by the replay camera, the simulator and
// the host CLI. Readers fill a caller-provided pixel buffer (no heap of ours) and report the
// frame's metadata; on failure `FrameFileInfo::error_detail` says what was wrong.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "hal/camera.h"
#include "hal/frame_capacity.h"
#include "hal/hal_error.h"

namespace zenith::hal {

// A buffer of kFrameFileCapacityBytes holds any frame the readers take: the build's frame
// capacity (hal/frame_capacity.h) at 16 bits. Frames wider or taller than the capacity are
// refused even when their bytes would fit.
inline constexpr std::size_t kFrameFileCapacityBytes = kFrameCapacityBytes;

// "2011-12-14T11:53:39.343000Z" plus the terminating NUL.
inline constexpr std::size_t kIsoUtcCapacity = 32;
// Longest description of a failed read, with its terminating NUL.
inline constexpr std::size_t kFrameErrorDetailCapacity = 256;
// What the readers take, named by their size and format refusals.
inline constexpr const char* kFrameFormatsTaken =
    "8- or 16-bit mono (FITS BITPIX 8, or 16 with BZERO 32768 for unsigned, NAXIS 2; binary PGM "
    "P5 with maxval 1..65535)";

struct FrameSite {
  double latitude_deg = 0.0;   // geodetic, north positive
  double longitude_deg = 0.0;  // east positive
  double height_m = 0.0;       // above the ellipsoid
};

struct FrameFileInfo {
  std::uint32_t width_px = 0;
  std::uint32_t height_px = 0;
  PixelFormat format = PixelFormat::kMono8;
  std::uint8_t significant_bits = 8;  // bits needed for maxval
  std::uint32_t maxval = 0;           // largest legal sample (PGM maxval; 255/65535 for FITS)
  std::size_t stride_bytes = 0;       // rows are packed: width * bytes per sample
  std::size_t data_bytes = 0;         // bytes of the pixel buffer that were filled
  bool has_utc = false;               // FITS with DATE-AVG or DATE-OBS
  std::int64_t utc_mid_unix_ns = 0;   // middle of the exposure
  std::array<char, kIsoUtcCapacity> utc_mid_iso{};  // the same instant, ISO 8601 with 'Z'
  bool has_exposure = false;                        // FITS with EXPTIME
  std::uint32_t exposure_us = 0;
  bool has_site = false;  // FITS with SITELAT and SITELONG (SITEELEV optional, else 0)
  FrameSite site;
  // An RGB file (PNG, TIFF) the reader reduced to its luminance: already demosaicked, so not a
  // raw Bayer mosaic.
  bool reduced_from_colour = false;
  // The last read failed because the frame is larger than the build's frame capacity
  // (error_detail names the capacity and the rebuild that takes it).
  bool larger_than_capacity = false;
  // What was wrong with the last failed read ("" after a success): for a size or format
  // refusal, what the frame was and what this build takes.
  char error_detail[kFrameErrorDetailCapacity] = {};
};

// The frame a reader described: `info`'s geometry, format and times over the filled part of
// `pixels` (sequence and monotonic time are the caller's).
inline FrameView frame_view(const FrameFileInfo& info, std::span<const std::byte> pixels) {
  FrameView frame;
  frame.width_px = info.width_px;
  frame.height_px = info.height_px;
  frame.format = info.format;
  frame.significant_bits = info.significant_bits;
  frame.stride_bytes = info.stride_bytes;
  frame.data = pixels.first(info.data_bytes);
  frame.has_utc = info.has_utc;
  frame.utc_mid_unix_ns = info.utc_mid_unix_ns;
  frame.exposure_us = info.exposure_us;
  return frame;
}

// Reads a binary PGM (P5, maxval 1..65535; 16-bit samples big-endian in the file) into
// `pixels` as kMono8 or native-order kMono16, rows packed. Returns kNotFound/kPermission/kIo
// for the file, kCorrupt for a bad header or truncated data, kUnsupported when the frame is
// larger than the build's frame capacity or does not fit `pixels`.
HalError read_pgm(const char* path, std::span<std::byte> pixels, FrameFileInfo& info);

// Reads the primary HDU of a FITS file (NAXIS = 2, BITPIX 8, or 16 with BZERO = 32768 for
// unsigned samples) and its time (DATE-AVG, else DATE-OBS + EXPTIME/2; TIMESYS must be UTC
// when present), exposure (EXPTIME, seconds) and site (SITELAT, SITELONG, SITEELEV).
// Errors as read_pgm; kUnsupported also for other BITPIX or NAXIS.
HalError read_fits(const char* path, std::span<std::byte> pixels, FrameFileInfo& info);

// Reads a PGM or FITS file, chosen by the file's first bytes ("P5" or "SIMPLE").
HalError read_frame_file(const char* path, std::span<std::byte> pixels, FrameFileInfo& info);

// Writes `frame` as a binary PGM with the given maxval (0: 255 for kMono8, else
// 2^significant_bits - 1). Overwrites an existing file.
HalError write_pgm(const char* path, const FrameView& frame, std::uint32_t maxval = 0);

// Writes `frame` as a FITS primary HDU (BITPIX 8, or 16 with BZERO 32768), with EXPTIME from
// exposure_us and, when frame.has_utc, DATE-AVG (the middle), DATE-OBS (the start) and
// TIMESYS = 'UTC'; the site keywords when `site` is given. Overwrites an existing file.
HalError write_fits(const char* path, const FrameView& frame, const FrameSite* site = nullptr);

// Parses an ISO 8601 UTC instant "YYYY-MM-DD[THH:MM:SS[.fraction]][Z]" (as in FITS DATE-OBS)
// into ns since 1970 (leap seconds fold into the next second). kInvalidArgument if malformed
// or outside what int64 ns hold (after 2262-04-11T23:47:16.854775807, before about 1677-09-21).
HalError parse_iso_utc(std::string_view text, std::int64_t& unix_ns);

// Formats ns since 1970 as "YYYY-MM-DDTHH:MM:SS.ffffffZ" (microseconds, truncated toward the
// past). `out` must hold kIsoUtcCapacity characters; returns kInvalidArgument otherwise.
HalError format_iso_utc(std::int64_t unix_ns, std::span<char> out);

}  // namespace zenith::hal
