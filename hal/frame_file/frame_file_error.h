// Internal to the frame-file readers: records why a read failed and returns the error.
#pragma once

#include "hal/frame_file/frame_file.h"

namespace zenith::hal {

inline HalError frame_file_fail(FrameFileInfo& info, HalError error, const char* detail) {
  format_error_detail(info.error_detail, sizeof info.error_detail, "%s", detail);
  return error;
}

// The refusal of a frame that does not fit `buffer_bytes`: its size and what this build takes.
inline HalError frame_file_fail_too_large(FrameFileInfo& info, const char* kind,
                                          std::uint64_t width_px, std::uint64_t height_px,
                                          unsigned bits, std::size_t buffer_bytes) {
  format_error_detail(
      info.error_detail, sizeof info.error_detail,
      "%s frame is %llu x %llu at %u bits; this build takes at most %u x %u (a frame "
      "buffer of %zu bytes), %s",
      kind, static_cast<unsigned long long>(width_px), static_cast<unsigned long long>(height_px),
      bits, kSensorWidthPx, kSensorHeightPx, buffer_bytes, kFrameFormatsTaken);
  return HalError::kUnsupported;
}

}  // namespace zenith::hal
