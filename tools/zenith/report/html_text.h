// Text helpers of the HTML calibration report: escaping and fixed number formats (the report
// shows numbers in fixed formats so that a reader compares like with like).
#pragma once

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

}  // namespace zenith::tools::report
