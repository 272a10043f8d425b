#include "calib/calibration_params.h"

#include <array>
#include <bit>
#include <cmath>

#include "calib/calibration.h"
#include "calib/crc32c.h"
#include "calib/projection.h"

namespace zenith::calib {
namespace {

// Byte offsets of the layout (all little-endian); version 1 ends with the solved time and
// leaves the rest zero up to the CRC.
constexpr std::size_t kOffsetMagic = 0;
constexpr std::size_t kOffsetVersion = 4;
constexpr std::size_t kOffsetModel = 6;
constexpr std::size_t kOffsetCoefficients = 8;  // 14 doubles in kParameterNames order
constexpr std::size_t kOffsetOptics = 120;      // focal length, pitch x, pitch y (mm)
constexpr std::size_t kOffsetSize = 144;        // width, height (u32)
constexpr std::size_t kOffsetStarsUsed = 152;
constexpr std::size_t kOffsetInvalidReasons = 156;
constexpr std::size_t kOffsetRms = 160;
constexpr std::size_t kOffsetCornerSigma = 168;
constexpr std::size_t kOffsetSolvedTime = 176;
constexpr std::size_t kOffsetAxisRms = 184;  // version 2: RA, Dec (arcsec), x, y (px)
constexpr std::size_t kOffsetCrc = kCalibrationRecordSize - 4;
static_assert(kOffsetAxisRms + 32 <= kOffsetCrc);

void put_u64(std::span<std::byte> out, std::size_t offset, std::uint64_t value) {
  for (std::size_t i = 0; i < 8; ++i) out[offset + i] = std::byte((value >> (8 * i)) & 0xFFu);
}
void put_u32(std::span<std::byte> out, std::size_t offset, std::uint32_t value) {
  for (std::size_t i = 0; i < 4; ++i) out[offset + i] = std::byte((value >> (8 * i)) & 0xFFu);
}
void put_f64(std::span<std::byte> out, std::size_t offset, double value) {
  put_u64(out, offset, std::bit_cast<std::uint64_t>(value));
}
std::uint64_t get_u64(std::span<const std::byte> in, std::size_t offset) {
  std::uint64_t value = 0;
  for (std::size_t i = 0; i < 8; ++i) value |= std::uint64_t(in[offset + i]) << (8 * i);
  return value;
}
std::uint32_t get_u32(std::span<const std::byte> in, std::size_t offset) {
  std::uint32_t value = 0;
  for (std::size_t i = 0; i < 4; ++i) value |= std::uint32_t(in[offset + i]) << (8 * i);
  return value;
}
double get_f64(std::span<const std::byte> in, std::size_t offset) {
  return std::bit_cast<double>(get_u64(in, offset));
}

std::array<double*, kCovarianceSize> coefficients_of(ModelParams& m) {
  return {&m.a, &m.b, &m.c, &m.k14, &m.k15, &m.k16, &m.k17,
          &m.d, &m.e, &m.f, &m.k24, &m.k25, &m.k26, &m.k27};
}

}  // namespace

CalibrationParams CalibrationParams::from_solution(const CalibrationSolution& solution,
                                                   const Optics& optics,
                                                   std::int64_t solved_unix_s) {
  CalibrationParams params;
  params.model = solution.params;
  params.optics = optics;
  params.stars_used = static_cast<std::uint32_t>(solution.quality.stars_used);
  params.rms_px = solution.quality.rms_px;
  params.max_corner_sigma_px = solution.quality.max_corner_sigma_px;
  params.invalid_reasons = solution.quality.invalid_reasons;
  params.solved_unix_s = solved_unix_s;
  const QualityReport& q = solution.quality;
  params.axis_rms =
      AxisResidualRms{q.d_alpha_arcsec.rms, q.d_delta_arcsec.rms, q.x_px.rms, q.y_px.rms};
  return params;
}

void CalibrationParams::serialise(std::span<std::byte, kCalibrationRecordSize> record) const {
  for (std::byte& b : record) b = std::byte{0};
  put_u32(record, kOffsetMagic, kCalibrationRecordMagic);
  // Without per-axis RMS (parameters read from a version-1 record) the bytes are version 1's,
  // so that nothing claims a measurement the record never had.
  const std::uint16_t version =
      axis_rms ? kCalibrationRecordVersion : kOldestCalibrationRecordVersion;
  record[kOffsetVersion] = std::byte(version & 0xFFu);
  record[kOffsetVersion + 1] = std::byte(version >> 8);
  record[kOffsetModel] = std::byte(static_cast<std::uint8_t>(model.model));
  ModelParams copy = model;
  const auto coefficients = coefficients_of(copy);
  for (std::size_t i = 0; i < coefficients.size(); ++i) {
    put_f64(record, kOffsetCoefficients + 8 * i, *coefficients[i]);
  }
  put_f64(record, kOffsetOptics, optics.focal_length_mm);
  put_f64(record, kOffsetOptics + 8, optics.pixel_pitch_x_mm);
  put_f64(record, kOffsetOptics + 16, optics.pixel_pitch_y_mm);
  put_u32(record, kOffsetSize, static_cast<std::uint32_t>(optics.width_px));
  put_u32(record, kOffsetSize + 4, static_cast<std::uint32_t>(optics.height_px));
  put_u32(record, kOffsetStarsUsed, stars_used);
  put_u32(record, kOffsetInvalidReasons, invalid_reasons);
  put_f64(record, kOffsetRms, rms_px);
  put_f64(record, kOffsetCornerSigma, max_corner_sigma_px);
  put_u64(record, kOffsetSolvedTime, static_cast<std::uint64_t>(solved_unix_s));
  if (axis_rms) {
    put_f64(record, kOffsetAxisRms, axis_rms->ra_arcsec);
    put_f64(record, kOffsetAxisRms + 8, axis_rms->dec_arcsec);
    put_f64(record, kOffsetAxisRms + 16, axis_rms->x_px);
    put_f64(record, kOffsetAxisRms + 24, axis_rms->y_px);
  }
  put_u32(record, kOffsetCrc, crc32c(std::span<const std::byte>(record).first(kOffsetCrc)));
}

Result<CalibrationParams, CalibError> CalibrationParams::parse(std::span<const std::byte> record) {
  if (record.size() != kCalibrationRecordSize) return CalibError::kBadRecordSize;
  if (get_u32(record, kOffsetMagic) != kCalibrationRecordMagic) return CalibError::kBadRecordMagic;
  if (crc32c(record.first(kOffsetCrc)) != get_u32(record, kOffsetCrc)) {
    return CalibError::kBadRecordChecksum;
  }
  const auto version = static_cast<std::uint16_t>(std::uint16_t(record[kOffsetVersion]) |
                                                  std::uint16_t(record[kOffsetVersion + 1]) << 8);
  if (version < kOldestCalibrationRecordVersion || version > kCalibrationRecordVersion) {
    return CalibError::kBadRecordVersion;
  }

  CalibrationParams params;
  const auto model = static_cast<std::uint8_t>(record[kOffsetModel]);
  if (model != static_cast<std::uint8_t>(CalibrationModel::kSixParameter) &&
      model != static_cast<std::uint8_t>(CalibrationModel::kFourteenParameter)) {
    return CalibError::kBadRecordContent;
  }
  params.model.model = static_cast<CalibrationModel>(model);
  const auto coefficients = coefficients_of(params.model);
  for (std::size_t i = 0; i < coefficients.size(); ++i) {
    *coefficients[i] = get_f64(record, kOffsetCoefficients + 8 * i);
    if (!std::isfinite(*coefficients[i])) return CalibError::kBadRecordContent;
  }
  params.optics.focal_length_mm = get_f64(record, kOffsetOptics);
  params.optics.pixel_pitch_x_mm = get_f64(record, kOffsetOptics + 8);
  params.optics.pixel_pitch_y_mm = get_f64(record, kOffsetOptics + 16);
  const std::uint32_t width = get_u32(record, kOffsetSize);
  const std::uint32_t height = get_u32(record, kOffsetSize + 4);
  constexpr std::uint32_t kMaxFrameSidePx = 1u << 16;
  if (width > kMaxFrameSidePx || height > kMaxFrameSidePx) return CalibError::kBadRecordContent;
  params.optics.width_px = static_cast<int>(width);
  params.optics.height_px = static_cast<int>(height);
  if (!params.optics.valid()) return CalibError::kBadRecordContent;
  params.stars_used = get_u32(record, kOffsetStarsUsed);
  params.invalid_reasons = get_u32(record, kOffsetInvalidReasons);
  params.rms_px = get_f64(record, kOffsetRms);
  params.max_corner_sigma_px = get_f64(record, kOffsetCornerSigma);
  params.solved_unix_s = static_cast<std::int64_t>(get_u64(record, kOffsetSolvedTime));
  if (version >= 2) {
    params.axis_rms =
        AxisResidualRms{get_f64(record, kOffsetAxisRms), get_f64(record, kOffsetAxisRms + 8),
                        get_f64(record, kOffsetAxisRms + 16), get_f64(record, kOffsetAxisRms + 24)};
  }
  return params;
}

Eigen::Vector2d CalibrationParams::reference_from_measured(
    const Eigen::Vector2d& measured_px) const {
  return calib::reference_from_measured(model, measured_px);
}

Eigen::Vector3d CalibrationParams::base_from_measured(const Eigen::Vector2d& measured_px) const {
  return base_from_reference(reference_from_measured(measured_px), optics);
}

Result<Eigen::Vector2d, CalibError> CalibrationParams::measured_from_base(
    const Eigen::Vector3d& dir_base) const {
  const auto reference = reference_from_base(dir_base, optics);
  if (!reference) return reference.error();
  return measured_from_reference(model, *reference);
}

}  // namespace zenith::calib
