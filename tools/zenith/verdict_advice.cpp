#include "tools/zenith/verdict_advice.h"

namespace zenith::tools {

std::string advice_for(calib::InvalidReason reason) {
  switch (reason) {
    case calib::InvalidReason::kTooFewStars:
      return "Take more frames (a few minutes apart, so the sky drifts through the field), "
             "lengthen the exposure, or use --model 6.";
    case calib::InvalidReason::kRmsTooHigh:
      return "Check focus, that the base stayed still, the weather input, the time (UTC, DUT1) "
             "and the site; then repeat.";
    case calib::InvalidReason::kRotationTooLarge:
      return "The camera is turned in its mount beyond the limit: check the fiducial alignment "
             "and how the camera is seated, then repeat.";
    case calib::InvalidReason::kScaleOff:
      return "The focal length differs from the nominal optics: check --optics (SET,OPTICS) and "
             "the focus.";
    case calib::InvalidReason::kCornerUncertain:
      return "The stars do not cover the field: add frames spread over more minutes, or choose "
             "a sky region with evenly spread stars.";
    case calib::InvalidReason::kTooManyRejected:
      return "Many stars disagree with the fit: look for base motion, a wrong time or site, "
             "clouds; see the red (rejected) stars in the frame plots.";
  }
  return "";
}

std::string advice_for_reasons(std::uint32_t reasons) {
  std::string text;
  for (std::uint32_t bit = 1; bit != 0 && bit <= reasons; bit <<= 1) {
    if ((reasons & bit) == 0) continue;
    if (!text.empty()) text += " ";
    text += advice_for(static_cast<calib::InvalidReason>(bit));
  }
  return text;
}

}  // namespace zenith::tools
