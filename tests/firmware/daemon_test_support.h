// Helpers of the daemon tests: NMEA input lines with their checksums, the seed's site and truth
// camera as a `sim:` camera spec, parsing of the daemon's $PZEN output, the calibration a
// flash file holds, a fresh flash file with the maintenance code, and a serial line of two pipes.
#pragma once

#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "calib/calibration_params.h"
#include "calib/projection.h"
#include "catalog/catalog.h"
#include "firmware/protocol/nmea.h"
#include "firmware/protocol/sha256.h"
#include "firmware/sim/truth_camera.h"
#include "firmware/store/calibration_store.h"
#include "hal/flash/file/file_flash.h"
#include "hal/serial/termios/termios_serial_port.h"

namespace zenith::firmware::daemon::test {

// The daemon's serial line as two pipes: the test writes its input and reads its output between
// steps (the output end does not block).
class PipeSerial {
 public:
  PipeSerial() {
    EXPECT_EQ(::pipe(input_), 0);
    EXPECT_EQ(::pipe(output_), 0);
    EXPECT_EQ(::fcntl(output_[0], F_SETFL, O_NONBLOCK), 0);
    port_ = std::make_unique<hal::StdioSerialPort>(input_[0], output_[1]);
  }
  ~PipeSerial() {
    for (int fd : {input_[0], input_[1], output_[0], output_[1]}) ::close(fd);
  }
  PipeSerial(const PipeSerial&) = delete;
  PipeSerial& operator=(const PipeSerial&) = delete;

  hal::SerialPort& port() { return *port_; }
  void send(const std::string& text) {
    ASSERT_EQ(::write(input_[1], text.data(), text.size()), static_cast<ssize_t>(text.size()));
  }
  // Everything the daemon wrote since the last call.
  std::string output() {
    std::string out;
    char buffer[4096];
    ssize_t n = 0;
    while ((n = ::read(output_[0], buffer, sizeof buffer)) > 0) out.append(buffer, n);
    return out;
  }

 private:
  int input_[2] = {-1, -1};
  int output_[2] = {-1, -1};
  std::unique_ptr<hal::StdioSerialPort> port_;
};

// A fresh file flash in the temp folder (`name` and the process id), removed when the test ends.
class TempFileFlash {
 public:
  explicit TempFileFlash(const std::string& name)
      : path_((std::filesystem::temp_directory_path() /
               (name + "_" + std::to_string(::getpid()) + ".flash"))
                  .string()) {
    reset();
  }
  ~TempFileFlash() {
    flash_.close();
    std::filesystem::remove(path_);
  }
  TempFileFlash(const TempFileFlash&) = delete;
  TempFileFlash& operator=(const TempFileFlash&) = delete;

