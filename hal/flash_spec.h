// FlashSpec: the `--flash` argument of the daemon, parsed into which flash backend to build:
// "file:PATH" (hal/flash/file/, optional ":SIZE:BLOCK" in bytes, k or M suffixes allowed) or
// "mtd:/dev/mtdN" (hal/flash/mtd/). The caller constructs and opens the backend.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "hal/hal_error.h"

namespace zenith::hal {

enum class FlashKind : std::uint8_t { kFile, kMtd };

struct FlashSpec {
  FlashKind kind = FlashKind::kFile;
  std::string_view path;       // a view into the parsed text
  std::size_t size_bytes = 0;  // file only; 0: the backend's default
  std::size_t erase_block_bytes = 0;
};

// kInvalidArgument for an unknown kind, an empty path, or sizes that are not numbers.
HalError parse_flash_spec(std::string_view text, FlashSpec& spec);

}  // namespace zenith::hal
