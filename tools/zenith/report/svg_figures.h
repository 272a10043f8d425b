// The figures of the calibration report as inline SVG, drawn from a `zenith calibrate --json`
// result: the image plane of a frame (every detection circled, identified stars labelled with
// their catalog id, residual vectors magnified, rejected stars crossed), the residual field of
// all frames together, and the seed's Figs. 9-10 (d_alpha and d_delta per star).
//
// Markers carry classes a test can count: class="star-detected" (one per centroid),
// class="star-identified" or "star-identified star-rejected" (one per identified star).
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>

namespace zenith::tools::report {

// Residual magnification for the quiver plots: the largest of 1-2-5 steps that draws the
// radial residual RMS no longer than 50 image pixels.
double pick_magnification(const nlohmann::json& result);

// Frame `frame` of `result` over its image (a data: URI) or a plain dark field.
std::string image_plane_svg(const nlohmann::json& result, std::size_t frame,
                            const std::optional<std::string>& image_uri, double magnification);

// The colour of frame `frame` in the residual field (for its legend).
const char* frame_colour(std::size_t frame);

// Residual vectors of the stars of every frame at their measured positions, coloured by frame.
std::string residual_field_svg(const nlohmann::json& result, double magnification);

// The residual `key` ("d_ra_arcsec" or "d_dec_arcsec") of each star in table order, as bars,
// with the +-RMS of the kept stars; `title` names the figure; `y_label_svg` is SVG text content
// (trusted markup: it may hold a <tspan>).
std::string per_star_svg(const nlohmann::json& result, const std::string& key,
                         const std::string& title, const std::string& y_label_svg);

}  // namespace zenith::tools::report