  // Erased again, as a new file of `size_bytes` in 64 KiB blocks.
  void reset(std::size_t size_bytes = 512 * 1024) {
    flash_.close();
    std::filesystem::remove(path_);
    EXPECT_EQ(flash_.open(path_.c_str(), size_bytes, 64 * 1024), hal::HalError::kNone) << path_;
  }
  hal::FileFlash& flash() { return flash_; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  hal::FileFlash flash_;
};

// The maintenance code UNLOCK checks, stored as the factory does (all-zero salt).
inline void store_maintenance_code(hal::Flash& flash, std::string_view code) {
  store::CalibrationStore store(flash);
  ASSERT_TRUE(store.mount().ok());
  const std::array<std::byte, 16> salt{};
  ASSERT_TRUE(store.save_maintenance_key(protocol::make_maintenance_key(code, salt)).ok());
}

// "$BODY*hh\r\n" for BODY = "PZEN,UNLOCK,1234" etc.
inline std::string nmea(const std::string& body) {
  char checksum[3];
  std::snprintf(checksum, sizeof checksum, "%02X", protocol::nmea_checksum(body));
  return "$" + body + "*" + checksum + "\r\n";
}

// The seed's site (121d23'40" E, 38d31'20" N, 50 m) and weather, as sim options and as the
// $PZEN,SET commands that tell the daemon the same.
inline constexpr const char* kSeedUtc = "2011-12-14T11:53:39.343Z";
inline constexpr double kSeedSecondsOfDay = 11 * 3600 + 53 * 60 + 39.343;
inline const std::string kSiteOptions =
    "lat=38.5222222,lon=121.3944444,height=50,pressure=1013,temperature=5,humidity=0.5";
inline std::string site_commands() {
  return nmea("PZEN,SET,SITE,38.5222222,121.3944444,50") + nmea("PZEN,SET,WEATHER,1013,5,0.5");
}
// The truth camera of the pipeline test: mounting rotated 3 deg and tilted, focal lengths off
// by a few per mille, principal point off, radial and tangential distortion.
inline const std::string kCameraOptions =
    "rot=3,tilt_x=0.3,tilt_y=-0.2,fx=1.004,fy=0.997,ppx=2.5,ppy=-1.8,k1=1,p1=0.0002,p2=-0.0001";
inline TruthCamera seed_truth_camera() {
  constexpr double kDeg = 3.14159265358979323846 / 180.0;
  TruthCamera cam;
  cam.r_cam_from_base = TruthCamera::mounting(3.0 * kDeg, 0.3 * kDeg, -0.2 * kDeg);
  cam.focal_length_x_px *= 1.004;
  cam.focal_length_y_px *= 0.997;
  cam.principal_point_px = Eigen::Vector2d(2.5, -1.8);
  cam.k1 = 1.0;
  cam.p1 = 2e-4;
  cam.p2 = -1e-4;
  return cam;
}

// "--camera" value of a simulated run.
inline std::string sim_camera(const std::string& utc, int frames, double interval_s, int seed,
                              const std::string& extra = "") {
  std::ostringstream s;
  s << "sim:utc=" << utc << ',' << kSiteOptions << ',' << kCameraOptions << ",frames=" << frames
    << ",interval=" << interval_s << ",seed=" << seed;
  if (!extra.empty()) s << ',' << extra;
  return s.str();
}

// The command that starts the built zenithd: the emulator's words first in cross builds
// (CMAKE_CROSSCOMPILING_EMULATOR, separated by '|': CMake's list separator ';' cannot pass
// through a compile definition).
inline std::vector<std::string> zenithd_command() {
  std::vector<std::string> command;
  const std::string emulator = ZENITHD_EMULATOR;
  std::size_t start = 0;
  while (start < emulator.size()) {
    const std::size_t end = emulator.find('|', start);
    command.push_back(emulator.substr(start, end - start));
    if (end == std::string::npos) break;
    start = end + 1;
  }
  command.emplace_back(ZENITHD_PATH);
  return command;
}

// hhmmss.sss of seconds of the day.
inline std::string time_of_day(double seconds_of_day) {
  const int ms = static_cast<int>(std::lround(seconds_of_day * 1000.0)) % 86'400'000;
  char text[16];
  std::snprintf(text, sizeof text, "%02d%02d%02d.%03d", ms / 3'600'000, ms / 60'000 % 60,
                ms / 1000 % 60, ms % 1000);
  return text;
}

// $PASHR of an INS with the given attitude at a time of day.
inline std::string pashr(double seconds_of_day, double heading_deg, double pitch_deg,
                         double roll_deg) {
  char body[96];
  std::snprintf(body, sizeof body, "PASHR,%s,%.3f,T,%.3f,%.3f,0.00,0.010,0.010,0.020,1,1",
                time_of_day(seconds_of_day).c_str(), heading_deg, roll_deg, pitch_deg);
  return nmea(body);
}

// Comma fields of the output lines that start with `prefix` (e.g. "$PZEN,ATT"), checksum cut.
inline std::vector<std::vector<std::string>> lines_with(const std::string& output,
                                                        const std::string& prefix) {
  std::vector<std::vector<std::string>> out;
  std::istringstream in(output);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(prefix + ",", 0) != 0 && line.rfind(prefix + "*", 0) != 0) continue;
    line = line.substr(1, line.find('*') - 1);
    std::vector<std::string> fields;
    std::istringstream f(line);
    std::string field;
    while (std::getline(f, field, ',')) fields.push_back(field);
    if (!line.empty() && line.back() == ',') fields.emplace_back();
    out.push_back(fields);
  }
  return out;
}

