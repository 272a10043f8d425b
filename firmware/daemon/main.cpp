// zenithd: the star sensor's device program. Builds the hal backends named on the command line,
// maps the catalog and the lost-in-space pattern database (optional: without it frames are
// identified from the prior only), and runs the Daemon's main loop until --frames is reached, the
// camera's recording or simulation ends, or SIGTERM/SIGINT arrives. Logs go to stderr.
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>
#include <numbers>

#include "calib/optics_file.h"
#include "catalog/catalog.h"
#include "catalog/lost_in_space/pattern_database.h"
#include "firmware/daemon/daemon.h"
#include "firmware/daemon/daemon_options.h"
#include "firmware/daemon/sim_spec.h"
#include "firmware/sim/sim_ins_serial.h"
#include "firmware/sim/sky_scene_provider.h"
#include "hal/camera/replay/replay_camera.h"
#include "hal/camera/sim/sim_camera.h"
#include "hal/camera/usb/usb_camera.h"
#include "hal/camera/v4l2/v4l2_camera.h"
#include "hal/camera_spec.h"
#include "hal/clock/monotonic/monotonic_clock.h"
#include "hal/flash/file/file_flash.h"
#include "hal/flash/mtd/mtd_flash.h"
#include "hal/serial/termios/termios_serial_port.h"

