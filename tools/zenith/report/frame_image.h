// A calibration frame as an image the report can embed: halved in size by 2 x 2 maximum (a
// star stays visible where an average would dim it), stretched from the sky background to a
// bright star with a square-root curve, as an 8-bit grey BMP in a data: URI (no file beside
// the report, nothing fetched; browsers draw BMP natively).
#pragma once

#include <optional>
#include <string>

namespace zenith::tools::report {

// The data: URI of the frame file at `path` (FITS or PGM), or nothing when it cannot be read
// (the report then draws the stars on a plain field and says so).
std::optional<std::string> frame_image_data_uri(const std::string& path);

}  // namespace zenith::tools::report
