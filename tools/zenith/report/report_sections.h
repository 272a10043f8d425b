// The table sections of the calibration report (calibration_report.cpp assembles the page):
// each takes the `zenith calibrate --json` result and returns an HTML fragment.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace zenith::tools::report {

// The checks of the validity verdict, each with its value, limit and, when it fails, what to do.
std::string verdict_section(const nlohmann::json& result);

// Time, site, weather, base attitude, DUT1, optics, catalog and software.
std::string observation_section(const nlohmann::json& result);

// RMS, max and mean |err| of d_alpha and d_delta (arcsec) and of x, y (px).
std::string statistics_section(const nlohmann::json& result);

// a..f, k's with 1-sigma; theta1, theta2, m, n with 1-sigma; corner uncertainty.
std::string parameters_section(const nlohmann::json& result);

// Against the previous calibration ("comparison"), or a note that none was given.
std::string comparison_section(const nlohmann::json& result);

// The seed's Tables 1-2 for every star.
std::string star_table_section(const nlohmann::json& result);

// One row per frame: file, size, time, detections, identification.
std::string frames_section(const nlohmann::json& result);

}  // namespace zenith::tools::report
