#include "hal/camera_spec.h"

namespace zenith::hal {
namespace {

bool parse_hex16(std::string_view text, std::uint16_t& value) {
  if (text.empty() || text.size() > 4) return false;
  unsigned result = 0;
  for (const char c : text) {
    unsigned digit = 0;
    if (c >= '0' && c <= '9') {
      digit = static_cast<unsigned>(c - '0');
    } else if (c >= 'a' && c <= 'f') {
      digit = static_cast<unsigned>(c - 'a' + 10);
    } else if (c >= 'A' && c <= 'F') {
      digit = static_cast<unsigned>(c - 'A' + 10);
    } else {
      return false;
    }
    result = result * 16 + digit;
  }
  value = static_cast<std::uint16_t>(result);
  return true;
}

}  // namespace

HalError parse_camera_spec(std::string_view text, CameraSpec& spec) {
  const std::size_t colon = text.find(':');
  const std::string_view kind = text.substr(0, colon);
  const std::string_view argument =
      colon == std::string_view::npos ? std::string_view{} : text.substr(colon + 1);
  CameraSpec parsed;
  parsed.argument = argument;
  if (kind == "replay" || kind == "v4l2") {
    if (argument.empty()) return HalError::kInvalidArgument;
    parsed.kind = kind == "replay" ? CameraKind::kReplay : CameraKind::kV4l2;
  } else if (kind == "usb") {
    const std::size_t separator = argument.find(':');
    if (separator == std::string_view::npos ||
        !parse_hex16(argument.substr(0, separator), parsed.usb_vendor_id) ||
        !parse_hex16(argument.substr(separator + 1), parsed.usb_product_id)) {
      return HalError::kInvalidArgument;
    }
    parsed.kind = CameraKind::kUsb;
  } else if (kind == "sim") {
    parsed.kind = CameraKind::kSim;
  } else {
    return HalError::kInvalidArgument;
  }
  spec = parsed;
  return HalError::kNone;
}

const char* to_string(CameraKind kind) {
  switch (kind) {
    case CameraKind::kReplay:
      return "replay";
    case CameraKind::kV4l2:
      return "v4l2";
    case CameraKind::kUsb:
      return "usb";
    case CameraKind::kSim:
      return "sim";
  }
  return "unknown";
}

}  // namespace zenith::hal
