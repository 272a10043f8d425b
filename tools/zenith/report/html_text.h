// Text helpers of the HTML calibration report: escaping and fixed number formats (the report
// shows numbers in fixed formats so that a reader compares like with like).
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

namespace zenith::tools::report {

// `text` with &, <, >, " and ' replaced by entities (for element text and attribute values).
std::string html_escape(std::string_view text);

// `value` with `decimals` digits after the point ("-0.00" printed as "0.00"); "n/a" when not
// finite.
std::string fixed(double value, int decimals);

// `value` in scientific notation with `digits` significant digits after the first.
std::string scientific(double value, int digits);

// How the report names an identified star of the result JSON (plain text, not escaped): its
// designation and proper name ("HIP 32349 Sirius", "HIP 7572"), or "catalog id N" for a result
// written before designations were recorded.
std::string star_label(const nlohmann::json& star);

}  // namespace zenith::tools::report
