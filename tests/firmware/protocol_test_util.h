// Helpers for the protocol tests: build a checksummed line, and feed bytes to an assembler.
#pragma once

#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

#include "firmware/protocol/nmea.h"

namespace zenith::firmware::protocol::testing {

// "$" + body + "*hh" (the checksum of body).
inline std::string with_checksum(std::string_view body) {
  char tail[4];
  std::snprintf(tail, sizeof(tail), "*%02X", nmea_checksum(body));
  return "$" + std::string(body) + tail;
}

// Feeds `bytes` and collects every line the assembler hands out.
inline std::vector<std::string> feed(LineAssembler& assembler, std::string_view bytes) {
  std::vector<std::string> lines;
  for (char c : bytes) {
    if (auto line = assembler.push(static_cast<std::byte>(c))) lines.emplace_back(*line);
  }
  return lines;
}

}  // namespace zenith::firmware::protocol::testing
