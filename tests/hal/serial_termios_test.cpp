#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <string>
#include <vector>

#include "hal/serial/termios/termios_serial_port.h"

namespace zenith::hal {
namespace {

// A pseudo-terminal pair: the port under test opens the slave, the test drives the master.
class PtyPair {
 public:
  PtyPair() {
    master_ = ::posix_openpt(O_RDWR | O_NOCTTY);
    if (master_ >= 0 && ::grantpt(master_) == 0 && ::unlockpt(master_) == 0) {
      slave_name_ = ::ptsname(master_);
    }
  }
  PtyPair(const PtyPair&) = delete;
  PtyPair& operator=(const PtyPair&) = delete;
  ~PtyPair() { close_master(); }
  bool ok() const { return !slave_name_.empty(); }
  const char* slave_name() const { return slave_name_.c_str(); }
  void send(const std::string& bytes) const {
    ASSERT_EQ(::write(master_, bytes.data(), bytes.size()), static_cast<ssize_t>(bytes.size()));
  }
  std::string receive(std::size_t count) const {
    std::string got;
    while (got.size() < count) {
      pollfd entry{master_, POLLIN, 0};
      if (::poll(&entry, 1, 1000) <= 0) break;
      char chunk[256];
      const ssize_t n = ::read(master_, chunk, sizeof chunk);
      if (n <= 0) break;
      got.append(chunk, static_cast<std::size_t>(n));
    }
    return got;
  }
  void close_master() {
    if (master_ >= 0) ::close(master_);
    master_ = -1;
  }

