// Lost-in-space evaluation frames, shared by the CTest (tests/firmware/lost_in_space_frames_test)
// and the benchmark/evaluation (tests/bench/bench_lost_in_space.cpp): frames at uniformly random
// sky pointings (or around a galactic pole) rendered with the full simulator — the catalog
// imaged through a truth camera (firmware/sim) and drawn by the sky renderer (hal/camera/sim)
// with a ship's trailing, background gradient, hot pixels, photon and read noise — plus the
// truth a solver is judged against: the camera's attitude w.r.t. ICRS and the catalog star of
// every detection. Deterministic: frame `index` of seed `seed` is always the same frame.
//
// Pointing. A site at sin(latitude) and longitude uniform images a zenith uniform on the sky;
// the ship's heading (uniform), pitch and roll (a few degrees) and the camera's mounting error
// (turned and tilted by up to ~2 deg from the nominal mounting) move the boresight by an
// independent rotation with uniform azimuth, which keeps it uniform. Pole frames put the
// zenith in a cap around a galactic pole (the site found by iterating the observed place).
//
// Truth attitude. The solver fits a pinhole camera centred on the frame, so its attitude is
// that of the sky as the frame shows it: the boresight is the ICRS direction (astrometric place
// of the frame's date, by inverting the observed place: aberration, refraction) imaged at the
// frame's centre, and x_cam points toward the direction imaged 100 px to the right. The truth
// camera's principal point and distortion are inside that definition, not errors of the solver.
#pragma once

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <span>
#include <vector>

#include "calib/frames.h"
#include "catalog/astrometry.h"
#include "catalog/catalog.h"
#include "catalog/identification/identification_types.h"
#include "firmware/image/centroid.h"
#include "firmware/sim/sky_scene.h"
#include "firmware/sim/sky_scene_provider.h"
#include "hal/camera/sim/sky_render.h"

namespace zenith::firmware::lis_test {

inline constexpr double kDeg = std::numbers::pi / 180.0;
inline constexpr double kArcsec = kDeg / 3600.0;

// ICRS unit vectors of the galactic poles (Hipparcos, ESA 1997 vol. 1 sec. 1.5.3: the north
// pole at RA 192.85948 deg, Dec +27.12825 deg).
inline Eigen::Vector3d north_galactic_pole_icrs() {
  const double ra = 192.85948 * kDeg, dec = 27.12825 * kDeg;
  return {std::cos(dec) * std::cos(ra), std::cos(dec) * std::sin(ra), std::sin(dec)};
}

// Galactic latitude of an ICRS unit vector, degrees.
inline double galactic_latitude_deg(const Eigen::Vector3d& dir_icrs) {
  return std::asin(std::clamp(dir_icrs.dot(north_galactic_pole_icrs()), -1.0, 1.0)) / kDeg;
}

inline Eigen::Vector3d unit_from_radec(const catalog::RaDec& p) {
  return {std::cos(p.dec_rad) * std::cos(p.ra_rad), std::cos(p.dec_rad) * std::sin(p.ra_rad),
          std::sin(p.dec_rad)};
}

enum class Pointing { kUniform, kNorthGalacticPole, kSouthGalacticPole };

// What varies from frame to frame, each uniform in [-max, max] unless said otherwise.
struct FrameOptions {
  double mounting_rotation_max_deg = 2.0;   // truth camera about its boresight
  double mounting_tilt_max_deg = 1.5;       // about x_cam and about y_cam
  double base_tilt_max_deg = 5.0;           // ship pitch and roll (heading uniform in 0..360)
  double focal_error_max = 0.01;            // true / nominal focal length - 1 (both axes)
  double focal_axis_difference_max = 1e-3;  // and between the axes
  double principal_point_max_px = 3.0;      // per axis
  double corner_distortion_max_px = 0.5;    // radial (k1) at the frame corner, 0..max
  double ship_trail_max_px = 3.0;  // trail added by the ship's motion, 0..max, any direction
  std::uint32_t hot_pixels = 30;
  double background_e = 200.0;
  double background_gradient_max_e_per_px = 0.1;  // per axis
  double read_noise_e = 8.0;
  double exposure_s = 1.0;
  // Pole frames: the zenith within this of the pole, and the ship level to base_tilt_pole_deg,
  // so that the boresight stays at |b| > 80 deg with the mounting error.
  double pole_cap_deg = 6.0;
  double base_tilt_pole_max_deg = 1.0;
  double zero_point_e_per_s = kDefaultZeroPointEPerS;
};

struct FrameTruth {
  Pointing pointing = Pointing::kUniform;
  SkyFrameSpec spec;  // time, site, base attitude, truth camera
  Eigen::Matrix3d r_cam_from_icrs = Eigen::Matrix3d::Identity();  // see the header comment
  double galactic_latitude_deg = 0.0;                             // of the boresight
  double focal_scale = 1.0;  // mean true / nominal focal length
  Eigen::Vector2d ship_trail_px = Eigen::Vector2d::Zero();
  std::vector<SkyStarImage> stars;  // every catalog star rendered, brightest first

