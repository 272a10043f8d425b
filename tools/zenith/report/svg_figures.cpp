#include "tools/zenith/report/svg_figures.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "tools/zenith/report/html_text.h"

namespace zenith::tools::report {
namespace {

// Frame colours of the residual field (distinguishable for the common colour-vision defects).
constexpr std::array<const char*, 6> kFrameColours = {"#0072b2", "#e69f00", "#009e73",
                                                      "#cc79a7", "#56b4e9", "#d55e00"};
constexpr double kLabelMargin = 46.0;  // room for the axis labels around an image plane

struct Plane {
  double width = 768.0, height = 576.0;
  // Centred image coordinates (frames.md) -> SVG user units = raw pixel coordinates.
  double col(double x_px) const { return x_px + 0.5 * (width - 1.0); }
  double row(double y_px) const { return y_px + 0.5 * (height - 1.0); }
};

Plane plane_of(const nlohmann::json& result) {
  Plane p;
  if (result.contains("optics")) {
    p.width = result["optics"].value("width_px", 768.0);
    p.height = result["optics"].value("height_px", 576.0);
  }
  return p;
}

std::string n1(double v) { return fixed(v, 1); }

std::string svg_open(const std::string& css_class, double x0, double y0, double w, double h,
                     const std::string& label) {
  return "<svg class=\"" + css_class + "\" xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"" +
         n1(x0) + " " + n1(y0) + " " + n1(w) + " " + n1(h) + "\" role=\"img\" aria-label=\"" +
         html_escape(label) + "\">\n";
}

std::string arrow_marker(const std::string& id, const std::string& colour) {
  return "<marker id=\"" + id +
         "\" viewBox=\"0 0 10 10\" refX=\"9\" refY=\"5\" markerWidth=\"5\" markerHeight=\"5\" "
         "orient=\"auto-start-reverse\"><path d=\"M0,0 L10,5 L0,10 z\" fill=\"" +
         colour + "\"/></marker>";
}

std::string arrow(double x0, double y0, double x1, double y1, const std::string& colour,
                  const std::string& marker_id, double width) {
  return "<line x1=\"" + n1(x0) + "\" y1=\"" + n1(y0) + "\" x2=\"" + n1(x1) + "\" y2=\"" + n1(y1) +
         "\" stroke=\"" + colour + "\" stroke-width=\"" + n1(width) + "\" marker-end=\"url(#" +
         marker_id + ")\"/>";
}

// Frame outline, pixel ticks every 100 px on the top and left edges, the optical-axis cross.
std::string plane_axes(const Plane& p, const std::string& stroke, const std::string& text) {
  std::string s = "<rect x=\"-0.5\" y=\"-0.5\" width=\"" + n1(p.width) + "\" height=\"" +
                  n1(p.height) + "\" fill=\"none\" stroke=\"" + stroke + "\"/>";
  for (int c = 0; c < p.width; c += 100) {
    s += "<line x1=\"" + std::to_string(c) + "\" y1=\"-6\" x2=\"" + std::to_string(c) +
         "\" y2=\"0\" stroke=\"" + stroke + "\"/><text x=\"" + std::to_string(c) +
         "\" y=\"-10\" font-size=\"13\" text-anchor=\"middle\" fill=\"" + text + "\">" +
         std::to_string(c) + "</text>";
  }
  for (int r = 0; r < p.height; r += 100) {
    s += "<line x1=\"-6\" y1=\"" + std::to_string(r) + "\" x2=\"0\" y2=\"" + std::to_string(r) +
         "\" stroke=\"" + stroke + "\"/><text x=\"-10\" y=\"" + std::to_string(r + 4) +
         "\" font-size=\"13\" text-anchor=\"end\" fill=\"" + text + "\">" + std::to_string(r) +
         "</text>";
  }
  const double cx = p.col(0.0), cy = p.row(0.0);
  s += "<path d=\"M" + n1(cx - 12) + "," + n1(cy) + " h24 M" + n1(cx) + "," + n1(cy - 12) +
       " v24\" stroke=\"" + stroke + "\" stroke-width=\"1\"/>";
  s += "<text x=\"" + n1(p.width / 2) + "\" y=\"" + n1(p.height + 40) +
       "\" font-size=\"13\" text-anchor=\"middle\" fill=\"" + text +
       "\">column (px) — rows run down the image as stored</text>\n";
  return s;
}

// The scale arrow under the plane: 100 image px standing for 100 / magnification px.
std::string scale_arrow(const Plane& p, double magnification, const std::string& colour,
                        const std::string& marker_id) {
  const double y = p.height + 20.0;
  return arrow(p.width - 330.0, y, p.width - 230.0, y, colour, marker_id, 2.0) + "<text x=\"" +
         n1(p.width - 220.0) + "\" y=\"" + n1(y + 5) + "\" font-size=\"14\" fill=\"" + colour +
         "\">" + fixed(100.0 / magnification, 3) + " px residual (×" + fixed(magnification, 0) +
         ")</text>\n";
}

double tick_step(double span) {
  const double raw = span / 5.0;
  const double decade = std::pow(10.0, std::floor(std::log10(raw)));
  for (const double m : {1.0, 2.0, 5.0, 10.0}) {
    if (m * decade >= raw) return m * decade;
  }
  return 10.0 * decade;
}

}  // namespace

const char* frame_colour(std::size_t frame) { return kFrameColours[frame % kFrameColours.size()]; }

double pick_magnification(const nlohmann::json& result) {
  const double rms = result.value("residual_rms_radial_px", 0.05);
  double best = 1.0;
  for (double decade = 1.0; decade <= 1e5; decade *= 10.0) {
    for (const double m : {1.0, 2.0, 5.0}) {
      if (m * decade * rms <= 50.0) best = m * decade;
    }
  }
  return best;
}

std::string image_plane_svg(const nlohmann::json& result, std::size_t frame,
                            const std::optional<std::string>& image_uri, double magnification) {
  const Plane p = plane_of(result);
  const std::string id = "f" + std::to_string(frame);
  const nlohmann::json& details = result["frame_details"][frame];
  std::string s =
      svg_open("image-plane", -kLabelMargin, -30.0, p.width + 2 * kLabelMargin, p.height + 80.0,
               "frame " + std::to_string(frame + 1) + " image plane with " +
                   std::to_string(details["centroids"].size()) + " detected stars");
  s += "<defs>" + arrow_marker(id + "-kept", "#39d98a") + arrow_marker(id + "-rej", "#ff5c5c") +
       arrow_marker(id + "-scale", "#1f2937") + "</defs>\n";
  s += "<rect x=\"-0.5\" y=\"-0.5\" width=\"" + n1(p.width) + "\" height=\"" + n1(p.height) +
       "\" fill=\"#0b1020\"/>\n";
  if (image_uri) {
    s += "<image x=\"-0.5\" y=\"-0.5\" width=\"" + n1(p.width) + "\" height=\"" + n1(p.height) +
         "\" preserveAspectRatio=\"none\" href=\"" + *image_uri + "\"/>\n";
  }
  s += plane_axes(p, "#6b7280", "#374151");
  for (const nlohmann::json& c : details["centroids"]) {
    s += "<circle class=\"star-detected\" cx=\"" + n1(p.col(c["x_px"])) + "\" cy=\"" +
         n1(p.row(c["y_px"])) +
         "\" r=\"9\" fill=\"none\" stroke=\"#f5c542\" stroke-width=\"1.3\"/>\n";
  }
  for (const nlohmann::json& star : result["stars"]) {
    if (star["frame"].get<std::size_t>() != frame) continue;
    const bool rejected = star["rejected"];
    const double x = p.col(star["x_px"]), y = p.row(star["y_px"]);
    const double dx = star.value("res_x_px", 0.0) * magnification;
    const double dy = star.value("res_y_px", 0.0) * magnification;
    const std::string colour = rejected ? "#ff5c5c" : "#39d98a";
    s += std::string("<g class=\"star-identified") + (rejected ? " star-rejected" : "") + "\">";
    s += "<circle cx=\"" + n1(x) + "\" cy=\"" + n1(y) + "\" r=\"13\" fill=\"none\" stroke=\"" +
         colour + "\" stroke-width=\"1.3\"/>";
    if (rejected) {
      s += "<path d=\"M" + n1(x - 9) + "," + n1(y - 9) + " l18,18 m0,-18 l-18,18\" stroke=\"" +
           colour + "\" stroke-width=\"1.5\"/>";
    }
    s += arrow(x, y, x + dx, y + dy, colour, id + (rejected ? "-rej" : "-kept"), 1.6);
    s += "<text x=\"" + n1(x + 15) + "\" y=\"" + n1(y - 8) + "\" font-size=\"12\" fill=\"" +
         colour + "\">" + html_escape(star_label(star)) + "</text></g>\n";
  }
  s += scale_arrow(p, magnification, "#1f2937", id + "-scale");
  return s + "</svg>\n";
}

std::string residual_field_svg(const nlohmann::json& result, double magnification) {
  const Plane p = plane_of(result);
  std::string s = svg_open("residual-field", -kLabelMargin, -30.0, p.width + 2 * kLabelMargin,
                           p.height + 80.0, "residual vectors of all frames");
  s += "<defs>" + arrow_marker("rf-scale", "#1f2937") + arrow_marker("rf-rej", "#9ca3af");
  for (std::size_t i = 0; i < kFrameColours.size(); ++i) {
    s += arrow_marker("rf-" + std::to_string(i), kFrameColours[i]);
  }
  s += "</defs>\n<rect x=\"-0.5\" y=\"-0.5\" width=\"" + n1(p.width) + "\" height=\"" +
       n1(p.height) + "\" fill=\"#f8fafc\"/>\n";
  s += plane_axes(p, "#9ca3af", "#374151");
  for (const nlohmann::json& star : result["stars"]) {
    const std::size_t frame = star["frame"].get<std::size_t>() % kFrameColours.size();
    const bool rejected = star["rejected"];
    const std::string colour = rejected ? "#9ca3af" : frame_colour(frame);
    const double x = p.col(star["x_px"]), y = p.row(star["y_px"]);
    s += "<g class=\"quiver-star\"><circle cx=\"" + n1(x) + "\" cy=\"" + n1(y) +
         "\" r=\"2.5\" fill=\"" + colour + "\"/>" +
         arrow(x, y, x + star.value("res_x_px", 0.0) * magnification,
               y + star.value("res_y_px", 0.0) * magnification, colour,
               rejected ? "rf-rej" : "rf-" + std::to_string(frame), 1.4) +
         "</g>\n";
  }
  s += scale_arrow(p, magnification, "#1f2937", "rf-scale");
  return s + "</svg>\n";
}

std::string per_star_svg(const nlohmann::json& result, const std::string& key,
                         const std::string& title, const std::string& y_label_svg) {
  const nlohmann::json& stars = result["stars"];
  const double n = std::max<double>(1.0, static_cast<double>(stars.size()));
  double extent = 0.5, sum2 = 0.0, kept = 0.0;
  for (const nlohmann::json& star : stars) {
    const double v = star[key];
    extent = std::max(extent, std::abs(v));
    if (!star["rejected"].get<bool>()) {
      sum2 += v * v;
      kept += 1.0;
    }
  }
  const double rms = kept > 0 ? std::sqrt(sum2 / kept) : 0.0;
  const double step = tick_step(2.0 * extent);
  extent = std::ceil(extent * 1.05 / step) * step;
  const double w = 1000.0, h = 280.0, left = 60.0, top = 20.0;
  const auto yv = [&](double v) { return top + h / 2.0 - v / extent * (h / 2.0); };
  const double bar = w / n;
  std::string s = svg_open("per-star", 0.0, 0.0, left + w + 20.0, top + h + 50.0, title);
  s += "<rect x=\"" + n1(left) + "\" y=\"" + n1(top) + "\" width=\"" + n1(w) + "\" height=\"" +
       n1(h) + "\" fill=\"#f8fafc\" stroke=\"#9ca3af\"/>\n";
  for (double t = -extent; t <= extent + 1e-9; t += step) {
    s += "<line x1=\"" + n1(left) + "\" y1=\"" + n1(yv(t)) + "\" x2=\"" + n1(left + w) +
         "\" y2=\"" + n1(yv(t)) + "\" stroke=\"" + (std::abs(t) < 1e-9 ? "#374151" : "#e5e7eb") +
         "\"/><text x=\"" + n1(left - 6) + "\" y=\"" + n1(yv(t) + 4) +
         "\" font-size=\"12\" text-anchor=\"end\" fill=\"#374151\">" + fixed(t, step < 1 ? 1 : 0) +
         "</text>";
  }
  std::size_t previous_frame = 0;
  for (std::size_t i = 0; i < stars.size(); ++i) {
    const nlohmann::json& star = stars[i];
    const double x = left + bar * static_cast<double>(i);
    const std::size_t frame = star["frame"];
    if (i == 0 || frame != previous_frame) {
      s += "<line x1=\"" + n1(x) + "\" y1=\"" + n1(top) + "\" x2=\"" + n1(x) + "\" y2=\"" +
           n1(top + h) + "\" stroke=\"#9ca3af\" stroke-dasharray=\"2,3\"/><text x=\"" + n1(x + 3) +
           "\" y=\"" + n1(top + 12) + "\" font-size=\"11\" fill=\"#6b7280\">frame " +
           std::to_string(frame + 1) + "</text>";
      previous_frame = frame;
    }
    const double v = star[key];
    s += "<rect class=\"bar" + std::string(star["rejected"].get<bool>() ? " rejected" : "") +
         "\" x=\"" + fixed(x + 0.1 * bar, 2) + "\" y=\"" + n1(std::min(yv(v), yv(0))) +
         "\" width=\"" + fixed(std::max(0.8 * bar, 0.5), 2) + "\" height=\"" +
         fixed(std::abs(yv(v) - yv(0)), 2) + "\" fill=\"" +
         (star["rejected"].get<bool>() ? "#d55e00" : "#0072b2") + "\"/>\n";
  }
  for (const double r : {rms, -rms}) {
    s += "<line x1=\"" + n1(left) + "\" y1=\"" + n1(yv(r)) + "\" x2=\"" + n1(left + w) +
         "\" y2=\"" + n1(yv(r)) +
         "\" stroke=\"#e69f00\" stroke-width=\"1.5\" "
         "stroke-dasharray=\"6,4\"/>";
  }
  // Above the plot box: inside it the label would cover the bars.
  s += "<text x=\"" + n1(left + w) + "\" y=\"" + n1(top - 6) +
       "\" font-size=\"12\" text-anchor=\"end\" fill=\"#b45309\">dashed: ±RMS of the kept "
       "stars, " +
       fixed(rms, 2) + "″</text>";
  s += "<text x=\"" + n1(left + w / 2) + "\" y=\"" + n1(top + h + 34) +
       "\" font-size=\"13\" text-anchor=\"middle\" fill=\"#374151\">star i (table order; " +
       "orange: rejected as outlier)</text>";
  s += "<text transform=\"translate(16," + n1(top + h / 2) +
       ") rotate(-90)\" font-size=\"13\" text-anchor=\"middle\" fill=\"#374151\">" + y_label_svg +
       "</text>\n";
  return s + "</svg>\n";
}

}  // namespace zenith::tools::report