namespace {

using namespace zenith;
using firmware::daemon::DaemonOptions;

// Exit codes: 0 finished or stopped by a signal; 1 a device was lost while running; 2 usage;
// 3 start-up failed (catalog, flash, camera, serial).
constexpr int kExitLost = 1;
constexpr int kExitUsage = 2;
constexpr int kExitStartup = 3;

volatile std::sig_atomic_t g_stop_signal = 0;

extern "C" void on_stop_signal(int signal_number) { g_stop_signal = signal_number; }

void install_signal_handlers() {
  struct sigaction action {};
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;  // no SA_RESTART: a blocking poll returns EINTR at once
  sigaction(SIGTERM, &action, nullptr);
  sigaction(SIGINT, &action, nullptr);
}

// A read-only memory mapping of the catalog file, for the life of the process.
struct MappedFile {
  const std::byte* data = nullptr;
  std::size_t size = 0;
};

// False with errno set to why (the callers print it): open, fstat or mmap's errno, ENODATA for
// an empty file, EFBIG for one larger than a 32-bit target's address space.
bool map_file(const char* path, MappedFile& out) {
  const int fd = ::open(path, O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  struct stat info {};
  int error = ::fstat(fd, &info) == 0 ? 0 : errno;
  if (error == 0 && info.st_size <= 0) error = ENODATA;
  if (error == 0 && static_cast<std::uint64_t>(info.st_size) > SIZE_MAX) error = EFBIG;
  if (error == 0) {
    void* address =
        ::mmap(nullptr, static_cast<std::size_t>(info.st_size), PROT_READ, MAP_PRIVATE, fd, 0);
    if (address == MAP_FAILED) {
      error = errno;
    } else {
      out.data = static_cast<const std::byte*>(address);
      out.size = static_cast<std::size_t>(info.st_size);
    }
  }
  ::close(fd);
  errno = error;
  return error == 0;
}

// The default pattern database: patterns.zpat in the catalog's folder (share/zenith/ by default).
bool default_patterns_path(const char* catalog_path, std::array<char, 4096>& path) {
  const char* slash = std::strrchr(catalog_path, '/');
  const std::size_t folder =
      slash == nullptr ? 0 : static_cast<std::size_t>(slash - catalog_path) + 1;
  constexpr char kName[] = "patterns.zpat";
  if (folder + sizeof(kName) > path.size()) return false;
  std::memcpy(path.data(), catalog_path, folder);
  std::memcpy(path.data() + folder, kName, sizeof(kName));
  return true;
}

// The pattern database of --patterns (a failure is a start-up error) or the default one (absent
// or unusable: said once, and the daemon runs without lost in space). True unless start-up must
// stop; `out` is empty when there is no database.
bool open_patterns(std::string_view given, const char* catalog_path,
                   const catalog::CatalogView& catalog, catalog::PatternDatabaseView& out) {
  std::array<char, 4096> path{};
  if (given.empty()) {
    if (!default_patterns_path(catalog_path, path)) return true;
  } else if (given.size() < path.size()) {
    given.copy(path.data(), given.size());
  }
  // The default database is optional; one asked for by --patterns is not.
  const char* off = given.empty()
                        ? "lost-in-space identification is off: frames are identified from the "
                          "prior only"
                        : "give a usable --patterns file, or leave the option out";
  MappedFile mapped;
  if (!map_file(path.data(), mapped)) {
    std::fprintf(stderr, "zenithd: pattern database %s: %s; %s\n", path.data(),
                 std::strerror(errno), off);
    return given.empty();
  }
  const auto opened = catalog::PatternDatabaseView::open({mapped.data, mapped.size});
  std::string_view problem;
  if (!opened.ok()) {
    problem = catalog::to_string(opened.error());
  } else if (!firmware::FramePipeline::patterns_match_catalog(*opened, catalog)) {
    problem = "built from another catalog (or empty)";
  }
  if (!problem.empty()) {
    ::munmap(const_cast<std::byte*>(mapped.data), mapped.size);
    std::fprintf(stderr, "zenithd: pattern database %s: %.*s; %s\n", path.data(),
                 static_cast<int>(problem.size()), problem.data(), off);
    return given.empty();
  }
  out = *opened;
  std::fprintf(stderr, "zenithd: pattern database %s: %u patterns of %u stars (lost in space on)\n",
               path.data(), static_cast<unsigned>(out.info().pattern_count),
               static_cast<unsigned>(out.info().star_count));
  return true;
}

// The camera of --optics (calib/optics_file.h) into `config`: its optics and focal-length
// tolerance. Without --optics the seed's sensor stands. False (printed) when it is unusable.
bool load_optics(std::string_view given, firmware::daemon::DaemonConfig& config) {
  if (given.empty()) return true;
  std::array<char, 4096> path{};
  if (given.size() >= path.size()) {
    std::fprintf(stderr, "zenithd: --optics path too long\n");
    return false;
  }
  given.copy(path.data(), given.size());
  MappedFile mapped;
  if (!map_file(path.data(), mapped)) {
    std::fprintf(stderr, "zenithd: optics file %s: %s\n", path.data(), std::strerror(errno));
    return false;
  }
  calib::OpticsFileDiagnostic where;
  const auto parsed =
      calib::parse_optics_file({reinterpret_cast<const char*>(mapped.data), mapped.size}, where);
  ::munmap(const_cast<std::byte*>(mapped.data), mapped.size);
  if (!parsed.ok()) {
    const std::string_view why = calib::to_string(parsed.error());
    std::fprintf(stderr, "zenithd: optics file %s, line %zu: %.*s '%s' (calib/README.md)\n",
                 path.data(), where.line, static_cast<int>(why.size()), why.data(),
                 where.key.data());
    return false;
  }
  firmware::PipelineConfig& pipeline = config.pipeline;
  pipeline.optics = parsed->optics;
  pipeline.lost_in_space.focal_tolerance = parsed->focal_length_tolerance;
  pipeline.identifier.focal_tolerance =
      std::max(pipeline.identifier.focal_tolerance, parsed->focal_length_tolerance);
  config.sensor = parsed->sensor;
  if (config.sensor != calib::SensorLayout::kMono) {
    const std::string_view layout = calib::to_string(config.sensor);
    std::fprintf(stderr, "zenithd: %.*s sensor: colour channels equalised before centroiding\n",
                 static_cast<int>(layout.size()), layout.data());
  }
  return true;
}

// The default catalog: share/zenith/stars.zcat beside the bin/ folder the program runs from
// (the install prefix, or the build tree, which has the same layout).
bool default_catalog_path(std::array<char, 4096>& path) {
  const ssize_t length = ::readlink("/proc/self/exe", path.data(), path.size() - 1);
  if (length <= 0) return false;
  path[static_cast<std::size_t>(length)] = '\0';
  char* slash = std::strrchr(path.data(), '/');
  if (slash == nullptr) return false;
  *slash = '\0';
  constexpr char kRelative[] = "/../share/zenith/stars.zcat";
  if (std::strlen(path.data()) + sizeof(kRelative) > path.size()) return false;
  std::strcat(path.data(), kRelative);
  return true;
}

// The flash backend of --flash, opened.
std::unique_ptr<hal::Flash> open_flash(std::string_view text) {
  firmware::daemon::FlashSpec spec;
  if (!firmware::daemon::parse_flash_spec(text, spec).ok()) {
    std::fprintf(stderr, "zenithd: %s\n",
                 firmware::daemon::to_string(firmware::daemon::OptionsError::kBadFlash));
    return nullptr;
  }
  hal::HalError error = hal::HalError::kNone;
  std::unique_ptr<hal::Flash> flash;
  if (spec.kind == firmware::daemon::FlashKind::kFile) {
    auto file = std::make_unique<hal::FileFlash>();
    error = file->open(spec.path.data(), spec.size_bytes,
                       firmware::daemon::FlashSpec::kFileEraseBlockBytes);
    flash = std::move(file);
  } else {
    auto mtd = std::make_unique<hal::MtdFlash>();
    error = mtd->open(spec.path.data());
    flash = std::move(mtd);
  }
  if (error != hal::HalError::kNone) {
    std::fprintf(stderr, "zenithd: flash %s: %s\n", spec.path.data(), hal::to_string(error));
    return nullptr;
  }
  return flash;
}

int set_maintenance_code(hal::Flash& flash, std::string_view code) {
  std::array<std::byte, firmware::protocol::kMaintenanceSaltBytes> salt{};
  if (::getrandom(salt.data(), salt.size(), 0) != static_cast<ssize_t>(salt.size())) {
    std::fprintf(stderr, "zenithd: no random salt: %s\n", std::strerror(errno));
    return kExitStartup;
  }
  firmware::store::CalibrationStore store(flash);
  const auto mounted = store.mount();
  if (!mounted.ok() && mounted.error() != firmware::store::StoreError::kFlash) {
    std::fprintf(stderr, "zenithd: flash: %s\n", firmware::store::to_string(mounted.error()));
    return kExitStartup;
  }
  const auto saved =
      store.save_maintenance_key(firmware::protocol::make_maintenance_key(code, salt));
  if (!saved.ok()) {
    std::fprintf(stderr, "zenithd: storing the maintenance key: %s\n",
                 firmware::store::to_string(saved.error()));
    return kExitStartup;
  }
  std::fprintf(stderr, "zenithd: maintenance code set\n");
  return 0;
}

// The camera of --camera and what it needs (the sim camera's scene provider).
struct CameraBackend {
  std::unique_ptr<firmware::SkySceneProvider> scene;
  std::unique_ptr<hal::Camera> camera;
  const hal::sim::SimCamera* sim_camera = nullptr;  // `camera`, when it is the sim camera
  // A sim camera's simulated INS (ins_hz=): its stream and the serial port that carries it.
  std::unique_ptr<firmware::InsStream> ins;
  firmware::SimInsTimeline ins_timeline;
  std::unique_ptr<hal::SerialPort> ins_serial;
};

bool make_camera(std::string_view text, const catalog::CatalogView& catalog,
                 CameraBackend& backend) {
  hal::CameraSpec spec;
  if (hal::parse_camera_spec(text, spec) != hal::HalError::kNone) {
    std::fprintf(stderr, "zenithd: bad --camera '%.*s'\n", static_cast<int>(text.size()),
                 text.data());
    return false;
  }
  switch (spec.kind) {
    case hal::CameraKind::kReplay:
      backend.camera = std::make_unique<hal::ReplayCamera>(spec.argument);
      return true;
    case hal::CameraKind::kSim: {
      firmware::daemon::SimSpec sim;
      std::string_view bad;
      const auto parsed = firmware::daemon::parse_sim_spec(spec.argument, sim, bad);
      if (!parsed.ok()) {
        std::fprintf(stderr, "zenithd: --camera sim: %s '%.*s'\n",
                     firmware::daemon::to_string(parsed.error()), static_cast<int>(bad.size()),
                     bad.data());
        return false;
      }
      backend.scene =
          std::make_unique<firmware::SkySceneProvider>(catalog, sim.sky, sim.zero_point_e_per_s);
      if (sim.moving) backend.scene->set_motion(sim.motion, sim.camera.start_utc_unix_ns);
      auto sim_camera = std::make_unique<hal::sim::SimCamera>(sim.camera, *backend.scene);
      backend.sim_camera = sim_camera.get();
      backend.camera = std::move(sim_camera);
      if (sim.ins) {
        backend.ins = std::make_unique<firmware::InsStream>(
            sim.motion, sim.camera.start_utc_unix_ns, sim.ins_stream);
        backend.ins_timeline = {sim.ins_delivery_s};
      }
      return true;
    }
    case hal::CameraKind::kV4l2: {
      hal::V4l2CameraConfig config;
      std::array<char, hal::V4l2CameraConfig::kMaxPathChars + 1> device{};
      if (spec.argument.size() > hal::V4l2CameraConfig::kMaxPathChars) return false;
      spec.argument.copy(device.data(), spec.argument.size());
      if (hal::v4l2_config_for(device.data(), config) != hal::HalError::kNone) return false;
      backend.camera = std::make_unique<hal::V4l2Camera>(config);
      return true;
    }
    case hal::CameraKind::kUsb: {
      hal::UsbCameraConfig config;
      config.vendor_id = spec.usb_vendor_id;
      config.product_id = spec.usb_product_id;
      backend.camera = std::make_unique<hal::UsbCamera>(config);
      return true;
    }
  }
  return false;
}

// The serial port of --serial, opened.
std::unique_ptr<hal::SerialPort> open_serial(std::string_view text) {
  if (text == "stdio") return std::make_unique<hal::StdioSerialPort>();
  hal::SerialSpec spec;
  if (hal::parse_serial_spec(text, spec) != hal::HalError::kNone) {
    std::fprintf(stderr, "zenithd: bad --serial '%.*s'\n", static_cast<int>(text.size()),
                 text.data());
    return nullptr;
  }
  auto port = std::make_unique<hal::TermiosSerialPort>();
  if (const hal::HalError error = port->open(spec); error != hal::HalError::kNone) {
    std::fprintf(stderr, "zenithd: serial %s: %s\n", spec.device.data(), hal::to_string(error));
    return nullptr;
  }
  return port;
}

void log_counters(const firmware::daemon::Daemon& daemon) {
  const auto& c = daemon.counters();
  std::fprintf(stderr,
               "zenithd: state %s; frames %llu, attitudes %llu, dropped %llu, camera errors %llu, "
               "restarts %llu, identification failures %llu, without time %llu, rejected "
               "sentences %llu, commands %llu (NAK %llu), output errors %llu, calibrations "
               "stored %llu, failed %llu, frames skipped %llu, lost in space %llu\n",
               firmware::daemon::to_string(daemon.state()),
               static_cast<unsigned long long>(c.frames),
               static_cast<unsigned long long>(c.attitudes),
               static_cast<unsigned long long>(c.dropped_frames),
               static_cast<unsigned long long>(c.camera_errors),
               static_cast<unsigned long long>(c.camera_restarts),
               static_cast<unsigned long long>(c.identification_failures),
               static_cast<unsigned long long>(c.frames_without_time),
               static_cast<unsigned long long>(c.rejected_sentences),
               static_cast<unsigned long long>(c.commands), static_cast<unsigned long long>(c.naks),
               static_cast<unsigned long long>(c.output_errors),
               static_cast<unsigned long long>(c.calibrations_stored),
               static_cast<unsigned long long>(c.calibrations_failed),
               static_cast<unsigned long long>(c.calibration_frames_skipped),
               static_cast<unsigned long long>(c.lost_in_space));
}

}  // namespace

int main(int argc, char** argv) {
  DaemonOptions options;
  std::string_view offending;
  const auto parsed = firmware::daemon::parse_options(argc, argv, options, offending);
  if (!parsed.ok()) {
    if (parsed.error() == firmware::daemon::OptionsError::kHelp) {
      std::fputs(firmware::daemon::usage_text(), stdout);
      return 0;
    }
    std::fprintf(stderr, "zenithd: %s%s%.*s\n%s", firmware::daemon::to_string(parsed.error()),
                 offending.empty() ? "" : ": ", static_cast<int>(offending.size()),
                 offending.data(), firmware::daemon::usage_text());
    return kExitUsage;
  }
  install_signal_handlers();

  const std::unique_ptr<hal::Flash> flash = open_flash(options.flash);
  if (!flash) return kExitStartup;
  if (options.set_maintenance_code) return set_maintenance_code(*flash, options.maintenance_code);

  std::array<char, 4096> catalog_path{};
  if (options.catalog.empty()) {
    if (!default_catalog_path(catalog_path)) {
      std::fprintf(stderr, "zenithd: cannot locate the default catalog; give --catalog\n");
      return kExitStartup;
    }
  } else if (options.catalog.size() < catalog_path.size()) {
    options.catalog.copy(catalog_path.data(), options.catalog.size());
  }
  MappedFile mapped;
  if (!map_file(catalog_path.data(), mapped)) {
    std::fprintf(stderr, "zenithd: catalog %s: %s\n", catalog_path.data(), std::strerror(errno));
    return kExitStartup;
  }
  const auto opened = catalog::CatalogView::open({mapped.data, mapped.size});
  if (!opened.ok()) {
    std::fprintf(stderr, "zenithd: catalog %s: %.*s\n", catalog_path.data(),
                 static_cast<int>(catalog::to_string(opened.error()).size()),
                 catalog::to_string(opened.error()).data());
    return kExitStartup;
  }
  const catalog::CatalogView catalog = *opened;
  catalog::PatternDatabaseView patterns;
  if (!open_patterns(options.patterns, catalog_path.data(), catalog, patterns)) return kExitStartup;

  CameraBackend camera;
  if (!make_camera(options.camera, catalog, camera)) return kExitStartup;
  const std::unique_ptr<hal::SerialPort> line = open_serial(options.serial);
  if (!line) return kExitStartup;
  hal::SerialPort* serial = line.get();
  if (camera.ins) {
    camera.ins_serial = std::make_unique<firmware::SimInsSerial>(
        *line, *camera.ins, *camera.sim_camera, camera.ins_timeline);
    serial = camera.ins_serial.get();
  }
  const hal::MonotonicClock clock;

  firmware::daemon::DaemonConfig config;
  config.max_frames = options.frames;
  if (!load_optics(options.optics, config)) return kExitStartup;
  config.timed_exposures = options.timed_exposures;
  config.pipeline.estimate_streak_rate = options.gyro_free_streaks;
  if (camera.sim_camera != nullptr) {
    config.exposure_plan.nominal_exposure_s = camera.sim_camera->exposure_us() * 1e-6;
  }
  if (options.max_boresight_sigma_arcsec > 0.0) {
    config.pipeline.max_about_boresight_sigma_rad =
        options.max_boresight_sigma_arcsec / 3600.0 * std::numbers::pi / 180.0;
  }
  auto daemon =
      std::make_unique<firmware::daemon::Daemon>(catalog, *camera.camera, *serial, *flash, clock,
                                                 config, patterns.empty() ? nullptr : &patterns);
  if (const auto started = daemon->start(); !started.ok()) {
    std::fprintf(stderr, "zenithd: %s\n", firmware::daemon::to_string(started.error()));
    return kExitStartup;
  }
  std::fprintf(stderr, "zenithd: running (catalog %s, %u stars)\n", catalog_path.data(),
               static_cast<unsigned>(catalog.size()));
  int exit_code = 0;
  while (g_stop_signal == 0) {
    const auto outcome = daemon->step();
    if (outcome == firmware::daemon::StepOutcome::kContinue) continue;
    if (outcome != firmware::daemon::StepOutcome::kFinished) exit_code = kExitLost;
    break;
  }
  if (g_stop_signal != 0) std::fprintf(stderr, "zenithd: signal %d: stopping\n", g_stop_signal);
  daemon->stop();
  log_counters(*daemon);
  return exit_code;
}
