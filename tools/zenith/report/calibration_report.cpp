#include "tools/zenith/report/calibration_report.h"

#include <fstream>

#include "tools/zenith/cli_support.h"
#include "tools/zenith/report/frame_image.h"
#include "tools/zenith/report/html_text.h"
#include "tools/zenith/report/report_sections.h"
#include "tools/zenith/report/svg_figures.h"

namespace zenith::tools {
namespace {

using nlohmann::json;
using report::fixed;
using report::html_escape;

// Inline so that the page is one file; system fonts only (nothing to fetch).
constexpr const char* kStyle = R"css(
body { font: 14px/1.45 "DejaVu Sans", "Segoe UI", Helvetica, Arial, sans-serif; color: #111827;
       margin: 0; background: #f3f4f6; }
main { max-width: 1240px; margin: 0 auto; padding: 24px 32px 48px; background: #fff; }
h1 { font-size: 26px; margin: 0 0 4px; }
h2 { font-size: 19px; margin: 32px 0 10px; padding-bottom: 4px; border-bottom: 2px solid #e5e7eb; }
h3 { font-size: 15px; margin: 16px 0 6px; }
.sub { color: #4b5563; margin: 0 0 16px; }
.verdict { padding: 14px 18px; border-radius: 6px; font-size: 18px; margin: 12px 0; }
.verdict.valid { background: #dcfce7; border: 2px solid #16a34a; color: #14532d; }
.verdict.invalid { background: #fee2e2; border: 2px solid #dc2626; color: #7f1d1d; }
.verdict ul { margin: 6px 0 0; font-size: 15px; }
.warnings { padding: 10px 18px; border-radius: 6px; margin: 12px 0; background: #fef9c3;
            border: 2px solid #ca8a04; color: #713f12; }
.warnings ul { margin: 6px 0 0; }
.cards { display: flex; flex-wrap: wrap; gap: 12px; margin: 12px 0; }
.card { flex: 1 1 160px; border: 1px solid #e5e7eb; border-radius: 6px; padding: 10px 14px; }
.card .k { color: #6b7280; font-size: 12px; text-transform: uppercase; letter-spacing: .04em; }
.card .v { font-size: 22px; font-weight: 600; font-variant-numeric: tabular-nums; }
table { border-collapse: collapse; margin: 6px 0 12px; font-variant-numeric: tabular-nums; }
th, td { padding: 3px 10px; border-bottom: 1px solid #e5e7eb; }
th { background: #f9fafb; text-align: left; font-weight: 600; }
td { text-align: right; white-space: nowrap; }
td.t { text-align: left; white-space: normal; }
table.kv th { width: 260px; }
table.stars td, table.stars th { padding: 2px 7px; font-size: 12.5px; }
tr.rejected td { color: #b91c1c; background: #fef2f2; }
table.checks tr.fail td { background: #fee2e2; }
table.checks tr.pass td:last-child { color: #15803d; }
.cols { display: flex; flex-wrap: wrap; gap: 28px; align-items: flex-start; }
.cols > div { flex: 1 1 420px; min-width: 0; }
.frames { display: grid; grid-template-columns: repeat(auto-fill, minmax(560px, 1fr)); gap: 18px; }
figure { margin: 8px 0 16px; }
figure.wide { max-width: 940px; margin-left: auto; margin-right: auto; }
figcaption { color: #374151; font-size: 13px; margin-top: 4px; }
svg { width: 100%; height: auto; display: block; font-family: "DejaVu Sans", Arial, sans-serif; }
.note { color: #4b5563; font-size: 13px; }
.big { font-size: 16px; }
code { font-size: 12.5px; background: #f3f4f6; padding: 0 3px; border-radius: 3px; }
footer { margin-top: 36px; color: #6b7280; font-size: 12px; }
@media print { body { background: #fff; } main { padding: 0; } }
)css";

std::string card(const std::string& key, const std::string& value) {
  return "<div class=\"card\"><div class=\"k\">" + key + "</div><div class=\"v\">" + value +
         "</div></div>";
}

std::string verdict_banner(const json& r) {
  if (r.value("valid", false)) {
    return "<div class=\"verdict valid\"><b>VALID</b> — the calibration passed every check "
           "below.</div>\n";
  }
  std::string s =
      "<div class=\"verdict invalid\"><b>NOT VALID</b> — this calibration must not "
      "replace the stored one. Reasons:<ul>";
  for (const json& reason : r.value("invalid_reason_list", json::array())) {
    s += "<li>" + html_escape(reason.get<std::string>()) + "</li>";
  }
  return s + "</ul></div>\n";
}

// The document's warnings (what the result rests on besides known inputs, e.g. the time
// scales); nothing when there are none.
std::string warnings_banner(const json& r) {
  const json& warnings = r.value("warnings", json::array());
  if (warnings.empty()) return "";
  std::string s =
      "<div class=\"warnings\"><b>Warnings</b> — what the result rests on besides known "
      "inputs:<ul>";
  for (const json& w : warnings) s += "<li>" + html_escape(w.get<std::string>()) + "</li>";
  return s + "</ul></div>\n";
}

std::string summary_cards(const json& r) {
  const json& rms = r["residual_rms_arcsec"];
  std::string s = "<div class=\"cards\">";
  s += card("stars used / rejected", std::to_string(r.value("stars_used", 0)) + " / " +
                                         std::to_string(r.value("stars_rejected", 0)));
  if (r.contains("stars_excluded")) {
    const json& e = r["stars_excluded"];
    s += card("excluded: blend / edge / saturated / outlier",
              std::to_string(e.value("blend", 0)) + " / " + std::to_string(e.value("edge", 0)) +
                  " / " + std::to_string(e.value("saturated", 0)) + " / " +
                  std::to_string(e.value("outlier", 0)));
  }
  s += card("RMS Δα / Δδ",
            fixed(rms.value("ra", 0.0), 2) + "″ / " + fixed(rms.value("dec", 0.0), 2) + "″");
  s += card("RMS radial", fixed(r.value("residual_rms_radial_px", 0.0), 3) + " px");
  s += card("worst corner 1σ", fixed(r.value("max_corner_sigma_px", 0.0), 3) + " px");
  if (r.contains("comparison")) {
    s += card("change vs previous", fixed(r["comparison"].value("max_shift_arcsec", 0.0), 2) + "″");
  }
  return s + "</div>\n";
}

std::string figures(const json& r, const FrameImages& images) {
  const double magnification = report::pick_magnification(r);
  std::string s = "<h2>Residual field</h2>\n<figure class=\"wide\">" +
                  report::residual_field_svg(r, magnification) +
                  "<figcaption>Residual vectors (calibrated minus reference, x′ y′) of every "
                  "identified star of every frame at its measured position, magnified ×" +
                  fixed(magnification, 0) + "; colour by frame (";
  const json& frames = r.value("frame_details", json::array());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    s += std::string(i == 0 ? "" : ", ") + "<b style=\"color:" + report::frame_colour(i) +
         "\">■ frame " + std::to_string(i + 1) + "</b>";
  }
  s += "), grey: rejected. A systematic pattern (swirl, radial growth toward the corners) means "
       "the model does not fit the optics.</figcaption></figure>\n";
  s += "<h2>Frames</h2>\n<div class=\"frames\">";
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const auto image = images.find(i);
    const std::optional<std::string> uri =
        image == images.end() ? std::nullopt : std::optional<std::string>(image->second);
    s += "<figure>" + report::image_plane_svg(r, i, uri, magnification) + "<figcaption>Frame " +
         std::to_string(i + 1) + " (<code>" + html_escape(frames[i].value("path", "")) +
         "</code>): " + std::to_string(frames[i].value("detected", 0)) +
         " detected (yellow circles), " + std::to_string(frames[i].value("identified", 0)) +
         " identified (green, labelled with the catalog id; red with a cross: rejected), "
         "residuals ×" +
         fixed(magnification, 0) + "." +
         (uri ? "" : " The frame file could not be read: stars drawn on a plain field.") +
         "</figcaption></figure>\n";
  }
  s += "</div>\n<h2>Figures 9–10: residual per star</h2>\n";
  s += "<figure>" +
       report::per_star_svg(
           r, "d_ra_arcsec", "Fig. 9 residual in RA",
           "Δα = α<tspan baseline-shift=\"super\" font-size=\"9\">B</tspan> − α (″)") +
       "<figcaption>Fig. 9 — Δα per star (plain RA difference, as the "
       "seed).</figcaption></figure>\n";
  s += "<figure>" +
       report::per_star_svg(
           r, "d_dec_arcsec", "Fig. 10 residual in Dec",
           "Δδ = δ − δ<tspan baseline-shift=\"super\" font-size=\"9\">B</tspan> (″)") +
       "<figcaption>Fig. 10 — Δδ per star (the seed's sign: reference minus "
       "calibrated).</figcaption></figure>\n";
  return s;
}

}  // namespace

std::string render_calibration_report(const json& r, const FrameImages& images) {
  const json& observing = r.value("observing", json::object());
  const std::string when = observing.value("utc_first", "");
  std::string s =
      "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>Zenith "
      "calibration report " +
      html_escape(when) + "</title>\n<style>" + kStyle + "</style></head>\n<body><main>\n";
  s += "<h1>Zenith calibration report</h1>\n<p class=\"sub\">Zenith-observation calibration, " +
       std::to_string(r.value("model", 0)) + "-parameter model, " +
       std::to_string(r.value("frames", 0)) + " frame(s), " + html_escape(when) + "</p>\n";
  s += verdict_banner(r) + warnings_banner(r) + summary_cards(r);
  s += "<h2>Verdict checks</h2>\n" + report::verdict_section(r);
  s += "<h2>Observation</h2>\n" + report::observation_section(r);
  s += figures(r, images);
  s += "<h2>Residual statistics (kept stars)</h2>\n" + report::statistics_section(r);
  s += "<h2>Parameters</h2>\n" + report::parameters_section(r);
  s += "<h2>Comparison with the previous calibration</h2>\n" + report::comparison_section(r);
  s += "<h2>Tables 1–2: stars</h2>\n<p class=\"note\">The seed's Tables 1 and 2 side by side. α, "
       "δ: apparent place of date of the catalog star (from its observed place); α<sup>B</sup>, "
       "δ<sup>B</sup>: the calibrated measurement. Δα = α<sup>B</sup> − α as a plain RA "
       "difference (not × cos δ), Δδ = δ − δ<sup>B</sup>, both in arcsec, as the seed prints "
       "them. x, y: centred measured centroid.</p>\n" +
       report::star_table_section(r);
  s += "<h2>Frame list</h2>\n" + report::frames_section(r);
  s += "<footer>Made by " +
       html_escape(r.value("software", json::object()).value("text", "zenith")) +
       " (<code>zenith report</code>). A self-contained page: no scripts, nothing loaded from "
       "elsewhere.</footer>\n</main></body></html>\n";
  return s;
}

FrameImages load_frame_images(const json& result) {
  FrameImages images;
  const json& frames = result.value("frame_details", json::array());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    for (const char* key : {"abs_path", "path"}) {
      if (!frames[i].contains(key)) continue;
      if (auto uri = report::frame_image_data_uri(frames[i][key].get<std::string>())) {
        images[i] = std::move(*uri);
        break;
      }
    }
  }
  return images;
}

void write_calibration_report(const std::string& path, const json& result) {
  const std::string html = render_calibration_report(result, load_frame_images(result));
  std::ofstream out(path, std::ios::binary);
  out << html;
  if (!out) {
    throw CommandError(ExitStatus::kUnreadableInput,
                       path +
                           ": cannot write the report (check the directory exists and is "
                           "writable)");
  }
}

}  // namespace zenith::tools
