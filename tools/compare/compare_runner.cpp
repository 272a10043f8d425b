// zenith_compare_runner: our side of tools/compare.sh, timed in-process. One frame per call,
// so that the comparison script can alternate it with the peer frame by frame:
//   centroids FRAME --repeat N       find_centroids N times; steady-clock time of each call and
//                                    the centroids of the last
//   identify FRAME --repeat N ...    the frame pipeline from the prior (centroids, observed places
//                                    of the cone, identification, attitude) N times; each call's
//                                    time and the ICRS directions of the image centre and of a
//                                    grid of pixels from the attitude (uncalibrated, or --calib)
//   icrs-from-ned FRAME              ned unit vectors (JSON array on stdin) -> ICRS RA/Dec at the
//                                    frame's time and site (for the simulator's truth)
// Time, site, weather, prior and catalog as for `zenith attitude` (the CLI's observing options).
// A separate program rather than a `zenith` subcommand: it exists only to be measured and
// prints timing JSON no user needs. Host code: failures throw and exit 1.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <iostream>
#include <iterator>
#include <memory>
#include <nlohmann/json.hpp>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "calib/calibration_params.h"
#include "calib/frames.h"
#include "firmware/image/centroid.h"
#include "firmware/pipeline/frame_pipeline.h"
#include "firmware/sim/sky_scene_provider.h"
#include "hal/frame_file/frame_file.h"
#include "tools/zenith/cli_support.h"

