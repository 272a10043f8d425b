#include "tools/zenith/console/device_link.h"

#include <signal.h>

#include <algorithm>
#include <array>
#include <csignal>

#include "tools/zenith/cli_support.h"

namespace zenith::tools::console {
namespace {

// Longest single wait, so that an interrupt is seen promptly.
constexpr int kMaxPollMs = 200;

volatile std::sig_atomic_t g_interrupted = 0;

extern "C" void on_interrupt(int) { g_interrupted = 1; }

}  // namespace

void install_interrupt_handler() {
  struct sigaction action {};
  action.sa_handler = on_interrupt;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;  // no SA_RESTART: a waiting poll returns at once
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

bool interrupted() { return g_interrupted != 0; }

void clear_interrupt() { g_interrupted = 0; }

DeviceLink::DeviceLink(const std::string& spec) {
  hal::SerialSpec parsed;
  if (hal::parse_serial_spec(spec, parsed) != hal::HalError::kNone || parsed.is_stdio) {
    throw CommandError(ExitStatus::kUsage, "--serial '" + spec +
                                               "' is not DEVICE[:BAUD] (for example "
                                               "/dev/ttyUSB0:115200 or /dev/pts/3)");
  }
  device_ = parsed.device.data();
  const hal::HalError opened = port_.open(parsed);
  if (opened == hal::HalError::kNone) return;
  if (opened == hal::HalError::kInvalidArgument) {
    throw CommandError(ExitStatus::kUsage, "--serial " + spec + ": the baud rate " +
                                               std::to_string(parsed.baud) +
                                               " is not supported: use a standard rate such as "
                                               "9600, 115200 or 921600");
  }
  std::string advice;
  switch (opened) {
    case hal::HalError::kNotFound:
      advice =
          "there is no such device: check the path (ls /dev/tty*), the cable or the "
          "USB adapter";
      break;
    case hal::HalError::kPermission:
      advice = "permission denied: add yourself to the 'dialout' group or run as root";
      break;
    case hal::HalError::kBusy:
      advice = "the device is in use by another program: close it first";
      break;
    case hal::HalError::kUnsupported:
      advice = "this is not a terminal device: give the serial port (a tty or pty)";
      break;
    default:
      advice = "check the device and try again";
      break;
  }
  throw CommandError(ExitStatus::kUnreadableInput, "cannot open serial device " + device_ + ": " +
                                                       hal::to_string(opened) + " — " + advice);
}

void DeviceLink::send(const std::string& sentence) {
  const auto* bytes = reinterpret_cast<const std::byte*>(sentence.data());
  const hal::HalError written = port_.write({bytes, sentence.size()});
  if (written != hal::HalError::kNone) {
    throw CommandError(ExitStatus::kUnreadableInput,
                       "cannot write to " + device_ + ": " + hal::to_string(written) +
                           " — check that the device is still connected");
  }
}

std::optional<DeviceLine> DeviceLink::next(Clock::time_point deadline) {
  std::array<std::byte, 256> buffer{};
  while (pending_.empty()) {
    if (interrupted()) return std::nullopt;
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
    if (left <= 0) return std::nullopt;
    std::size_t n = 0;
    const hal::HalError error =
        port_.read(buffer, n, static_cast<int>(std::min<long long>(left, kMaxPollMs)));
    for (std::size_t i = 0; i < n; ++i) {
      if (const auto line = assembler_.push(buffer[i])) {
        if (auto parsed = parse_device_line(*line)) pending_.push_back(std::move(*parsed));
      }
    }
    if (error == hal::HalError::kDeviceLost || error == hal::HalError::kEndOfStream) {
      throw CommandError(ExitStatus::kUnreadableInput,
                         device_ +
                             ": the line hung up — the other end closed it (is zenithd "
                             "still running?)");
    }
    if (error != hal::HalError::kNone && error != hal::HalError::kTimeout &&
        error != hal::HalError::kInterrupted && error != hal::HalError::kWouldBlock) {
      throw CommandError(ExitStatus::kUnreadableInput,
                         "cannot read from " + device_ + ": " + hal::to_string(error));
    }
  }
  DeviceLine line = std::move(pending_.front());
  pending_.pop_front();
  return line;
}

}  // namespace zenith::tools::console