inline std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The default catalog the build made (ZENITH_CATALOG_FILE), as bytes.
inline std::vector<std::byte> read_catalog_image() {
  const std::string text = read_text(ZENITH_CATALOG_FILE);
  const auto* bytes = reinterpret_cast<const std::byte*>(text.data());
  return {bytes, bytes + text.size()};
}

// The default catalog, opened: its bytes and the view of them (which points into them).
class DefaultCatalog {
 public:
  DefaultCatalog() : image_(read_catalog_image()) {
    const auto opened = catalog::CatalogView::open(image_);
    EXPECT_TRUE(opened.ok()) << ZENITH_CATALOG_FILE;
    if (opened.ok()) view_ = *opened;
  }
  DefaultCatalog(const DefaultCatalog&) = delete;
  DefaultCatalog& operator=(const DefaultCatalog&) = delete;
  const catalog::CatalogView& view() const { return view_; }

 private:
  std::vector<std::byte> image_;
  catalog::CatalogView view_;
};

// The active calibration of a file flash, and who made it.
struct StoredCalibration {
  calib::CalibrationParams params;
  store::CalibrationOrigin origin = store::CalibrationOrigin::kNone;
  std::uint32_t sequence = 0;
};
inline std::optional<StoredCalibration> stored_calibration(const std::string& flash_path) {
  hal::FileFlash flash;
  if (flash.open(flash_path.c_str(), 512 * 1024, 64 * 1024) != hal::HalError::kNone) return {};
  store::CalibrationStore store(flash);
  if (!store.mount().ok() || !store.calibrated()) return {};
  std::array<std::byte, store::kMaxCalibrationRecordBytes> record{};
  const auto length = store.read_active(record);
  if (!length.ok()) return {};
  const auto params = calib::CalibrationParams::parse({record.data(), *length});
  if (!params.ok()) return {};
  return StoredCalibration{*params, store.active().origin, store.active().sequence};
}

// RMS over a grid covering the frame of calibrated-minus-true reference coordinates (px).
inline double mapping_error_rms_px(const calib::CalibrationParams& params,
                                   const TruthCamera& camera) {
  double sum2 = 0.0;
  int n = 0;
  for (int gx = -5; gx <= 5; ++gx) {
    for (int gy = -4; gy <= 4; ++gy) {
      const Eigen::Vector2d ref(gx * 37.0, gy * 34.0);
      const Eigen::Vector3d dir_base = calib::base_from_reference(ref, params.optics);
      const auto measured = camera.centred_from_base(dir_base);
      if (!measured.ok()) continue;
      sum2 += (params.reference_from_measured(*measured) - ref).squaredNorm();
      ++n;
    }
  }
  return std::sqrt(sum2 / n);
}

// RMS over the same grid of the difference between two calibrations' mappings (px).
inline double mapping_difference_rms_px(const calib::CalibrationParams& a,
                                        const calib::CalibrationParams& b) {
  double sum2 = 0.0;
  int n = 0;
  for (int gx = -5; gx <= 5; ++gx) {
    for (int gy = -4; gy <= 4; ++gy) {
      const Eigen::Vector2d measured(gx * 37.0, gy * 34.0);
      sum2 +=
          (a.reference_from_measured(measured) - b.reference_from_measured(measured)).squaredNorm();
      ++n;
    }
  }
  return std::sqrt(sum2 / n);
}

}  // namespace zenith::firmware::daemon::test
