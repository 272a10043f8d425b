// The console's end of the serial line to zenithd: the hal's termios port (DEVICE[:baud]),
// the firmware's NMEA line assembler on what arrives, and a wait for the next verified line
// with a deadline. Host code: a device that cannot be opened or fails throws CommandError
// (exit status 3) with what to check.
#pragma once

#include <chrono>
#include <deque>
#include <optional>
#include <string>

#include "firmware/protocol/nmea.h"
#include "hal/serial/termios/termios_serial_port.h"
#include "tools/zenith/console/console_protocol.h"

namespace zenith::tools::console {

using Clock = std::chrono::steady_clock;

// SIGINT and SIGTERM set a flag instead of ending the program, so that a live line can be
// closed and links removed; interrupted() reads it.
void install_interrupt_handler();
bool interrupted();
// Forgets an interrupt that has been acted on.
void clear_interrupt();

class DeviceLink {
 public:
  // Opens "DEVICE[:BAUD]" raw 8N1 (default 115200 baud).
  explicit DeviceLink(const std::string& spec);

  const std::string& device() const { return device_; }

  // Writes one sentence (with its CR LF).
  void send(const std::string& sentence);

  // The next valid sentence the device sent, or nullopt when `deadline` passed first or an
  // interrupt came (interrupted()). Lines with bad checksums are skipped.
  std::optional<DeviceLine> next(Clock::time_point deadline);

 private:
  std::string device_;
  hal::TermiosSerialPort port_;
  firmware::protocol::LineAssembler assembler_;
  std::deque<DeviceLine> pending_;
};

}  // namespace zenith::tools::console
