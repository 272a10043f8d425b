#include "tools/catalog_builder/stellarium_reader.h"

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <fstream>
#include <iterator>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace zenith::tools {

namespace {

constexpr std::uint32_t kStarFileMagic = 0x835f040a;
constexpr std::size_t kHeaderWords = 8;
constexpr std::size_t kStar1Size = 28;
constexpr std::size_t kStar2Size = 10;
constexpr double kStar1MaxPos = 2147483647.0;  // 2^31 - 1
constexpr double kStar2MaxPos = 524287.0;      // 2^19 - 1

using Triangle = std::array<Eigen::Vector3d, 3>;

// Zone triangles of an icosahedron subdivided `level` times, in Stellarium's zone order.
std::vector<Triangle> zone_triangles(std::uint32_t level) {
  const double g = (1.0 + std::sqrt(5.0)) / 2.0;
  const double b = 1.0 / std::sqrt(1.0 + g * g);
  const double a = b * g;
  const std::array<Eigen::Vector3d, 12> corners = {{{a, -b, 0},
                                                    {a, b, 0},
                                                    {-a, b, 0},
                                                    {-a, -b, 0},
                                                    {0, a, -b},
                                                    {0, a, b},
                                                    {0, -a, b},
                                                    {0, -a, -b},
                                                    {-b, 0, a},
                                                    {b, 0, a},
                                                    {b, 0, -a},
                                                    {-b, 0, -a}}};
  constexpr std::array<std::array<int, 3>, 20> kFaces = {
      {{1, 0, 10}, {0, 1, 9},   {0, 9, 6},  {9, 8, 6},  {0, 7, 10}, {6, 7, 0},   {7, 6, 3},
       {6, 8, 3},  {11, 10, 7}, {7, 3, 11}, {3, 2, 11}, {2, 3, 8},  {10, 11, 4}, {2, 4, 11},
       {5, 4, 2},  {2, 8, 5},   {4, 1, 10}, {4, 5, 1},  {5, 9, 1},  {8, 9, 5}}};
  std::vector<Triangle> zones;
  for (const auto& f : kFaces) zones.push_back({corners[f[0]], corners[f[1]], corners[f[2]]});
  for (std::uint32_t l = 0; l < level; ++l) {
    std::vector<Triangle> children;
    children.reserve(zones.size() * 4);
    for (const Triangle& t : zones) {
      const Eigen::Vector3d e0 = (t[1] + t[2]).normalized();
      const Eigen::Vector3d e1 = (t[2] + t[0]).normalized();
      const Eigen::Vector3d e2 = (t[0] + t[1]).normalized();
      children.push_back({t[0], e2, e1});
      children.push_back({e2, t[1], e0});
      children.push_back({e1, e0, t[2]});
      children.push_back({e0, e1, e2});
    }
    zones = std::move(children);
  }
  return zones;
}

struct ZoneFrame {
  Eigen::Vector3d centre;
  Eigen::Vector3d axis0;  // east
  Eigen::Vector3d axis1;  // north
};

ZoneFrame zone_frame(const Triangle& t) {
  ZoneFrame f;
  f.centre = (t[0] + t[1] + t[2]).normalized();
  f.axis0 = Eigen::Vector3d::UnitZ().cross(f.centre).normalized();
  f.axis1 = f.centre.cross(f.axis0);
  return f;
}

// The largest tangent-plane coordinate of any zone corner of the level.
double position_scale(const std::vector<Triangle>& zones) {
  double scale = 0.0;
  for (const Triangle& t : zones) {
    const ZoneFrame f = zone_frame(t);
    for (const Eigen::Vector3d& c : t) {
      const double m0 = (c - f.centre).dot(f.axis0);
      const double m1 = (c - f.centre).dot(f.axis1);
      const double h = std::sqrt(1.0 - m0 * m0 - m1 * m1);
      scale = std::max({scale, std::abs(m0) / h, std::abs(m1) / h});
    }
  }
  return scale;
}

std::uint32_t u32_at(const unsigned char* p) {
  return std::uint32_t{p[0]} | (std::uint32_t{p[1]} << 8) | (std::uint32_t{p[2]} << 16) |
         (std::uint32_t{p[3]} << 24);
}

// `bits` bits starting at bit `first` of a little-endian record, sign-extended if asked.
std::int64_t bit_field(const unsigned char* p, int first, int bits, bool is_signed) {
  std::uint64_t value = 0;
  for (int i = 0; i < bits; ++i) {
    const int bit = first + i;
    value |= static_cast<std::uint64_t>((p[bit / 8] >> (bit % 8)) & 1u) << i;
  }
  if (is_signed && (value >> (bits - 1)) & 1u) {
    return static_cast<std::int64_t>(value) - (std::int64_t{1} << bits);
  }
  return static_cast<std::int64_t>(value);
}

[[noreturn]] void fail(const std::filesystem::path& path, const std::string& what) {
  throw std::runtime_error(path.string() + ": " + what);
}

}  // namespace