 private:
  int master_ = -1;
  std::string slave_name_;
};

std::span<const std::byte> as_bytes(const std::string& text) {
  return std::as_bytes(std::span(text.data(), text.size()));
}

// Reads until `count` bytes arrived or a read fails.
std::string read_from(SerialPort& port, std::size_t count) {
  std::string got;
  std::array<std::byte, 64> buffer{};
  while (got.size() < count) {
    std::size_t n = 0;
    if (port.read(buffer, n, 1000) != HalError::kNone) break;
    got.append(reinterpret_cast<const char*>(buffer.data()), n);
  }
  return got;
}

TEST(TermiosSerialPort, RawEightBitBytesBothWays) {
  PtyPair pty;
  ASSERT_TRUE(pty.ok());
  TermiosSerialPort port;
  ASSERT_EQ(port.open(pty.slave_name()), HalError::kNone);

  // Bytes a cooked terminal would eat or change: NUL, ^C, XON/XOFF, CR, DEL, 8-bit.
  const std::string binary("\x00\x03\x11\x13\r\n\x7f\xff$PZEN*hh\r\n", 18);
  pty.send(binary);
  EXPECT_EQ(read_from(port, binary.size()), binary);
  ASSERT_EQ(port.write(as_bytes(binary)), HalError::kNone);
  EXPECT_EQ(pty.receive(binary.size()), binary);

  // The line discipline is raw 8N1 at the default 115200 baud.
  const int fd = ::open(pty.slave_name(), O_RDWR | O_NOCTTY);
  ASSERT_GE(fd, 0);
  termios settings{};
  ASSERT_EQ(::tcgetattr(fd, &settings), 0);
  ::close(fd);
  EXPECT_EQ(::cfgetospeed(&settings), static_cast<speed_t>(B115200));
  EXPECT_EQ(settings.c_cflag & CSIZE, static_cast<tcflag_t>(CS8));
  EXPECT_EQ(settings.c_cflag & (PARENB | CSTOPB | CRTSCTS), 0u);
  EXPECT_EQ(settings.c_lflag & (ICANON | ECHO | ISIG), 0u);
  EXPECT_EQ(settings.c_iflag & (IXON | ICRNL), 0u);
}

TEST(TermiosSerialPort, ReadTimesOutThenReportsHangup) {
  PtyPair pty;
  ASSERT_TRUE(pty.ok());
  TermiosSerialPort port;
  ASSERT_EQ(port.open(pty.slave_name(), 9600), HalError::kNone);
  std::array<std::byte, 16> buffer{};
  std::size_t n = 99;
  const auto before = std::chrono::steady_clock::now();
  EXPECT_EQ(port.read(buffer, n, 50), HalError::kTimeout);
  EXPECT_GE(std::chrono::steady_clock::now() - before, std::chrono::milliseconds(45));
  EXPECT_EQ(n, 0u);
  pty.close_master();
  EXPECT_EQ(port.read(buffer, n, 1000), HalError::kDeviceLost);
}

TEST(TermiosSerialPort, OpenErrors) {
  TermiosSerialPort port;
  EXPECT_EQ(port.open("/dev/does-not-exist"), HalError::kNotFound);
  EXPECT_EQ(port.open("/dev/null"), HalError::kUnsupported);  // not a terminal
  PtyPair pty;
  ASSERT_TRUE(pty.ok());
  EXPECT_EQ(port.open(pty.slave_name(), 12345), HalError::kInvalidArgument);
  std::array<std::byte, 4> buffer{};
  std::size_t n = 0;
  EXPECT_EQ(port.read(buffer, n, 0), HalError::kInvalidArgument);  // never opened
}

TEST(SerialSpec, Parses) {
  SerialSpec spec;
  ASSERT_EQ(parse_serial_spec("stdio", spec), HalError::kNone);
  EXPECT_TRUE(spec.is_stdio);
  ASSERT_EQ(parse_serial_spec("/dev/ttyUSB0", spec), HalError::kNone);
  EXPECT_FALSE(spec.is_stdio);
  EXPECT_STREQ(spec.device.data(), "/dev/ttyUSB0");
  EXPECT_EQ(spec.baud, 115200u);
  ASSERT_EQ(parse_serial_spec("/dev/ttyS1:4800", spec), HalError::kNone);
  EXPECT_STREQ(spec.device.data(), "/dev/ttyS1");
  EXPECT_EQ(spec.baud, 4800u);
  for (const char* bad : {"", ":9600", "/dev/ttyS1:", "/dev/ttyS1:fast", "/dev/ttyS1:12345678"}) {
    EXPECT_EQ(parse_serial_spec(bad, spec), HalError::kInvalidArgument) << bad;
  }
}

TEST(StdioSerialPort, PipesAndEndOfInput) {
  int to_port[2];
  int from_port[2];
  ASSERT_EQ(::pipe(to_port), 0);
  ASSERT_EQ(::pipe(from_port), 0);
  StdioSerialPort port(to_port[0], from_port[1]);
  ASSERT_EQ(::write(to_port[1], "$GPZDA\r\n", 8), 8);
  EXPECT_EQ(read_from(port, 8), "$GPZDA\r\n");
  ASSERT_EQ(port.write(as_bytes("$PZEN,ACK\r\n")), HalError::kNone);
  char out[16] = {};
  ASSERT_EQ(::read(from_port[0], out, sizeof out), 11);
  EXPECT_EQ(std::string(out, 11), "$PZEN,ACK\r\n");
  std::array<std::byte, 4> buffer{};
  std::size_t n = 0;
  EXPECT_EQ(port.read(buffer, n, 10), HalError::kTimeout);
  ::close(to_port[1]);
  EXPECT_EQ(port.read(buffer, n, 1000), HalError::kEndOfStream);
  // The reader of the output went away: reported, not fatal, once SIGPIPE is ignored.
  ::close(from_port[0]);
  const auto previous = std::signal(SIGPIPE, SIG_IGN);
  EXPECT_EQ(port.write(as_bytes("$PZEN,ACK\r\n")), HalError::kDeviceLost);
  std::signal(SIGPIPE, previous);
  for (const int fd : {to_port[0], from_port[1]}) ::close(fd);
}

}  // namespace
}  // namespace zenith::hal
