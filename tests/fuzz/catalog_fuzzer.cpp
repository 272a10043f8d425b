// libFuzzer target: arbitrary bytes as an on-board catalog image (a file or flash region the
// reader trusts no byte of). Each input is opened as it is, and again with its payload size and
// both CRC-32C fields made consistent, so that mutations reach the structural checks behind the
// checksums. When an image opens, every star it holds reads back in range, and cone searches
// return only stars inside the cone, brightest first, finding each star at its own position.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <numbers>
#include <span>

#include "calib/crc32c.h"
#include "catalog/catalog.h"
#include "catalog/catalog_format.h"

namespace {

using namespace zenith;
using namespace zenith::catalog;
namespace fmt = zenith::catalog::format;

void check(bool condition) {
  if (!condition) __builtin_trap();
}

// tools/fuzz.sh runs this target with -max_len=4096.
constexpr std::size_t kMaxImageBytes = 4096;
// Stars read back one by one, and cone search directions tried, per opened image.
constexpr std::uint32_t kMaxStarsChecked = 64;

double angle_rad(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

void check_cone(const CatalogView& view, const Eigen::Vector3d& dir, double radius_rad) {
  std::array<CatalogStar, 8> out{};
  const auto found = view.cone_search(dir, radius_rad, out);
  check(found.ok());
  check(found->count == (found->matched < out.size() ? found->matched : out.size()));
  check(found->matched <= view.size());
  for (std::size_t i = 0; i < found->count; ++i) {
    check(angle_rad(dir_icrs(out[i]), dir) <= radius_rad + 1e-9);
    if (i > 0) check(out[i - 1].vmag <= out[i].vmag);
  }
}

void exercise(std::span<const std::byte> image) {
  const auto opened = CatalogView::open(image);
  if (!opened) return;
  const CatalogView& view = *opened;
  check(view.info().size_bytes == image.size());
  check(!view.star(view.size()).ok());
  const std::uint32_t stars = view.size() < kMaxStarsChecked ? view.size() : kMaxStarsChecked;
  for (std::uint32_t id = 0; id < stars; ++id) {
    const auto star = view.star(id);
    check(star.ok() && star->id == id);
    check(star->ra_rad >= 0.0 && star->ra_rad < 2 * std::numbers::pi);
    check(std::fabs(star->dec_rad) <= std::numbers::pi / 2);
    check(star->vmag >= fmt::kVmagOffset && star->vmag <= fmt::kVmagMax);
    // A star is found at its own position.
    const Eigen::Vector3d dir = dir_icrs(*star);
    std::array<CatalogStar, 1> nearest{};
    const auto found = view.cone_search(dir, 1e-8, nearest);
    check(found.ok() && found->matched >= 1);
    check_cone(view, dir, 0.05);
  }
  check_cone(view, Eigen::Vector3d::UnitZ(), 0.3);
  check_cone(view, -Eigen::Vector3d::UnitZ(), std::numbers::pi / 2);
  check_cone(view, Eigen::Vector3d(1.0, 1.0, 0.0).normalized(), 1.0);
  std::array<CatalogStar, 2> out{};
  check(!view.cone_search(Eigen::Vector3d(2.0, 0.0, 0.0), 0.1, out).ok());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::byte> input(reinterpret_cast<const std::byte*>(data), size);
  exercise(input);
  if (size < fmt::kHeaderSize || size > kMaxImageBytes) return 0;
  static std::array<std::byte, kMaxImageBytes> image;
  std::memcpy(image.data(), data, size);
  std::byte* header = image.data();
  const std::span<const std::byte> payload(image.data() + fmt::kHeaderSize,
                                           size - fmt::kHeaderSize);
  fmt::store_u32(header + fmt::kOffPayloadSize, static_cast<std::uint32_t>(payload.size()));
  fmt::store_u32(header + fmt::kOffPayloadCrc, crc32c(payload));
  fmt::store_u32(header + fmt::kHeaderCrcOffset,
                 crc32c(std::span<const std::byte>(header, fmt::kHeaderCrcOffset)));
  exercise(std::span<const std::byte>(image.data(), size));
  return 0;
}