StarFileInfo read_star_file(const std::filesystem::path& path, std::vector<SourceStar>& out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, "cannot open");
  const std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)),
                                         std::istreambuf_iterator<char>());
  if (bytes.size() < kHeaderWords * 4) fail(path, "shorter than the header");
  std::array<std::uint32_t, kHeaderWords> h{};
  for (std::size_t i = 0; i < kHeaderWords; ++i) h[i] = u32_at(bytes.data() + 4 * i);
  if (h[0] != kStarFileMagic) fail(path, "bad magic");
  StarFileInfo info;
  info.name = path.filename().string();
  info.type = h[1];
  info.level = h[4];
  const auto mag_min = static_cast<std::int32_t>(h[5]);
  const std::uint32_t mag_range = h[6];
  const std::uint32_t mag_steps = h[7];
  if (info.type > 1) fail(path, "record type " + std::to_string(info.type) + " not supported");
  if (info.level > 7 || mag_steps == 0) fail(path, "bad header");
  info.zones = 20u << (2 * info.level);
  const std::size_t record_size = info.type == 0 ? kStar1Size : kStar2Size;
  const std::size_t counts_end = kHeaderWords * 4 + std::size_t{info.zones} * 4;
  if (bytes.size() < counts_end) fail(path, "shorter than its zone table");
  std::vector<std::uint32_t> zone_counts(info.zones);
  std::uint64_t total = 0;
  for (std::uint32_t z = 0; z < info.zones; ++z) {
    zone_counts[z] = u32_at(bytes.data() + kHeaderWords * 4 + 4 * std::size_t{z});
    total += zone_counts[z];
  }
  if (bytes.size() != counts_end + total * record_size) fail(path, "size does not match counts");
  info.stars = static_cast<std::uint32_t>(total);

  const std::vector<Triangle> zones = zone_triangles(info.level);
  const double scale = position_scale(zones);
  const double max_pos = info.type == 0 ? kStar1MaxPos : kStar2MaxPos;
  info.vmag_min = 1e9;
  info.vmag_max = -1e9;
  const unsigned char* rec = bytes.data() + counts_end;
  for (std::uint32_t z = 0; z < info.zones; ++z) {
    const ZoneFrame f = zone_frame(zones[z]);
    for (std::uint32_t k = 0; k < zone_counts[z]; ++k, rec += record_size) {
      SourceStar star;
      double x0 = 0.0, x1 = 0.0;
      std::uint32_t mag = 0;
      if (info.type == 0) {
        star.hip =
            std::uint32_t{rec[0]} | (std::uint32_t{rec[1]} << 8) | (std::uint32_t{rec[2]} << 16);
        star.component = rec[3];
        x0 = static_cast<std::int32_t>(u32_at(rec + 4));
        x1 = static_cast<std::int32_t>(u32_at(rec + 8));
        mag = rec[13];
        star.parallax_mas = static_cast<std::int32_t>(u32_at(rec + 24)) * 0.01;
      } else {
        x0 = static_cast<double>(bit_field(rec, 0, 20, true));
        x1 = static_cast<double>(bit_field(rec, 20, 20, true));
        mag = static_cast<std::uint32_t>(bit_field(rec, 75, 5, false));
      }
      const Eigen::Vector3d dir =
          (f.centre + (scale / max_pos) * (x0 * f.axis0 + x1 * f.axis1)).normalized();
      star.ra_rad = std::atan2(dir.y(), dir.x());
      if (star.ra_rad < 0.0) star.ra_rad += 2.0 * std::numbers::pi;
      star.dec_rad = std::atan2(dir.z(), std::hypot(dir.x(), dir.y()));
      star.vmag = (mag_min + static_cast<double>(mag) * mag_range / mag_steps) / 1000.0;
      info.vmag_min = std::min(info.vmag_min, star.vmag);
      info.vmag_max = std::max(info.vmag_max, star.vmag);
      out.push_back(star);
    }
  }
  return info;
}

std::map<std::uint32_t, ProperMotion> read_hip_proper_motions(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) fail(path, "cannot open");
  std::map<std::uint32_t, ProperMotion> motions;
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    std::uint32_t hip = 0;
    ProperMotion pm;
    if (!(fields >> hip >> pm.pm_ra_cosdec_mas_per_yr >> pm.pm_dec_mas_per_yr)) {
      fail(path, "line " + std::to_string(line_number) + " is not 'HIP pmRA pmDE'");
    }
    motions[hip] = pm;
  }
  return motions;
}

const std::vector<std::string>& default_star_file_names() {
  static const std::vector<std::string> names = {"stars_0_0v0_8.cat", "stars_1_0v0_8.cat",
                                                 "stars_2_0v0_8.cat", "stars_3_1v0_4.cat"};
  return names;
}

}  // namespace zenith::tools
