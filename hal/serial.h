// SerialPort: a byte stream to the ship's systems (termios port, or stdin/stdout for tests).
#pragma once

#include <cstddef>
#include <span>

#include "hal/hal_error.h"

namespace zenith::hal {

class SerialPort {
 public:
  virtual ~SerialPort() = default;
  // Reads what is available, waiting up to timeout_ms for the first byte; bytes_read may be 0
  // on kTimeout.
  virtual HalError read(std::span<std::byte> out, std::size_t& bytes_read, int timeout_ms) = 0;
  // Writes all of `data` (blocking).
  virtual HalError write(std::span<const std::byte> data) = 0;
};

}  // namespace zenith::hal
