// CalibError: every way a calibration computation can fail, with a message for reports.
#pragma once

#include <cstdint>
#include <string_view>

namespace zenith::calib {

enum class CalibError : std::uint8_t {
  kTooFewStars,        // fewer stars than the model's minimum (after rejection)
  kTooManyStars,       // more stars than kMaxCalibrationStars
  kNonFiniteInput,     // a NaN or infinite centroid, direction, weight or rotation
  kInvalidInput,       // a weight <= 0, a frame index out of range, a zero direction
  kDuplicateStar,      // the same star (id or centroid) twice in one frame
  kRankDeficient,      // stars on a line or otherwise not spanning the model
  kIllConditioned,     // stars spanning the model too weakly (e.g. all in one corner)
  kBelowHorizon,       // a direction on or behind the base's tangent plane
  kNotConverged,       // the Newton inverse of the model did not converge
  kBadRecordSize,      // a calibration record of the wrong size
  kBadRecordMagic,     // a record that is not a calibration record
  kBadRecordVersion,   // a record of an unknown version
  kBadRecordChecksum,  // a record whose CRC-32C does not match
  kBadRecordContent,   // a record with an unknown model or non-finite values
};

// A short English description of `error`, e.g. "stars are collinear or rank deficient".
std::string_view to_string(CalibError error);

}  // namespace zenith::calib
