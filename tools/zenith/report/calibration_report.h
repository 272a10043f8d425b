// The calibration report: one self-contained HTML page (inline CSS and SVG, no scripts, nothing
// fetched) from a `zenith calibrate --json` result, for the technician who judges a
// calibration by looking at it — verdict and the checks behind it, the frames with their stars
// and magnified residuals, the seed's Tables 1-2 and Figs. 9-10, parameters with 1-sigma, the
// comparison with the previous calibration, and the observing conditions and versions.
#pragma once

#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

namespace zenith::tools {

// Frame images by frame index (data: URIs, report/frame_image.h); a frame without one is drawn
// on a plain field.
using FrameImages = std::map<std::size_t, std::string>;

// The page for `result` (with "comparison" when compare_with_previous was added to it).
std::string render_calibration_report(const nlohmann::json& result, const FrameImages& images);

// The images of the frames of `result` that can still be read (abs_path, else path).
FrameImages load_frame_images(const nlohmann::json& result);

// Renders the report of `result` with its frame images and writes it to `path`; CommandError
// kUnreadableInput when the file cannot be written.
void write_calibration_report(const std::string& path, const nlohmann::json& result);

}  // namespace zenith::tools
