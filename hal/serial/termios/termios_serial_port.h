// Serial ports on file descriptors: TermiosSerialPort for `/dev/ttyXXX[:baud]` (raw 8N1, no
// flow control, default 115200 baud) and StdioSerialPort for `stdio` (stdin/stdout, for
// tests and pipes). Reads wait with poll() up to the timeout, then take what is there.
#pragma once

#include <unistd.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "hal/serial.h"

namespace zenith::hal {

inline constexpr std::uint32_t kDefaultBaud = 115200;
// How long write() waits for a full output queue to drain before it reports kTimeout.
inline constexpr int kSerialWriteTimeoutMs = 2000;

// The `--serial` argument: "stdio" or "DEVICE[:BAUD]".
struct SerialSpec {
  static constexpr std::size_t kMaxDeviceChars = 255;
  bool is_stdio = false;
  std::array<char, kMaxDeviceChars + 1> device{};  // NUL-terminated
  std::uint32_t baud = kDefaultBaud;
};

// kInvalidArgument for an empty or too long device, or a baud rate that is not a number.
HalError parse_serial_spec(std::string_view text, SerialSpec& spec);

// read()/write() on a pair of descriptors; the subclasses open them.
class FdSerialPort : public SerialPort {
 public:
  // kTimeout with bytes_read = 0 when nothing came; kEndOfStream when the input was closed
  // (stdin at EOF); kDeviceLost when the line hung up (pty master closed, USB adapter pulled).
  HalError read(std::span<std::byte> out, std::size_t& bytes_read, int timeout_ms) override;
  // kDeviceLost when the line hung up or the output pipe has no reader any more (the latter
  // only where the program ignores SIGPIPE, which otherwise ends it first).
  HalError write(std::span<const std::byte> data) override;

 protected:
  FdSerialPort() = default;
  int read_fd_ = -1;
  int write_fd_ = -1;
  bool hangup_is_end_of_stream_ = false;
};

class TermiosSerialPort final : public FdSerialPort {
 public:
  TermiosSerialPort() = default;
  TermiosSerialPort(const TermiosSerialPort&) = delete;
  TermiosSerialPort& operator=(const TermiosSerialPort&) = delete;
  ~TermiosSerialPort() override;

  // Opens the tty and sets raw 8N1 at `baud` (50 ... 4000000, one of the termios rates, else
  // kInvalidArgument). kUnsupported if the device is not a terminal.
  HalError open(const char* device, std::uint32_t baud = kDefaultBaud);
  HalError open(const SerialSpec& spec) { return open(spec.device.data(), spec.baud); }
  void close();
};

// stdin/stdout by default; the descriptors are not closed and their terminal modes are left
// as they are.
class StdioSerialPort final : public FdSerialPort {
 public:
  explicit StdioSerialPort(int read_fd = STDIN_FILENO, int write_fd = STDOUT_FILENO) {
    read_fd_ = read_fd;
    write_fd_ = write_fd;
    hangup_is_end_of_stream_ = true;
  }
  // Out of line so that the vtable lives in the (RTTI-free) library, not in every user.
  ~StdioSerialPort() override;
};

}  // namespace zenith::hal