  Eigen::Vector3d boresight_icrs() const { return r_cam_from_icrs.row(2).transpose(); }
};

struct Frame {
  std::vector<std::byte> pixels;
  hal::FrameView view;  // into pixels
  FrameTruth truth;
};

// The nominal camera of identification, per frames.md and calib::Optics.
inline catalog::IdentificationCamera nominal_camera() {
  const calib::Optics optics;
  catalog::IdentificationCamera camera;
  camera.focal_x_px = optics.focal_length_x_px();
  camera.focal_y_px = optics.focal_length_y_px();
  camera.width_px = static_cast<int>(optics.width_px);
  camera.height_px = static_cast<int>(optics.height_px);
  return camera;
}

class SkyGenerator {
 public:
  explicit SkyGenerator(const catalog::CatalogView& catalog, const FrameOptions& options = {})
      : catalog_(catalog), options_(options), cone_(catalog::kMaxCandidates) {}

  const FrameOptions& options() const { return options_; }

  // Renders frame `index` of the sequence `seed`. False (and a message in `error`) when the
  // simulator rejects the frame, which a caller treats as a harness bug.
  bool make(std::uint64_t seed, std::uint64_t index, Pointing pointing, Frame& out,
            const char** error = nullptr) {
    std::seed_seq seq{seed, index, static_cast<std::uint64_t>(pointing)};
    std::mt19937_64 rng(seq);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const auto sym = [&](double max) { return max * (2.0 * u(rng) - 1.0); };
    const FrameOptions& o = options_;
    FrameTruth& t = out.truth;
    t = FrameTruth{};
    t.pointing = pointing;

    // 2024..2025: inside ERFA's leap-second table, proper motions a quarter century on.
    const std::int64_t start_2024_ns = 1'704'067'200'000'000'000;
    const auto utc_ns =
        start_2024_ns + static_cast<std::int64_t>(u(rng) * 2.0 * 365.25 * 86400.0) * 1'000'000'000;
    catalog::ObservingConditions& c = t.spec.conditions;
    c.utc = catalog::utc_from_unix_ns(utc_ns);
    c.weather.pressure_hpa = 1013.0;
    c.weather.temperature_c = 15.0;
    c.weather.relative_humidity = 0.5;
    double tilt_max_deg = o.base_tilt_max_deg;
    if (pointing == Pointing::kUniform) {
      c.site.latitude_rad = std::asin(2.0 * u(rng) - 1.0);
      c.site.east_longitude_rad = std::numbers::pi * (2.0 * u(rng) - 1.0);
    } else {
      const Eigen::Vector3d pole = pointing == Pointing::kNorthGalacticPole
                                       ? north_galactic_pole_icrs()
                                       : Eigen::Vector3d(-north_galactic_pole_icrs());
      if (!zenith_at(cap_point(pole, o.pole_cap_deg * kDeg, rng), c)) {
        return fail(error, "no site puts the zenith at the pole target");
      }
      tilt_max_deg = o.base_tilt_pole_max_deg;
    }
    const calib::BaseAttitude base{2.0 * std::numbers::pi * u(rng), sym(tilt_max_deg) * kDeg,
                                   sym(tilt_max_deg) * kDeg};
    t.spec.r_base_from_ned = calib::r_base_from_ned(base);

    TruthCamera& cam = t.spec.camera;
    cam.r_cam_from_base = TruthCamera::mounting(sym(o.mounting_rotation_max_deg) * kDeg,
                                                sym(o.mounting_tilt_max_deg) * kDeg,
                                                sym(o.mounting_tilt_max_deg) * kDeg);
    const double focal = 1.0 + sym(o.focal_error_max);
    const double axis = 0.5 * sym(o.focal_axis_difference_max);
    cam.focal_length_x_px *= focal * (1.0 + axis);
    cam.focal_length_y_px *= focal * (1.0 - axis);
    t.focal_scale = focal;
    cam.principal_point_px = {sym(o.principal_point_max_px), sym(o.principal_point_max_px)};
    const double corner_n = 0.5 * std::hypot(cam.width_px, cam.height_px) / cam.focal_length_x_px;
    cam.k1 = u(rng) * o.corner_distortion_max_px /
             (cam.focal_length_x_px * corner_n * corner_n * corner_n);
    t.spec.mag_limit = catalog_.info().mag_limit + 0.01;  // every star the solver may match

    const auto imaged = image_sky(catalog_, t.spec, cone_, stars_);
    if (!imaged.ok()) return fail(error, to_string(imaged.error()));
    t.stars.assign(stars_.begin(), stars_.begin() + static_cast<std::ptrdiff_t>(*imaged));
    if (!truth_attitude(t)) return fail(error, "truth attitude: astrometry failed");

    const double trail_angle = 2.0 * std::numbers::pi * u(rng);
    t.ship_trail_px = u(rng) * o.ship_trail_max_px *
                      Eigen::Vector2d(std::cos(trail_angle), std::sin(trail_angle));
    hal::sim::RenderParams& p = render_;
    p = hal::sim::RenderParams{};
    p.exposure_s = o.exposure_s;
    p.background_e = o.background_e;
    p.background_gradient_col_e_per_px = sym(o.background_gradient_max_e_per_px);
    p.background_gradient_row_e_per_px = sym(o.background_gradient_max_e_per_px);
    p.read_noise_e = o.read_noise_e;
    p.hot_pixel_count = o.hot_pixels;
    p.hot_pixel_seed = rng();
    p.noise_seed = rng();
    scene_.clear();
    for (const SkyStarImage& s : t.stars) {
      hal::sim::SceneStar star;
      star.col_px = s.pixel_px.x();
      star.row_px = s.pixel_px.y();
      star.col_rate_px_per_s = s.velocity_px_per_s.x() + t.ship_trail_px.x() / o.exposure_s;
      star.row_rate_px_per_s = s.velocity_px_per_s.y() + t.ship_trail_px.y() / o.exposure_s;
      star.flux_e = o.zero_point_e_per_s * std::pow(10.0, -0.4 * s.vmag) * o.exposure_s;
      if (!scene_.add(star)) return fail(error, "scene full");
    }
    workspace_.resize(hal::sim::render_workspace_floats(p));
    const std::size_t stride = p.width_px * hal::sim::render_bytes_per_pixel(p);
    out.pixels.resize(stride * p.height_px);
    if (hal::sim::render_sky(p, scene_, workspace_, out.pixels, stride) != hal::HalError::kNone) {
      return fail(error, "render_sky rejected the scene");
    }
    hal::FrameView& v = out.view;
    v = hal::FrameView{};
    v.width_px = p.width_px;
    v.height_px = p.height_px;
    v.format = hal::sim::render_format(p);
    v.significant_bits = p.bit_depth;
    v.stride_bytes = stride;
    v.data = out.pixels;
    v.sequence = index;
    v.has_utc = true;
    v.utc_mid_unix_ns = utc_ns;
    v.exposure_us = static_cast<std::uint32_t>(o.exposure_s * 1e6);
    return true;
  }

