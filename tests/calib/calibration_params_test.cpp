#include "calib/calibration_params.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <random>
#include <vector>

#include "calib/calibration.h"
#include "calib/crc32c.h"
#include "calib/projection.h"
#include "tests/calib/synthetic_sky.h"
#include "tests/calib/version_one_record.h"

namespace zenith::calib {
namespace {

static_assert(kCalibrationRecordSize <= 512, "the flash store's slots hold 512 bytes");

CalibrationParams example_params() {
  CalibrationParams p;
  p.model.model = CalibrationModel::kFourteenParameter;
  p.model.a = 1.5e-3, p.model.b = -0.0523, p.model.c = 231.25, p.model.d = 0.0521;
  p.model.e = 2.5e-3, p.model.f = -118.5;
  p.model.k14 = 1e-7, p.model.k15 = -2e-7, p.model.k16 = 3e-7, p.model.k17 = -4e-9;
  p.model.k24 = 5e-7, p.model.k25 = -6e-7, p.model.k26 = 7e-7, p.model.k27 = -8e-9;
  p.stars_used = 80;
  p.rms_px = 0.061;
  p.max_corner_sigma_px = 0.043;
  p.invalid_reasons = static_cast<std::uint32_t>(InvalidReason::kCornerUncertain);
  p.solved_unix_s = 1323863619;
  p.axis_rms = AxisResidualRms{0.93, 0.74, 0.071, 0.058};
  return p;
}

std::uint16_t version_of(std::span<const std::byte> record) {
  return static_cast<std::uint16_t>(std::uint16_t(record[4]) | std::uint16_t(record[5]) << 8);
}

TEST(CalibrationParams, RoundTripsThroughTheRecord) {
  const CalibrationParams params = example_params();
  std::array<std::byte, kCalibrationRecordSize> record{};
  params.serialise(record);
  const auto parsed = CalibrationParams::parse(record);
  ASSERT_TRUE(parsed.ok()) << to_string(parsed.error());
  EXPECT_EQ(*parsed, params);
  ASSERT_TRUE(parsed->axis_rms.has_value());
  EXPECT_EQ(parsed->axis_rms->ra_arcsec, 0.93);
  EXPECT_EQ(parsed->axis_rms->y_px, 0.058);
  // The layout is little-endian with the magic "ZCAL" first.
  EXPECT_EQ(std::memcmp(record.data(), "ZCAL", 4), 0);
  EXPECT_EQ(version_of(record), 2);
}

TEST(CalibrationParams, ReadsAVersionOneRecordWithoutPerAxisRms) {
  // Bytes the version-1 firmware wrote (a real factory calibration, 14 parameters).
  const std::vector<std::byte> v1 = testing::version_one_record();
  ASSERT_EQ(v1.size(), kCalibrationRecordSize);
  ASSERT_EQ(version_of(v1), 1);
  const auto parsed = CalibrationParams::parse(v1);
  ASSERT_TRUE(parsed.ok()) << to_string(parsed.error());
  EXPECT_FALSE(parsed->axis_rms.has_value()) << "a version-1 record has no per-axis RMS";
  EXPECT_EQ(parsed->model.model, CalibrationModel::kFourteenParameter);
  EXPECT_EQ(parsed->stars_used, 242u);
  EXPECT_GT(parsed->rms_px, 0.0);
  EXPECT_LT(parsed->rms_px, 0.3);  // the verdict's limit: it was a valid calibration
  EXPECT_EQ(parsed->invalid_reasons, 0u);
  // Written again it is the same version-1 record, byte for byte: nothing is made up.
  std::array<std::byte, kCalibrationRecordSize> again{};
  parsed->serialise(again);
  EXPECT_TRUE(std::equal(again.begin(), again.end(), v1.begin()));
}

TEST(CalibrationParams, WritesVersionOneWhenThePerAxisRmsIsNotKnown) {
  CalibrationParams params = example_params();
  params.axis_rms.reset();
  std::array<std::byte, kCalibrationRecordSize> record{};
  params.serialise(record);
  EXPECT_EQ(version_of(record), 1);
  for (std::size_t i = 184; i < kCalibrationRecordSize - 4; ++i) {
    EXPECT_EQ(record[i], std::byte{0}) << i;
  }
  const auto parsed = CalibrationParams::parse(record);
  ASSERT_TRUE(parsed.ok());
  EXPECT_EQ(*parsed, params);
  EXPECT_FALSE(parsed->axis_rms.has_value());
}

TEST(CalibrationParams, RejectsDamagedRecords) {
  std::array<std::byte, kCalibrationRecordSize> record{};
  example_params().serialise(record);

  EXPECT_EQ(CalibrationParams::parse(std::span(record).first(100)).error(),
            CalibError::kBadRecordSize);
  // Every single-bit flip is caught (by the magic or the CRC).
  for (std::size_t byte = 0; byte < record.size(); byte += 7) {
    auto flipped = record;
    flipped[byte] ^= std::byte{0x10};
    const auto parsed = CalibrationParams::parse(flipped);
    ASSERT_FALSE(parsed.ok()) << byte;
    EXPECT_TRUE(parsed.error() == CalibError::kBadRecordChecksum ||
                parsed.error() == CalibError::kBadRecordMagic)
        << byte;
  }
  std::array<std::byte, kCalibrationRecordSize> erased{};
  erased.fill(std::byte{0xFF});  // an erased flash slot
  EXPECT_EQ(CalibrationParams::parse(erased).error(), CalibError::kBadRecordMagic);
}

// Rewrites the CRC after a deliberate change, to reach the checks behind it.
void reseal(std::array<std::byte, kCalibrationRecordSize>& record) {
  const std::uint32_t crc = crc32c(std::span<const std::byte>(record).first(record.size() - 4));
  for (int i = 0; i < 4; ++i) record[record.size() - 4 + i] = std::byte((crc >> (8 * i)) & 0xFF);
}

TEST(CalibrationParams, RejectsOtherVersionsAndBadContent) {
  std::array<std::byte, kCalibrationRecordSize> record{};
  example_params().serialise(record);
  for (const std::byte v : {std::byte{0}, std::byte{3}}) {
    auto version = record;
    version[4] = v;
    reseal(version);
    EXPECT_EQ(CalibrationParams::parse(version).error(), CalibError::kBadRecordVersion);
  }
  auto model = record;
  model[6] = std::byte{7};
  reseal(model);
  EXPECT_EQ(CalibrationParams::parse(model).error(), CalibError::kBadRecordContent);

  CalibrationParams nan = example_params();
  nan.model.k25 = std::numeric_limits<double>::quiet_NaN();
  nan.serialise(record);
  EXPECT_EQ(CalibrationParams::parse(record).error(), CalibError::kBadRecordContent);
  CalibrationParams no_optics = example_params();
  no_optics.optics.focal_length_mm = 0.0;
  no_optics.serialise(record);
  EXPECT_EQ(CalibrationParams::parse(record).error(), CalibError::kBadRecordContent);
}

TEST(CalibrationParams, AppliesTheSolutionToCentroids) {
  // A solved calibration, stored and read back, maps a later centroid to the star's direction
  // in base (to the fit's accuracy) and back to the centroid.
  std::mt19937_64 rng(31);
  // No turn about the boresight: the 14-parameter model then represents the camera to 1e-4 px
  // (see calibration_test.cpp), and the check below can be tight.
  testing::TruthCamera camera = testing::random_truth_camera(rng);
  camera.boresight_rotation_rad = 0.0;
  const auto stars = testing::make_stars(camera, 200, 0, Eigen::Matrix3d::Identity(), 0.0, rng);
  auto workspace = std::make_unique<CalibrationWorkspace>();
  auto solution = std::make_unique<CalibrationSolution>();
  const std::vector<FrameObservation> frames(1);
  SolveOptions options;
  ASSERT_TRUE(solve_calibration(stars, frames, options, *workspace, *solution).ok());
  std::array<std::byte, kCalibrationRecordSize> record{};
  CalibrationParams::from_solution(*solution, options.optics, 1323863619).serialise(record);
  const auto params = CalibrationParams::parse(record);
  ASSERT_TRUE(params.ok());
  EXPECT_EQ(params->stars_used, 200u);
  EXPECT_EQ(params->model, solution->params);
  // The per-axis RMS is the solution's own (what CAL,DONE sends), not one derived from rms_px.
  ASSERT_TRUE(params->axis_rms.has_value());
  const QualityReport& q = solution->quality;
  EXPECT_EQ(*params->axis_rms,
            (AxisResidualRms{q.d_alpha_arcsec.rms, q.d_delta_arcsec.rms, q.x_px.rms, q.y_px.rms}));
  EXPECT_GT(params->axis_rms->x_px, 0.0);

  for (const Eigen::Vector2d& m : {Eigen::Vector2d(0.0, 0.0), Eigen::Vector2d(-300.0, 250.0),
                                   Eigen::Vector2d(383.5, -287.5)}) {
    const Eigen::Vector3d dir_base = params->base_from_measured(m);
    EXPECT_NEAR(dir_base.norm(), 1.0, 1e-15);
    // 1e-4 px of the fit's representation bias is 1e-3 arcsec (the chord of two unit vectors,
    // not acos of their dot product, which is 0.003" coarse near 1).
    EXPECT_LT((dir_base - camera.base_from_measured(m)).norm() * 206264.8, 2e-3);
    EXPECT_TRUE(
        (params->reference_from_measured(m) - *reference_from_base(dir_base, params->optics))
            .norm() < 1e-9);
    const auto back = params->measured_from_base(dir_base);
    ASSERT_TRUE(back.ok());
    EXPECT_NEAR((*back - m).norm(), 0.0, 1e-8);
  }
  EXPECT_EQ(params->measured_from_base({0.0, 0.0, 1.0}).error(), CalibError::kBelowHorizon);
}

}  // namespace
}  // namespace zenith::calib
