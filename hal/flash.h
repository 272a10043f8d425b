// Flash: a NOR-like persistent store (erase blocks that erase to 0xFF; programming can only
// clear bits). Backends: Linux MTD (hal/flash/mtd/) and a file that emulates the NOR rules
// (hal/flash/file/). The calibration store in firmware/ builds its A/B slots on this.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "hal/hal_error.h"

namespace zenith::hal {

class Flash {
 public:
  virtual ~Flash() = default;
  virtual std::size_t size_bytes() const = 0;
  virtual std::size_t erase_block_bytes() const = 0;
  virtual HalError read(std::size_t offset, std::span<std::byte> out) = 0;
  // Erases whole blocks: offset and length are multiples of erase_block_bytes().
  virtual HalError erase(std::size_t offset, std::size_t length) = 0;
  // Programs bytes (NOR rule: the result is old AND new).
  virtual HalError program(std::size_t offset, std::span<const std::byte> data) = 0;
  // Write-protects or releases whole blocks (a locked block refuses erase and program).
  virtual HalError set_locked(std::size_t offset, std::size_t length, bool locked) = 0;
};

}  // namespace zenith::hal
