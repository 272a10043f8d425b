#include "calib/calib_error.h"

namespace zenith::calib {

std::string_view to_string(CalibError error) {
  switch (error) {
    case CalibError::kTooFewStars:
      return "too few stars for the model";
    case CalibError::kTooManyStars:
      return "more stars than the solver's capacity";
    case CalibError::kNonFiniteInput:
      return "non-finite (NaN or infinite) input";
    case CalibError::kInvalidInput:
      return "invalid input (weight, frame index or direction)";
    case CalibError::kDuplicateStar:
      return "the same star appears twice in one frame";
    case CalibError::kRankDeficient:
      return "stars are collinear or do not span the model (rank deficient)";
    case CalibError::kIllConditioned:
      return "stars span the frame too weakly (ill-conditioned, e.g. all in one corner)";
    case CalibError::kBelowHorizon:
      return "direction on or behind the base's tangent plane";
    case CalibError::kNotConverged:
      return "inverse mapping did not converge";
    case CalibError::kBadRecordSize:
      return "calibration record has the wrong size";
    case CalibError::kBadRecordMagic:
      return "not a calibration record (bad magic)";
    case CalibError::kBadRecordVersion:
      return "calibration record of an unknown version";
    case CalibError::kBadRecordChecksum:
      return "calibration record checksum mismatch";
    case CalibError::kBadRecordContent:
      return "calibration record with invalid content";
  }
  return "unknown calibration error";
}

}  // namespace zenith::calib
