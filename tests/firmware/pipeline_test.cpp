// End to end at library level: simulated zenith frames (catalog -> truth camera -> renderer)
// -> FramePipeline (centroids, identification, observed places) -> calibration -> attitude of a
// tilted base with the calibration applied, compared with the simulator's truth.
#include "firmware/pipeline/frame_pipeline.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <memory>
#include <numbers>
#include <vector>

#include "calib/calibration.h"
#include "calib/projection.h"
#include "firmware/sim/sky_scene_provider.h"
#include "hal/camera/sim/sim_camera.h"
#include "hal/frame_file/frame_file.h"

namespace zenith::firmware {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kArcsec = kDeg / 3600.0;

std::vector<std::byte> read_catalog() {
  std::ifstream in(ZENITH_CATALOG_FILE, std::ios::binary);
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<std::byte> out(bytes.size());
  std::memcpy(out.data(), bytes.data(), bytes.size());
  return out;
}

// The seed's site (121d23'40" E, 38d31'20" N) and a truth camera with the errors a real
// installation has: mounting rotated 3 deg about the boresight and tilted, focal lengths off
// by a few per mille per axis, principal point off, about 0.3 px of radial distortion at the
// corners and some tangential distortion.
SkyFrameSpec seed_spec() {
  SkyFrameSpec spec;
  spec.conditions.site.latitude_rad = (38.0 + 31.0 / 60 + 20.0 / 3600) * kDeg;
  spec.conditions.site.east_longitude_rad = (121.0 + 23.0 / 60 + 40.0 / 3600) * kDeg;
  spec.conditions.site.height_m = 50.0;
  spec.conditions.weather.pressure_hpa = 1013.0;
  spec.conditions.weather.temperature_c = 5.0;
  spec.conditions.weather.relative_humidity = 0.5;
  TruthCamera& cam = spec.camera;
  cam.r_cam_from_base = TruthCamera::mounting(3.0 * kDeg, 0.3 * kDeg, -0.2 * kDeg);
  cam.focal_length_x_px *= 1.004;
  cam.focal_length_y_px *= 0.997;
  cam.principal_point_px = Eigen::Vector2d(2.5, -1.8);
  cam.k1 = 1.0;  // r_n = 0.025 at the corner: 19000 * 1.0 * 0.025^3 = 0.3 px
  cam.p1 = 2e-4;
  cam.p2 = -1e-4;
  return spec;
}

hal::sim::RenderParams render_params(std::uint64_t seed) {
  hal::sim::RenderParams p;
  p.exposure_s = 1.0;
  p.psf_sigma_px = 1.0;
  p.background_e = 200.0;
  p.background_gradient_col_e_per_px = 0.05;
  p.read_noise_e = 8.0;
  p.bit_depth = 16;
  p.hot_pixel_count = 20;
  p.noise_seed = seed;
  return p;
}

class PipelineTest : public ::testing::Test {
 public:
  struct FrameRecord {
    FrameStars stars;
    std::vector<SkyStarImage> truth;
  };

 protected:
  void SetUp() override {
    image_ = read_catalog();
    auto opened = catalog::CatalogView::open(image_);
    ASSERT_TRUE(opened.ok()) << catalog::to_string(opened.error());
    catalog_ = *opened;
    ASSERT_EQ(hal::parse_iso_utc("2011-12-14T11:53:39.343Z", start_unix_ns_), hal::HalError::kNone);
  }

