// CalibrationParams: the calibration as the device keeps it, a fixed-size, versioned record
// protected by CRC-32C (what the flash store holds), and the mapping it applies to every later
// centroid: measured centred px -> reference px -> unit direction in `base`.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>

#include "calib/calib_error.h"
#include "calib/model.h"
#include "calib/optics.h"
#include "calib/result.h"

namespace zenith::calib {

struct CalibrationSolution;

// Size of the serialised record in bytes (fits the store's 512-byte slots).
inline constexpr std::size_t kCalibrationRecordSize = 256;
// "ZCAL" little-endian, and the layout version this code writes. It reads this one and
// version 1 (which lacks the per-axis residual RMS; calib/README.md has both layouts).
inline constexpr std::uint32_t kCalibrationRecordMagic = 0x4C41435Au;
inline constexpr std::uint16_t kCalibrationRecordVersion = 2;
inline constexpr std::uint16_t kOldestCalibrationRecordVersion = 1;

// Residual RMS of the kept stars per axis, as the solution measured them (what CAL,DONE sends):
// dRA and dDec in arcsec (QualityReport::d_alpha_arcsec, d_delta_arcsec) and x, y in px.
struct AxisResidualRms {
  double ra_arcsec = 0.0;
  double dec_arcsec = 0.0;
  double x_px = 0.0;
  double y_px = 0.0;

  bool operator==(const AxisResidualRms&) const = default;
};

struct CalibrationParams {
  ModelParams model;
  Optics optics;
  // Summary of the solution, kept for reports: stars used, radial RMS in px, worst predicted
  // corner sigma in px, the QualityReport's invalid_reasons bits and the UTC time of the
  // solution in seconds since 1970 (0 when unknown).
  std::uint32_t stars_used = 0;
  double rms_px = 0.0;
  double max_corner_sigma_px = 0.0;
  std::uint32_t invalid_reasons = 0;
  std::int64_t solved_unix_s = 0;
  // Empty when read from a version-1 record, which kept only the radial rms_px.
  std::optional<AxisResidualRms> axis_rms;

  // The record of a solution solved with `optics`.
  static CalibrationParams from_solution(const CalibrationSolution& solution, const Optics& optics,
                                         std::int64_t solved_unix_s = 0);

  // Writes the record (little-endian, CRC-32C over all bytes before the last four, which hold
  // it; unused bytes zero): version 2, or version 1 when axis_rms is empty.
  void serialise(std::span<std::byte, kCalibrationRecordSize> record) const;

  // Reads a record of version 2 or 1 (axis_rms then empty). kBadRecordSize, kBadRecordMagic,
  // kBadRecordVersion, kBadRecordChecksum, or kBadRecordContent (unknown model, non-finite
  // values, bad optics).
  static Result<CalibrationParams, CalibError> parse(std::span<const std::byte> record);

  // Measured centred centroid (px) -> reference (x', y') px.
  Eigen::Vector2d reference_from_measured(const Eigen::Vector2d& measured_px) const;
  // Measured centred centroid (px) -> unit direction in `base`.
  Eigen::Vector3d base_from_measured(const Eigen::Vector2d& measured_px) const;
  // Unit direction in `base` -> measured centred px (kBelowHorizon, kNotConverged).
  Result<Eigen::Vector2d, CalibError> measured_from_base(const Eigen::Vector3d& dir_base) const;

  bool operator==(const CalibrationParams&) const = default;
};

}  // namespace zenith::calib
