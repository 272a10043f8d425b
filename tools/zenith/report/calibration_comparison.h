// The comparison of a new calibration with the one stored before it, as a technician judges a
// re-calibration: how far the two map the four image corners and the centre apart, as the
// angle between the two base-frame directions of the same pixel (arcsec: what every later
// attitude output would change by for a star there), and which parameters changed.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "calib/calibration_params.h"

namespace zenith::tools {

// An earlier calibration: from a `zenith calibrate --json` result, a 256-byte calibration
// record (`zenith calibrate -o`, the record the flash store holds) or a saved terminal
// transcript of the sensor's answer to $PZEN,CAL,GET.
struct PreviousCalibration {
  std::string path;
  std::string kind;  // "calibrate JSON result", "calibration record" or a CAL,GET transcript
  calib::CalibrationParams params;
  std::string solved_utc;    // empty when unknown
  bool optics_known = true;  // false: a CAL,GET transcript, compared with this one's optics
  bool rms_px_known = true;  // false: a CAL,GET transcript of firmware before record version 2
  // Why params.axis_rms is empty (a version-1 record, older firmware's CAL,GET answer).
  std::string axis_rms_missing{};
};

// Reads `path`, telling the kinds apart by their first bytes (a transcript by its CAL.GET
// answer). CommandError kUnreadableInput for a missing or unreadable file, a file of no known
// kind, a damaged record (the record reader's reason), a JSON result that holds no solution or
// an incomplete transcript.
PreviousCalibration load_previous_calibration(const std::string& path);

// The calibration of a `zenith calibrate --json` result (params, model, optics).
calib::CalibrationParams params_from_result(const nlohmann::json& result);

// {"path", "kind", "model", "stars_used", "rms_px" (null when unknown), "residual_rms"
// ({"ra_arcsec", "dec_arcsec", "x_px", "y_px"} or null), "residual_rms_missing" (why it is
// null), "solved_utc", "points": [{"name", "x_px", "y_px", "shift_arcsec", "shift_x_px",
// "shift_y_px"}...], "max_shift_arcsec", "params": [{"name", "previous", "current"}...]} for the
// result `current` against `previous`.
nlohmann::json compare_with_previous(const nlohmann::json& current,
                                     const PreviousCalibration& previous);

}  // namespace zenith::tools