namespace {

using namespace zenith;
using Clock = std::chrono::steady_clock;

constexpr double kDegPerRad = 180.0 / std::numbers::pi;
constexpr double kRadPerDeg = std::numbers::pi / 180.0;

struct Options {
  std::string frame;
  int repeat = 100;
  tools::ObservingOptions observing;  // weather, base attitude (the prior), catalog
  double prior_radius_deg = 3.0;
  std::string calib_file;
};

calib::CalibrationParams load_calibration(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open the calibration");
  const std::vector<char> bytes((std::istreambuf_iterator<char>(in)),
                                std::istreambuf_iterator<char>());
  const auto parsed = calib::CalibrationParams::parse(
      std::as_bytes(std::span<const char>(bytes.data(), bytes.size())));
  if (!parsed.ok())
    throw std::runtime_error(path + ": " + std::string(calib::to_string(parsed.error())));
  return *parsed;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double elapsed_us(Clock::time_point begin, Clock::time_point end) {
  return std::chrono::duration<double, std::micro>(end - begin).count();
}

// CPU time of this thread: on a shared machine the wall time also counts other processes.
double thread_cpu_us() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e6 + static_cast<double>(t.tv_nsec) * 1e-3;
}

// Wall and CPU time of each timed call.
struct Timings {
  std::vector<double> wall_us, cpu_us;
  void add(Clock::time_point begin, Clock::time_point end, double cpu_begin, double cpu_end) {
    wall_us.push_back(elapsed_us(begin, end));
    cpu_us.push_back(cpu_end - cpu_begin);
  }
  void write(nlohmann::json& out) const {
    out["median_us"] = median(wall_us);
    out["median_cpu_us"] = median(cpu_us);
    out["times_us"] = wall_us;
    out["cpu_times_us"] = cpu_us;
  }
};

nlohmann::json radec_json(const catalog::RaDec& r) {
  return {r.ra_rad * kDegPerRad, r.dec_rad * kDegPerRad};
}

void run_centroids(const Options& o) {
  const tools::LoadedFrame frame = tools::load_frame(o.frame);
  const hal::FrameView view = frame.view();
  const firmware::PipelineConfig defaults;  // the centroider as the pipeline configures it
  auto workspace = std::make_unique<firmware::CentroidWorkspace>();
  auto result = std::make_unique<firmware::CentroidResult>();
  Timings timings;
  for (int i = 0; i < o.repeat; ++i) {
    const double cpu_begin = thread_cpu_us();
    const auto begin = Clock::now();
    const auto status = firmware::find_centroids(view, defaults.centroid, *workspace, *result);
    const auto end = Clock::now();
    const double cpu_end = thread_cpu_us();
    if (!status.ok()) throw std::runtime_error(firmware::to_string(status.error()));
    timings.add(begin, end, cpu_begin, cpu_end);
  }
  nlohmann::json stars = nlohmann::json::array();
  for (const firmware::Centroid& c : result->stars) {
    stars.push_back({{"col_px", c.col_px},
                     {"row_px", c.row_px},
                     {"flux_adu", c.flux_adu},
                     {"snr", c.snr},
                     {"flags", c.flags}});
  }
  nlohmann::json out = {{"frame", o.frame}, {"repeat", o.repeat}, {"stars", stars}};
  timings.write(out);
  std::cout << out.dump() << "\n";
}

// Centred pixels whose sky directions describe a pointing: the image centre first, then a 5 x 5
// grid over the frame (for the rotation about the boresight). compare.py uses the same grid.
std::vector<Eigen::Vector2d> pointing_grid_px() {
  std::vector<Eigen::Vector2d> grid{Eigen::Vector2d::Zero()};
  for (const double y : {-240.0, -120.0, 0.0, 120.0, 240.0}) {
    for (const double x : {-300.0, -150.0, 0.0, 150.0, 300.0}) grid.emplace_back(x, y);
  }
  return grid;
}

void run_identify(const Options& o) {
  const tools::LoadedFrame frame = tools::load_frame(o.frame);
  const hal::FrameView view = frame.view();
  const tools::OpenCatalog catalog(o.observing.catalog_file);
  // Without --calib: the identity model with the nominal optics, so that the attitude is that of
  // the nominal camera.
  const calib::CalibrationParams calibration =
      o.calib_file.empty() ? calib::CalibrationParams{} : load_calibration(o.calib_file);
  firmware::PipelineConfig config;
  config.optics = calibration.optics;
  config.prior_radius_rad = o.prior_radius_deg * kRadPerDeg;
  auto pipeline = std::make_unique<firmware::FramePipeline>(catalog.view(), config);
  auto stars = std::make_unique<firmware::FrameStars>();
  firmware::FrameContext context;
  context.conditions = tools::conditions_for(o.observing, &frame.info);
  context.r_base_from_ned =
      calib::r_base_from_ned(tools::parse_base_attitude(o.observing.base_attitude));
  Timings timings;
  nlohmann::json out = {{"frame", o.frame}, {"repeat", o.repeat}};
  Result<firmware::AttitudeEstimate, firmware::PipelineError> estimate =
      firmware::PipelineError::kIdentification;
  for (int i = 0; i < o.repeat; ++i) {
    pipeline->reset_tracking();
    const double cpu_begin = thread_cpu_us();
    const auto begin = Clock::now();
    const auto processed = pipeline->process(view, context, *stars);
    estimate = processed.ok()
                   ? pipeline->attitude(*stars, calibration)
                   : Result<firmware::AttitudeEstimate, firmware::PipelineError>(processed.error());
    const auto end = Clock::now();
    timings.add(begin, end, cpu_begin, thread_cpu_us());
  }
  timings.write(out);
  out["stars_detected"] = stars->detected;
  catalog::ObservedPlaceContext places;
  if (!places.init(context.conditions).ok()) throw std::runtime_error("bad conditions");
  // The prior's boresight, for the peer's position hint.
  const auto prior = places.icrs_from_ned(context.r_base_from_ned.transpose() *
                                          calibration.base_from_measured(Eigen::Vector2d::Zero()));
  if (prior.ok()) out["prior_icrs_deg"] = radec_json(*prior);
  if (!estimate.ok()) {
    out["valid"] = false;
    out["error"] = firmware::to_string(estimate.error());
  } else {
    const Eigen::Matrix3d ned_from_base = estimate->r_base_from_ned.transpose();
    nlohmann::json grid = nlohmann::json::array();
    for (const Eigen::Vector2d& p : pointing_grid_px()) {
      const auto sky = places.icrs_from_ned(ned_from_base * calibration.base_from_measured(p));
      if (!sky.ok()) throw std::runtime_error("pointing below the horizon");
      grid.push_back(radec_json(*sky));
    }
    out["valid"] = true;
    out["stars_matched"] = stars->stars.size();
    out["grid_icrs_deg"] = grid;
  }
  std::cout << out.dump() << "\n";
}

void run_icrs_from_ned(const Options& o) {
  const tools::LoadedFrame frame = tools::load_frame(o.frame);
  catalog::ObservedPlaceContext places;
  if (!places.init(tools::conditions_for(o.observing, &frame.info)).ok())
    throw std::runtime_error("bad conditions");
  const nlohmann::json in = nlohmann::json::parse(std::cin);
  nlohmann::json out = nlohmann::json::array();
  for (const auto& v : in) {
    const auto radec = places.icrs_from_ned(
        Eigen::Vector3d(v.at(0).get<double>(), v.at(1).get<double>(), v.at(2).get<double>()));
    if (!radec.ok()) throw std::runtime_error("direction below the horizon");
    out.push_back(radec_json(*radec));
  }
  std::cout << out.dump() << "\n";
}

void add_frame_options(CLI::App& cmd, Options& o) {
  cmd.add_option("frame", o.frame, "FITS or PGM frame")->required();
  tools::add_observing_options(cmd, o.observing);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Our side of tools/compare.sh: timed centroiding and identification"};
  app.require_subcommand(1);
  Options o;
  CLI::App* centroids = app.add_subcommand("centroids", "Time the centroider on one frame");
  add_frame_options(*centroids, o);
  centroids->add_option("--repeat", o.repeat, "Timed calls")->check(CLI::PositiveNumber);
  CLI::App* identify = app.add_subcommand("identify", "Time the pipeline from the prior");
  add_frame_options(*identify, o);
  identify->add_option("--repeat", o.repeat, "Timed calls")->check(CLI::PositiveNumber);
  identify->add_option("--prior-radius", o.prior_radius_deg, "Prior radius, degrees");
  identify->add_option("--calib", o.calib_file, "Calibration record (default: identity, nominal)");
  CLI::App* icrs = app.add_subcommand("icrs-from-ned", "ned unit vectors (stdin) to ICRS");
  add_frame_options(*icrs, o);
  try {
    app.parse(argc, argv);
    if (*centroids) run_centroids(o);
    if (*identify) run_identify(o);
    if (*icrs) run_icrs_from_ned(o);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const tools::CommandError& e) {
    std::fprintf(stderr, "zenith_compare_runner: %s\n", e.what());
    return static_cast<int>(e.status());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "zenith_compare_runner: %s\n", e.what());
    return 1;
  }
  return 0;
}