 private:
  static bool fail(const char** error, const char* message) {
    if (error != nullptr) *error = message;
    return false;
  }

  // A point uniform on the cap of `radius_rad` around `centre`.
  static Eigen::Vector3d cap_point(const Eigen::Vector3d& centre, double radius_rad,
                                   std::mt19937_64& rng) {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const double cos_t = 1.0 - u(rng) * (1.0 - std::cos(radius_rad));
    const double phi = 2.0 * std::numbers::pi * u(rng);
    const Eigen::Vector3d e1 = centre.unitOrthogonal();
    const Eigen::Vector3d e2 = centre.cross(e1);
    const double sin_t = std::sqrt(1.0 - cos_t * cos_t);
    return (cos_t * centre + sin_t * (std::cos(phi) * e1 + std::sin(phi) * e2)).normalized();
  }

  // Moves the site of `c` so that its zenith is `target_icrs` (to well under an arcsecond).
  static bool zenith_at(const Eigen::Vector3d& target_icrs, catalog::ObservingConditions& c) {
    const double ra = std::atan2(target_icrs.y(), target_icrs.x());
    const double dec = std::asin(target_icrs.z());
    c.site.latitude_rad = dec;
    c.site.east_longitude_rad = 0.0;
    for (int iteration = 0; iteration < 6; ++iteration) {
      catalog::ObservedPlaceContext places;
      if (!places.init(c).ok()) return false;
      const auto zenith = places.icrs_from_ned(Eigen::Vector3d(0.0, 0.0, -1.0));
      if (!zenith.ok()) return false;
      c.site.latitude_rad = std::clamp(c.site.latitude_rad + (dec - zenith->dec_rad),
                                       -0.5 * std::numbers::pi, 0.5 * std::numbers::pi);
      c.site.east_longitude_rad =
          std::remainder(c.site.east_longitude_rad + (ra - zenith->ra_rad), 2.0 * std::numbers::pi);
    }
    return true;
  }