  // Runs `frames` simulated frames `interval_s` apart through the pipeline.
  // `processing_weather` (default: the simulated one) is what the pipeline is told.
  std::vector<FrameRecord> run(const SkyFrameSpec& spec, int frames, double interval_s,
                               std::uint64_t seed, std::int64_t offset_s = 0,
                               const catalog::Weather* processing_weather = nullptr) {
    auto provider = std::make_unique<SkySceneProvider>(catalog_, spec);
    hal::sim::SimCameraConfig config;
    config.render = render_params(seed);
    config.start_utc_unix_ns = start_unix_ns_ + offset_s * 1'000'000'000;
    config.frame_interval_ns = static_cast<std::int64_t>(interval_s * 1e9);
    config.frame_count = static_cast<std::uint64_t>(frames);
    hal::sim::SimCamera camera(config, *provider);
    EXPECT_EQ(camera.start(), hal::HalError::kNone);
    auto pipeline = std::make_unique<FramePipeline>(catalog_, PipelineConfig{});
    std::vector<FrameRecord> records;
    for (int i = 0; i < frames; ++i) {
      hal::FrameView frame;
      EXPECT_EQ(camera.next_frame(frame, 0), hal::HalError::kNone);
      FrameContext context;
      context.conditions = spec.conditions;
      context.conditions.utc = catalog::utc_from_unix_ns(frame.utc_mid_unix_ns);
      if (processing_weather != nullptr) context.conditions.weather = *processing_weather;
      context.r_base_from_ned = spec.r_base_from_ned;
      FrameRecord record;
      const auto processed = pipeline->process(frame, context, record.stars);
      EXPECT_TRUE(processed.ok()) << "frame " << i << ": "
                                  << (processed.ok() ? "" : to_string(processed.error()));
      const auto truth = provider->last_stars();
      record.truth.assign(truth.begin(), truth.end());
      records.push_back(std::move(record));
    }
    return records;
  }

