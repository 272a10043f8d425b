// What a technician does about each reason of an invalid calibration verdict: one text per
// calib::InvalidReason, shared by the calibrate command's error message and the HTML report
// (tools/CALIBRATION_PROCEDURE.md says the same at more length).
#pragma once

#include <cstdint>
#include <string>

#include "calib/calibration.h"

namespace zenith::tools {

// The action for one reason.
std::string advice_for(calib::InvalidReason reason);

// The actions for every reason set in `reasons` (calib::QualityReport::invalid_reasons bits),
// joined by spaces.
std::string advice_for_reasons(std::uint32_t reasons);

}  // namespace zenith::tools