  // The base direction the truth camera images at centred pixel `px` (fixed-point inversion
  // of the distortion: it moves a star by well under a pixel).
  static Eigen::Vector3d base_from_centred(const TruthCamera& cam, const Eigen::Vector2d& px) {
    Eigen::Vector2d n((px.x() - cam.principal_point_px.x()) / cam.focal_length_x_px,
                      (px.y() - cam.principal_point_px.y()) / cam.focal_length_y_px);
    for (int iteration = 0; iteration < 20; ++iteration) {
      const Eigen::Vector3d dir_base =
          cam.r_cam_from_base.transpose() * Eigen::Vector3d(n.x(), n.y(), 1.0).normalized();
      const auto at = cam.centred_from_base(dir_base);
      if (!at.ok()) break;
      n.x() -= (at->x() - px.x()) / cam.focal_length_x_px;
      n.y() -= (at->y() - px.y()) / cam.focal_length_y_px;
    }
    return cam.r_cam_from_base.transpose() * Eigen::Vector3d(n.x(), n.y(), 1.0).normalized();
  }

  static bool truth_attitude(FrameTruth& t) {
    catalog::ObservedPlaceContext places;
    if (!places.init(t.spec.conditions).ok()) return false;
    const auto icrs_at = [&](const Eigen::Vector2d& px, Eigen::Vector3d& out) {
      const Eigen::Vector3d dir_ned =
          t.spec.r_base_from_ned.transpose() * base_from_centred(t.spec.camera, px);
      const auto radec = places.icrs_from_ned(dir_ned);
      if (!radec.ok()) return false;
      out = unit_from_radec(*radec);
      return true;
    };
    Eigen::Vector3d z, toward_x;
    if (!icrs_at({0.0, 0.0}, z) || !icrs_at({100.0, 0.0}, toward_x)) return false;
    const Eigen::Vector3d x = (toward_x - toward_x.dot(z) * z).normalized();
    t.r_cam_from_icrs.row(0) = x.transpose();
    t.r_cam_from_icrs.row(1) = z.cross(x).transpose();
    t.r_cam_from_icrs.row(2) = z.transpose();
    t.galactic_latitude_deg = galactic_latitude_deg(z);
    return true;
  }

  const catalog::CatalogView& catalog_;
  FrameOptions options_;
  std::vector<catalog::CatalogStar> cone_;
  std::array<SkyStarImage, kMaxSkyStars> stars_{};
  hal::sim::Scene scene_;
  hal::sim::RenderParams render_;
  std::vector<float> workspace_;
};

// Detections of a centroided frame as the pipeline passes them to identification (saturated,
// border and elongated stars left out), with the index of the centroid each came from.
inline void detections_of(const CentroidResult& centroids, std::vector<catalog::Detection>& out,
                          std::vector<std::size_t>& centroid_index) {
  out.clear();
  centroid_index.clear();
  for (std::size_t i = 0; i < centroids.stars.size(); ++i) {
    const Centroid& c = centroids.stars[i];
    if (c.flags & (kFlagSaturated | kFlagBorder | kFlagElongated)) continue;
    out.push_back({c.x_px, c.y_px, c.flux_adu});
    centroid_index.push_back(i);
  }
}

// Stars closer than this in the image blend: a detection may be any of them.
inline constexpr double kBlendPx = 3.0;

// Whether matching detection `d` (centred px) to catalog star `catalog_id` is right: the star
// was rendered within kBlendPx of the detection.
inline bool match_is_correct(const FrameTruth& truth, const catalog::Detection& d,
                             std::uint32_t catalog_id) {
  for (const SkyStarImage& s : truth.stars) {
    if (s.catalog_id != catalog_id) continue;
    return (s.centred_px - Eigen::Vector2d(d.x_px, d.y_px)).norm() < kBlendPx;
  }
  return false;
}

// How many detections are of a catalog star (within kBlendPx of a rendered one).
inline std::size_t real_detections(const FrameTruth& truth,
                                   std::span<const catalog::Detection> detections) {
  std::size_t n = 0;
  for (const catalog::Detection& d : detections) {
    for (const SkyStarImage& s : truth.stars) {
      if ((s.centred_px - Eigen::Vector2d(d.x_px, d.y_px)).norm() < kBlendPx) {
        ++n;
        break;
      }
    }
  }
  return n;
}

// Angle of the rotation between two attitudes, and its parts: boresight (z) and roll about it.
inline double rotation_angle_rad(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a * b.transpose()).angle();
}
inline double boresight_error_rad(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return std::acos(std::clamp(a.row(2).dot(b.row(2)), -1.0, 1.0));
}

}  // namespace zenith::firmware::lis_test
