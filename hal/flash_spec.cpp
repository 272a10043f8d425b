#include "hal/flash_spec.h"

namespace zenith::hal {
namespace {

// "4096", "64k", "2M": bytes, KiB, MiB.
bool parse_size(std::string_view text, std::size_t& bytes) {
  std::size_t scale = 1;
  if (!text.empty() && (text.back() == 'k' || text.back() == 'K')) {
    scale = 1024;
    text.remove_suffix(1);
  } else if (!text.empty() && text.back() == 'M') {
    scale = 1024 * 1024;
    text.remove_suffix(1);
  }
  if (text.empty() || text.size() > 9) return false;
  std::size_t value = 0;
  for (const char c : text) {
    if (c < '0' || c > '9') return false;
    value = value * 10 + static_cast<std::size_t>(c - '0');
  }
  bytes = value * scale;
  return bytes != 0;
}

}  // namespace

HalError parse_flash_spec(std::string_view text, FlashSpec& spec) {
  FlashSpec parsed;
  if (text.starts_with("mtd:")) {
    parsed.kind = FlashKind::kMtd;
    parsed.path = text.substr(4);
  } else if (text.starts_with("file:")) {
    parsed.kind = FlashKind::kFile;
    std::string_view rest = text.substr(5);
    // Sizes come last, so a path may itself contain ':' only when both sizes are given.
    const std::size_t block_colon = rest.rfind(':');
    if (block_colon != std::string_view::npos) {
      const std::size_t size_colon = rest.rfind(':', block_colon - 1);
      if (size_colon == std::string_view::npos || block_colon == 0 ||
          !parse_size(rest.substr(size_colon + 1, block_colon - size_colon - 1),
                      parsed.size_bytes) ||
          !parse_size(rest.substr(block_colon + 1), parsed.erase_block_bytes)) {
        return HalError::kInvalidArgument;
      }
      rest = rest.substr(0, size_colon);
    }
    parsed.path = rest;
  } else {
    return HalError::kInvalidArgument;
  }
  if (parsed.path.empty()) return HalError::kInvalidArgument;
  spec = parsed;
  return HalError::kNone;
}

}  // namespace zenith::hal