  std::vector<std::byte> image_;
  catalog::CatalogView catalog_;
  std::int64_t start_unix_ns_ = 0;
};

// Every matched star is the catalog star the simulator put there: its truth position is within
// 2 px of the centroid (faint or blended stars scatter by some tenths of a pixel; a wrong
// identification would be off by the distance to another star, tens of pixels at V <= 10.5).
void expect_correct_identification(const std::vector<SkyStarImage>& truth,
                                   const FrameStars& stars) {
  ASSERT_GE(stars.stars.size(), 10u);
  for (const MatchedStar& m : stars.stars) {
    bool found = false;
    for (const SkyStarImage& t : truth) {
      if (t.catalog_id == m.catalog_id) {
        EXPECT_LT((t.centred_px - m.measured_px).norm(), 2.0) << "star " << m.catalog_id;
        found = true;
      }
    }
    EXPECT_TRUE(found) << "matched star " << m.catalog_id << " is not in the frame";
  }
}

// RMS over a grid covering the frame of calibrated-minus-true reference coordinates.
double mapping_error_rms_px(const calib::ModelParams& params, const TruthCamera& camera,
                            const calib::Optics& optics) {
  double sum2 = 0.0;
  int n = 0;
  for (int gx = -5; gx <= 5; ++gx) {
    for (int gy = -4; gy <= 4; ++gy) {
      const Eigen::Vector2d ref(gx * 37.0, gy * 34.0);  // +-185 x +-136 px of the nominal
      const Eigen::Vector3d dir_base = calib::base_from_reference(ref, optics);
      const auto measured = camera.centred_from_base(dir_base);
      if (!measured.ok()) continue;
      const Eigen::Vector2d err = calib::reference_from_measured(params, *measured) - ref;
      sum2 += err.squaredNorm();
      ++n;
    }
  }
  return std::sqrt(sum2 / n);
}

struct Observations {
  std::vector<calib::StarObservation> stars;
  std::vector<calib::FrameObservation> frames;
};

Observations observations_of(const SkyFrameSpec& spec,
                             const std::vector<PipelineTest::FrameRecord>& frames) {
  Observations obs;
  for (std::size_t f = 0; f < frames.size(); ++f) {
    expect_correct_identification(frames[f].truth, frames[f].stars);
    calib::FrameObservation fo;
    fo.r_base_from_ned = spec.r_base_from_ned;
    fo.r_eq_from_ned = frames[f].stars.r_eq_from_ned;
    obs.frames.push_back(fo);
    for (const MatchedStar& m : frames[f].stars.stars) {
      calib::StarObservation s;
      s.frame_index = static_cast<std::uint32_t>(f);
      s.star_id = m.catalog_id;
      s.measured_px = m.measured_px;
      s.dir_ned = m.dir_ned;
      obs.stars.push_back(s);
    }
  }
  return obs;
}

TEST_F(PipelineTest, CalibratesFromFourZenithFramesAndGivesTheTiltedBaseAttitude) {
  const SkyFrameSpec spec = seed_spec();
  const auto frames = run(spec, 4, 300.0, 11);
  const Observations obs = observations_of(spec, frames);
  const auto& stars = obs.stars;
  const auto& frame_obs = obs.frames;
  auto workspace = std::make_unique<calib::CalibrationWorkspace>();
  auto solution = std::make_unique<calib::CalibrationSolution>();
  calib::SolveOptions options;

  // One frame alone (the seed's method) against the four together.
  std::vector<calib::StarObservation> first_frame;
  for (const auto& s : stars) {
    if (s.frame_index == 0) first_frame.push_back(s);
  }
  ASSERT_TRUE(calib::solve_calibration(first_frame, std::span(frame_obs).first(1), options,
                                       *workspace, *solution)
                  .ok());
  const double one_frame_rms = mapping_error_rms_px(solution->params, spec.camera, options.optics);

  const auto solved = calib::solve_calibration(stars, frame_obs, options, *workspace, *solution);
  ASSERT_TRUE(solved.ok()) << calib::to_string(solved.error());
  EXPECT_TRUE(solution->quality.valid()) << solution->quality.invalid_reasons;
  const double mapping_rms = mapping_error_rms_px(solution->params, spec.camera, options.optics);
  // Centroid noise of these stars is a few hundredths of a pixel; with ~100 stars the mapping
  // is good to a few hundredths over the whole frame.
  EXPECT_LT(mapping_rms, 0.1) << "stars used " << solution->quality.stars_used;
  std::printf("mapping error over the frame: 1 frame %.4f px (%zu stars), 4 frames %.4f px (%zu)\n",
              one_frame_rms, first_frame.size(), mapping_rms, stars.size());
  EXPECT_GT(one_frame_rms / mapping_rms, 2.0);
  const calib::CalibrationParams params =
      calib::CalibrationParams::from_solution(*solution, options.optics);

  // Later frames from a tilted base, attitude with the calibration applied.
  SkyFrameSpec tilted = spec;
  const calib::BaseAttitude truth{37.0 * kDeg, 2.0 * kDeg, -1.5 * kDeg};
  tilted.r_base_from_ned = calib::r_base_from_ned(truth);
  const auto later = run(tilted, 3, 1.0, 23, 1800);
  auto pipeline = std::make_unique<FramePipeline>(catalog_, PipelineConfig{});
  for (const auto& record : later) {
    expect_correct_identification(record.truth, record.stars);
    const auto att = pipeline->attitude(record.stars, params);
    ASSERT_TRUE(att.ok());
    const double dh =
        std::remainder(att->attitude.heading_rad - truth.heading_rad, 2 * std::numbers::pi);
    const double dp = att->attitude.pitch_rad - truth.pitch_rad;
    const double dr = att->attitude.roll_rad - truth.roll_rad;
    // Tolerances: 3 sigma of the 1" (pitch, roll) and 15" (heading) 1-sigma targets.
    EXPECT_LT(std::abs(dp), 3.0 * kArcsec) << dp / kArcsec;
    EXPECT_LT(std::abs(dr), 3.0 * kArcsec) << dr / kArcsec;
    EXPECT_LT(std::abs(dh), 45.0 * kArcsec) << dh / kArcsec;
    std::printf("attitude error: heading %.2f\" pitch %.3f\" roll %.3f\" (sigma %.2f %.3f %.3f)\n",
                dh / kArcsec, dp / kArcsec, dr / kArcsec, att->sigma_hpr_rad(0) / kArcsec,
                att->sigma_hpr_rad(1) / kArcsec, att->sigma_hpr_rad(2) / kArcsec);
    // Within the protection levels (small tilt: the tilt error is hypot(pitch, roll) errors).
    const ProtectionLevels& pl = pipeline->last_protection();
    EXPECT_LT(std::abs(dh), pl.heading_rad);
    EXPECT_LT(std::hypot(dp, dr), pl.tilt_rad);
    std::printf("protection levels: heading %.1f\" tilt %.2f\"\n", pl.heading_rad / kArcsec,
                pl.tilt_rad / kArcsec);
  }
  // The brightest star moved 0.24 px across its radius (heading-sensitive), under the outlier
  // screen's 0.25 px floor: the separation tests refuse the frame, naming that star, or the
  // attitude stays within its protection levels.
  FrameStars faulty = later.back().stars;
  const auto brightest =
      std::max_element(faulty.stars.begin(), faulty.stars.end(),
                       [](const MatchedStar& a, const MatchedStar& b) { return a.snr < b.snr; });
  const Eigen::Vector2d radial = brightest->measured_px.normalized();
  brightest->measured_px += 0.24 * Eigen::Vector2d(-radial.y(), radial.x());
  const auto shifted = pipeline->attitude(faulty, params);
  if (!shifted.ok()) {
    ASSERT_EQ(shifted.error(), PipelineError::kFaultDetected);
    std::array<char, 240> reason{};
    pipeline->protection_reason(reason);
    EXPECT_NE(std::string(reason.data()).find("star " + std::to_string(brightest->catalog_id)),
              std::string::npos)
        << reason.data();
    std::printf("0.24 px on the brightest star: %s\n", reason.data());
    return;
  }
  const double dh =
      std::remainder(shifted->attitude.heading_rad - truth.heading_rad, 2 * std::numbers::pi);
  const double dt = std::hypot(shifted->attitude.pitch_rad - truth.pitch_rad,
                               shifted->attitude.roll_rad - truth.roll_rad);
  const ProtectionLevels& pl = pipeline->last_protection();
  std::printf(
      "0.24 px on the brightest star (SNR %.0f): not detected, heading error %.2f\" "
      "(PL %.1f\"), tilt %.3f\" (PL %.2f\")\n",
      double{brightest->snr}, dh / kArcsec, pl.heading_rad / kArcsec, dt / kArcsec,
      pl.tilt_rad / kArcsec);
  EXPECT_LT(std::abs(dh), pl.heading_rad);
  EXPECT_LT(dt, pl.tilt_rad);
}

// Another camera by configuration: a 25 mm lens on the seed's 768 x 576 sensor (70"/px, a
// 15 x 11 deg field). Its first frame is identified around a prior 0.3 deg off, the next ones
// by tracking the previous attitude, every match is the star the simulator put there, and the
// attitude (nominal mounting, no distortion) is the truth's within 3 sigma.
TEST_F(PipelineTest, IdentifiesAndTracksTheFramesOfAnotherCamera) {
  calib::Optics optics;
  optics.focal_length_mm = 25.0;
  SkyFrameSpec spec = seed_spec();
  spec.camera = TruthCamera{};
  spec.camera.focal_length_x_px = optics.focal_length_x_px();
  spec.camera.focal_length_y_px = optics.focal_length_y_px();
  spec.mag_limit = 8.5;
  auto provider = std::make_unique<SkySceneProvider>(catalog_, spec);
  hal::sim::SimCameraConfig config;
  config.render = render_params(3);
  config.start_utc_unix_ns = start_unix_ns_;
  config.frame_interval_ns = 20'000'000'000;
  config.frame_count = 3;
  hal::sim::SimCamera camera(config, *provider);
  ASSERT_EQ(camera.start(), hal::HalError::kNone);
  PipelineConfig pipeline_config;
  pipeline_config.optics = optics;
  auto pipeline = std::make_unique<FramePipeline>(catalog_, pipeline_config);
  calib::CalibrationParams nominal;
  nominal.optics = optics;
  const Eigen::Matrix3d prior =
      Eigen::AngleAxisd(0.3 * kDeg, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const IdentifiedBy expected[] = {IdentifiedBy::kPrior, IdentifiedBy::kTracking,
                                   IdentifiedBy::kTracking};
  for (const IdentifiedBy how : expected) {
    hal::FrameView frame;
    ASSERT_EQ(camera.next_frame(frame, 0), hal::HalError::kNone);
    FrameContext context;
    context.conditions = spec.conditions;
    context.conditions.utc = catalog::utc_from_unix_ns(frame.utc_mid_unix_ns);
    context.r_base_from_ned = prior;
    FrameStars stars;
    const auto processed = pipeline->process(frame, context, stars);
    ASSERT_TRUE(processed.ok()) << to_string(processed.error());
    EXPECT_EQ(stars.identified_by, how) << to_string(stars.identified_by);
    const auto truth = provider->last_stars();
    expect_correct_identification({truth.begin(), truth.end()}, stars);
    const auto attitude = pipeline->attitude(stars, nominal);
    ASSERT_TRUE(attitude.ok()) << to_string(attitude.error());
    const Eigen::AngleAxisd error(attitude->r_base_from_ned * spec.r_base_from_ned.transpose());
    const Eigen::Vector3d error_base = error.angle() * error.axis();
    const Eigen::Vector3d sigma_base = attitude->covariance_base_rad2.diagonal().cwiseSqrt();
    for (int axis = 0; axis < 3; ++axis) {
      EXPECT_LT(std::abs(error_base(axis)), 3.0 * sigma_base(axis) + 0.1 * kArcsec)
          << "axis " << axis << ": " << error_base(axis) / kArcsec << "\" off, sigma "
          << sigma_base(axis) / kArcsec << "\"";
    }
  }
}

// Refraction at the zenith is about 1" per degree of zenith distance: across the field it acts
// as a scale change of about 3e-4, 0.1 px at the frame's edge. Calibrating against observed
// places that include the given pressure and temperature recovers the truth camera; telling
// the pipeline "no refraction" for the same frames leaves that scale error in the mapping.
TEST_F(PipelineTest, CalibrationAccountsForTheGivenWeather) {
  const SkyFrameSpec spec = seed_spec();  // simulated with 1013 hPa, 5 C
  catalog::Weather no_refraction = spec.conditions.weather;
  no_refraction.pressure_hpa = 0.0;
  calib::SolveOptions options;
  auto workspace = std::make_unique<calib::CalibrationWorkspace>();
  auto solution = std::make_unique<calib::CalibrationSolution>();

  const Observations with = observations_of(spec, run(spec, 4, 300.0, 31));
  ASSERT_TRUE(
      calib::solve_calibration(with.stars, with.frames, options, *workspace, *solution).ok());
  const double with_rms = mapping_error_rms_px(solution->params, spec.camera, options.optics);
  const Observations without = observations_of(spec, run(spec, 4, 300.0, 31, 0, &no_refraction));
  ASSERT_TRUE(
      calib::solve_calibration(without.stars, without.frames, options, *workspace, *solution).ok());
  const double without_rms = mapping_error_rms_px(solution->params, spec.camera, options.optics);
  std::printf("mapping error: weather given %.4f px, refraction ignored %.4f px\n", with_rms,
              without_rms);
  EXPECT_LT(with_rms, 0.03);
  EXPECT_GT(without_rms, 2.0 * with_rms);
}

}  // namespace
}  // namespace zenith::firmware
