// SHA-256 (FIPS 180-4), the salted hash of the maintenance code, and a constant-time compare.
// The device stores only salt and hash (MaintenanceKey), never the code.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

namespace zenith::firmware::protocol {

inline constexpr std::size_t kSha256DigestBytes = 32;
using Sha256Digest = std::array<std::byte, kSha256DigestBytes>;

// Incremental SHA-256: update() any number of times, then digest() once.
class Sha256 {
 public:
  Sha256();
  void update(std::span<const std::byte> data);
  void update(std::string_view text);
  Sha256Digest digest();

 private:
  void compress(const std::byte* block);

  std::array<std::uint32_t, 8> state_;
  std::array<std::byte, 64> block_{};
  std::size_t block_length_ = 0;
  std::uint64_t total_bytes_ = 0;
};

Sha256Digest sha256(std::span<const std::byte> data);

// True when a and b are equal; the time taken does not depend on where they differ.
bool constant_time_equal(std::span<const std::byte> a, std::span<const std::byte> b);

inline constexpr std::size_t kMaintenanceSaltBytes = 16;

// What the device stores of the maintenance code: a random salt and SHA-256(salt || code).
struct MaintenanceKey {
  std::array<std::byte, kMaintenanceSaltBytes> salt{};
  Sha256Digest hash{};
};

// Builds the key for `code` with a caller-provided random salt (e.g. from /dev/urandom).
MaintenanceKey make_maintenance_key(std::string_view code,
                                    std::span<const std::byte, kMaintenanceSaltBytes> salt);

// True when `code` hashes to the key's hash (constant-time compare).
bool maintenance_code_matches(const MaintenanceKey& key, std::string_view code);

}  // namespace zenith::firmware::protocol
