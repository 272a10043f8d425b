// Internal to the frame-file readers: records why a read failed and returns the error.
#pragma once

#include "hal/frame_file/frame_file.h"

namespace zenith::hal {

inline HalError frame_file_fail(FrameFileInfo& info, HalError error, const char* detail) {
  info.error_detail = detail;
  return error;
}

}  // namespace zenith::hal
