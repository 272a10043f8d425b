#include "hal/serial/termios/termios_serial_port.h"

#include <fcntl.h>
#include <poll.h>
#include <termios.h>

#include <cerrno>
#include <cstring>

#include "hal/linux_syscalls.h"

namespace zenith::hal {
namespace {

HalError from_result(long result) {
  return result < 0 ? hal_error_from_errno(static_cast<int>(-result)) : HalError::kNone;
}

bool speed_for(std::uint32_t baud, speed_t& speed) {
  struct Rate {
    std::uint32_t baud;
    speed_t speed;
  };
  static constexpr Rate kRates[] = {
      {50, B50},           {75, B75},           {110, B110},         {134, B134},
      {150, B150},         {200, B200},         {300, B300},         {600, B600},
      {1200, B1200},       {1800, B1800},       {2400, B2400},       {4800, B4800},
      {9600, B9600},       {19200, B19200},     {38400, B38400},     {57600, B57600},
      {115200, B115200},   {230400, B230400},   {460800, B460800},   {500000, B500000},
      {576000, B576000},   {921600, B921600},   {1000000, B1000000}, {1152000, B1152000},
      {1500000, B1500000}, {2000000, B2000000}, {2500000, B2500000}, {3000000, B3000000},
      {3500000, B3500000}, {4000000, B4000000},
  };
  for (const Rate& rate : kRates) {
    if (rate.baud == baud) {
      speed = rate.speed;
      return true;
    }
  }
  return false;
}

}  // namespace

HalError parse_serial_spec(std::string_view text, SerialSpec& spec) {
  SerialSpec parsed;
  if (text == "stdio") {
    parsed.is_stdio = true;
    spec = parsed;
    return HalError::kNone;
  }
  std::string_view device = text;
  const std::size_t colon = text.rfind(':');
  if (colon != std::string_view::npos) {
    const std::string_view digits = text.substr(colon + 1);
    if (digits.empty() || digits.size() > 7) return HalError::kInvalidArgument;
    std::uint32_t baud = 0;
    for (const char c : digits) {
      if (c < '0' || c > '9') return HalError::kInvalidArgument;
      baud = baud * 10 + static_cast<std::uint32_t>(c - '0');
    }
    parsed.baud = baud;
    device = text.substr(0, colon);
  }
  if (device.empty() || device.size() > SerialSpec::kMaxDeviceChars) {
    return HalError::kInvalidArgument;
  }
  std::memcpy(parsed.device.data(), device.data(), device.size());
  spec = parsed;
  return HalError::kNone;
}

HalError FdSerialPort::read(std::span<std::byte> out, std::size_t& bytes_read, int timeout_ms) {
  bytes_read = 0;
  if (read_fd_ < 0) return HalError::kInvalidArgument;
  if (out.empty()) return HalError::kNone;
  const int events = linux_sys::poll_one(read_fd_, POLLIN, timeout_ms);
  if (events < 0) return from_result(events);
  if (events == 0) return HalError::kTimeout;
  if ((events & POLLNVAL) != 0) return HalError::kInvalidArgument;
  // POLLHUP may come with data still queued: read it first, report the hang-up after.
  const long n = linux_sys::read(read_fd_, out.data(), out.size());
  if (n > 0) {
    bytes_read = static_cast<std::size_t>(n);
    return HalError::kNone;
  }
  if (n == -EAGAIN) return HalError::kTimeout;
  // A tty whose other side hung up reads EIO or 0; a pipe or file at its end reads 0.
  if (n == 0 || n == -EIO) {
    return hangup_is_end_of_stream_ ? HalError::kEndOfStream : HalError::kDeviceLost;
  }
  return from_result(n);
}

HalError FdSerialPort::write(std::span<const std::byte> data) {
  if (write_fd_ < 0) return HalError::kInvalidArgument;
  std::size_t done = 0;
  while (done < data.size()) {
    const long n = linux_sys::write(write_fd_, data.data() + done, data.size() - done);
    if (n >= 0) {
      done += static_cast<std::size_t>(n);
      continue;
    }
    if (n == -EINTR) continue;
    // EIO: the tty hung up; EPIPE: nobody reads the pipe any more (SIGPIPE ignored).
    if (n != -EAGAIN) return n == -EIO || n == -EPIPE ? HalError::kDeviceLost : from_result(n);
    const int events = linux_sys::poll_one(write_fd_, POLLOUT, kSerialWriteTimeoutMs);
    if (events == 0) return HalError::kTimeout;
    if (events < 0 && events != -EINTR) return from_result(events);
    if (events > 0 && (events & (POLLERR | POLLHUP)) != 0) return HalError::kDeviceLost;
  }
  return HalError::kNone;
}

HalError TermiosSerialPort::open(const char* device, std::uint32_t baud) {
  close();
  speed_t speed = B0;
  if (!speed_for(baud, speed)) return HalError::kInvalidArgument;
  const int fd = linux_sys::open(device, O_RDWR | O_NOCTTY | O_NONBLOCK);
  if (fd < 0) return from_result(fd);
  termios settings{};
  if (::tcgetattr(fd, &settings) != 0) {
    const HalError error = errno == ENOTTY ? HalError::kUnsupported : hal_error_from_errno(errno);
    linux_sys::close(fd);
    return error;
  }
  // Raw bytes: no line editing, echo, signals, CR/LF translation or software flow control.
  ::cfmakeraw(&settings);
  settings.c_cflag &= ~static_cast<tcflag_t>(CSIZE | PARENB | CSTOPB | CRTSCTS);
  settings.c_cflag |= CS8 | CREAD | CLOCAL;
  settings.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
  settings.c_cc[VMIN] = 0;
  settings.c_cc[VTIME] = 0;
  if (::cfsetispeed(&settings, speed) != 0 || ::cfsetospeed(&settings, speed) != 0 ||
      ::tcsetattr(fd, TCSANOW, &settings) != 0) {
    const HalError error = hal_error_from_errno(errno);
    linux_sys::close(fd);
    return error;
  }
  ::tcflush(fd, TCIOFLUSH);
  read_fd_ = fd;
  write_fd_ = fd;
  return HalError::kNone;
}

TermiosSerialPort::~TermiosSerialPort() { close(); }

StdioSerialPort::~StdioSerialPort() = default;

void TermiosSerialPort::close() {
  if (read_fd_ >= 0) linux_sys::close(read_fd_);
  read_fd_ = -1;
  write_fd_ = -1;
}

}  // namespace zenith::hal
