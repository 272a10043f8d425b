// CameraSpec: the `--camera` argument of the daemon and the CLI, parsed into which backend to
// build and its argument. The caller constructs the backend (each is its own library).
#pragma once

#include <cstdint>
#include <string_view>

#include "hal/hal_error.h"

namespace zenith::hal {

enum class CameraKind : std::uint8_t {
  kReplay,  // "replay:DIR" or "replay:FILE[,FILE...]" (hal/camera/replay/)
  kV4l2,    // "v4l2:/dev/videoN" (hal/camera/v4l2/)
  kUsb,     // "usb:VID:PID", hexadecimal (hal/camera/usb/)
  kSim,     // "sim" or "sim:OPTIONS" (hal/camera/sim/), options passed through unparsed
};

struct CameraSpec {
  CameraKind kind = CameraKind::kReplay;
  std::string_view argument;  // after "<kind>:", a view into the parsed text
  std::uint16_t usb_vendor_id = 0;
  std::uint16_t usb_product_id = 0;
};

// Parses a --camera string. Returns kInvalidArgument for an unknown kind, an empty replay or
// v4l2 argument, or a USB id that is not two 1-4 digit hexadecimal numbers.
HalError parse_camera_spec(std::string_view text, CameraSpec& spec);

const char* to_string(CameraKind kind);

}  // namespace zenith::hal
