#include "tools/zenith/report/html_text.h"

#include <cmath>
#include <cstdio>

namespace zenith::tools::report {

std::string html_escape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string fixed(double value, int decimals) {
  if (!std::isfinite(value)) return "n/a";
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", decimals, value);
  std::string out(text);
  // A negative value that rounds to zero prints as "-0.00": show it as zero.
  if (out.front() == '-' && out.find_first_not_of("-0.") == std::string::npos) out.erase(0, 1);
  return out;
}

std::string scientific(double value, int digits) {
  if (!std::isfinite(value)) return "n/a";
  char text[64];
  std::snprintf(text, sizeof text, "%.*e", digits, value);
  return text;
}

std::string star_label(const nlohmann::json& star) {
  const nlohmann::json& designation = star.value("designation", nlohmann::json());
  if (!designation.is_string()) return "catalog id " + std::to_string(star.value("id", 0u));
  const nlohmann::json& name = star.value("name", nlohmann::json());
  return designation.get<std::string>() + (name.is_string() ? " " + name.get<std::string>() : "");
}

}  // namespace zenith::tools::report
