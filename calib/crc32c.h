// CRC-32C (Castagnoli, reflected polynomial 0x82F63B78, init and final XOR 0xFFFFFFFF): the
// checksum of every stored record and file (calibration record, flash slots, catalog payload).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

namespace zenith {

// CRC-32C of `bytes`. To checksum in pieces, pass the previous result as `crc`.
std::uint32_t crc32c(std::span<const std::byte> bytes, std::uint32_t crc = 0);

}  // namespace zenith
