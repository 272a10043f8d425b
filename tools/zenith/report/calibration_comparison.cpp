#include "tools/zenith/report/calibration_comparison.h"

#include <array>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <map>
#include <numbers>
#include <optional>
#include <sstream>
#include <vector>

#include <Eigen/Geometry>

#include "calib/calibration.h"
#include "firmware/protocol/nmea.h"
#include "hal/frame_file/frame_file.h"
#include "tools/zenith/calibration_json.h"
#include "tools/zenith/cli_support.h"

namespace zenith::tools {
namespace {

constexpr double kArcsecPerRad = 180.0 * 3600.0 / std::numbers::pi;

std::vector<char> read_all(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw CommandError(ExitStatus::kUnreadableInput,
                       path + ": cannot open the previous calibration (--previous)");
  }
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::string iso_from_unix_s(std::int64_t unix_s) {
  if (unix_s == 0) return "";
  std::array<char, hal::kIsoUtcCapacity> text{};
  if (hal::format_iso_utc(unix_s * 1'000'000'000, text) != hal::HalError::kNone) return "";
  return text.data();
}

PreviousCalibration from_record(const std::string& path, const std::vector<char>& bytes) {
  const auto parsed = calib::CalibrationParams::parse(
      std::span<const std::byte>(reinterpret_cast<const std::byte*>(bytes.data()), bytes.size()));
  if (!parsed.ok()) {
    throw CommandError(ExitStatus::kUnreadableInput,
                       path + ": not a usable calibration record (" +
                           std::string(calib::to_string(parsed.error())) +
                           "); give the file `zenith calibrate -o` wrote or a --json result");
  }
  PreviousCalibration previous{path, "calibration record", *parsed,
                               iso_from_unix_s(parsed->solved_unix_s)};
  if (!parsed->axis_rms) {
    previous.axis_rms_missing = "not stored in a version-1 record";
  }
  return previous;
}

PreviousCalibration from_json(const std::string& path, const std::vector<char>& bytes) {
  nlohmann::json result;
  try {
    result = nlohmann::json::parse(bytes.begin(), bytes.end());
  } catch (const nlohmann::json::exception& e) {
    throw CommandError(ExitStatus::kUnreadableInput, path + ": not valid JSON: " + e.what());
  }
  if (!result.is_object() || !result.contains("params")) {
    throw CommandError(ExitStatus::kUnreadableInput,
                       path +
                           ": this JSON holds no calibration parameters (a failed run?); give "
                           "a `zenith calibrate --json` result of a solved calibration");
  }
  PreviousCalibration previous{path, "calibrate JSON result", params_from_result(result), ""};
  if (result.contains("observing")) {
    previous.solved_utc = result["observing"].value("utc_last", "");
  }
  return previous;
}

// A saved terminal transcript of $PZEN,CAL,GET: the ACK (origin, sequence, model, stars, RA and
// Dec RMS, parameter count, then x, y and radial RMS) and one $PZEN,CAL,PARAM per parameter in
// the daemon's order a, b, c, d, e, f, k14..k17, k24..k27. Firmware before record version 2
// ended the ACK at the parameter count, with RA and Dec derived from the radial RMS: those are
// not taken as measured. Lines that are not verified sentences are skipped.
PreviousCalibration from_cal_get(const std::string& path, const std::vector<char>& bytes) {
  namespace protocol = firmware::protocol;
  static constexpr std::array<const char*, calib::kCovarianceSize> kOrder = {
      "a", "b", "c", "d", "e", "f", "k14", "k15", "k16", "k17", "k24", "k25", "k26", "k27"};
  std::map<std::string, double> values;
  std::uint32_t sequence = 0, count = 0, model = 0, stars = 0;
  bool have_ack = false;
  std::optional<calib::AxisResidualRms> axis_rms;
  std::optional<double> rms_px;
  std::istringstream lines(std::string(bytes.begin(), bytes.end()));
  for (std::string line; std::getline(lines, line);) {
    // Terminal logs keep the sentence's CR (getline took the LF).
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto begin = line.find('$');
    if (begin == std::string::npos) continue;
    const auto parsed = protocol::parse_sentence(std::string_view(line).substr(begin));
    if (!parsed.ok() || parsed->type != protocol::SentenceType::kPzen) continue;
    const auto& f = parsed->fields;
    if ((f.size() == 9 || f.size() == 12) && f[0] == "ACK" && f[1] == "CAL.GET") {
      have_ack = true;
      values.clear();
      sequence = protocol::parse_unsigned(f[3]).value_or(0);
      model = protocol::parse_unsigned(f[4]).value_or(0);
      stars = protocol::parse_unsigned(f[5]).value_or(0);
      count = protocol::parse_unsigned(f[8]).value_or(0);
      axis_rms.reset();
      rms_px.reset();
      if (f.size() == 12) {
        rms_px = protocol::parse_decimal(f[11]);
        const auto ra = protocol::parse_decimal(f[6]), dec = protocol::parse_decimal(f[7]);
        const auto x = protocol::parse_decimal(f[9]), y = protocol::parse_decimal(f[10]);
        if (ra && dec && x && y) axis_rms = calib::AxisResidualRms{*ra, *dec, *x, *y};
      }
    } else if (have_ack && f.size() == 5 && f[0] == "CAL" && f[1] == "PARAM" &&
               protocol::parse_unsigned(f[2]) == sequence) {
      const auto index = protocol::parse_unsigned(f[3]);
      if (index && *index < kOrder.size()) {
        values[kOrder[*index]] = std::strtod(std::string(f[4]).c_str(), nullptr);
      }
    }
  }
  if (!have_ack || (model != 6 && model != 14) || values.size() != count || count != model) {
    throw CommandError(ExitStatus::kUnreadableInput,
                       path + ": an incomplete $PZEN,CAL,GET transcript (need its ACK and all " +
                           "its CAL,PARAM lines); save the whole answer, or give the record file");
  }
  calib::CalibrationParams c;
  c.model.model = model == 6 ? calib::CalibrationModel::kSixParameter
                             : calib::CalibrationModel::kFourteenParameter;
  const auto fields = parameter_fields(c.model);
  for (std::size_t i = 0; i < fields.size(); ++i) {
    *fields[i] = values[std::string(calib::kParameterNames[i])];
  }
  c.stars_used = stars;
  c.rms_px = rms_px.value_or(0.0);
  c.axis_rms = axis_rms;
  PreviousCalibration previous{
      path, "$PZEN,CAL,GET transcript (sequence " + std::to_string(sequence) + ")", c, ""};
  previous.optics_known = false;
  previous.rms_px_known = rms_px.has_value();
  if (!axis_rms) {
    previous.axis_rms_missing = rms_px ? "not stored in the device's version-1 record"
                                       : "not in this CAL,GET answer (firmware before record "
                                         "version 2 derived RA and Dec from the radial RMS)";
  }
  return previous;
}

nlohmann::json residual_rms_json(const std::optional<calib::AxisResidualRms>& rms) {
  if (!rms) return nullptr;
  return {{"ra_arcsec", rms->ra_arcsec},
          {"dec_arcsec", rms->dec_arcsec},
          {"x_px", rms->x_px},
          {"y_px", rms->y_px}};
}

}  // namespace

calib::CalibrationParams params_from_result(const nlohmann::json& result) {
  calib::CalibrationParams c;
  try {
    const nlohmann::json& p = result.at("params");
    const int model = result.at("model").get<int>();
    c.model.model = model == 6 ? calib::CalibrationModel::kSixParameter
                               : calib::CalibrationModel::kFourteenParameter;
    const auto fields = parameter_fields(c.model);
    for (std::size_t i = 0; i < fields.size(); ++i) {
      *fields[i] = p.value(std::string(calib::kParameterNames[i]), 0.0);
    }
    // Results written before the optics were recorded used the seed's sensor.
    if (result.contains("optics")) {
      const nlohmann::json& o = result["optics"];
      c.optics.focal_length_mm = o.at("focal_length_mm").get<double>();
      c.optics.pixel_pitch_x_mm = o.at("pixel_pitch_x_mm").get<double>();
      c.optics.pixel_pitch_y_mm = o.at("pixel_pitch_y_mm").get<double>();
      c.optics.width_px = o.at("width_px").get<int>();
      c.optics.height_px = o.at("height_px").get<int>();
    }
    c.stars_used = result.value("stars_used", 0u);
    c.rms_px = result.value("residual_rms_radial_px", 0.0);
    if (result.contains("residual_rms_arcsec") && result.contains("residual_rms_px")) {
      const nlohmann::json& arcsec = result["residual_rms_arcsec"];
      const nlohmann::json& px = result["residual_rms_px"];
      c.axis_rms =
          calib::AxisResidualRms{arcsec.at("ra").get<double>(), arcsec.at("dec").get<double>(),
                                 px.at("x").get<double>(), px.at("y").get<double>()};
    }
    c.max_corner_sigma_px = result.value("max_corner_sigma_px", 0.0);
  } catch (const nlohmann::json::exception& e) {
    throw CommandError(ExitStatus::kUnreadableInput,
                       std::string("calibration result: missing or malformed field: ") + e.what());
  }
  return c;
}

PreviousCalibration load_previous_calibration(const std::string& path) {
  const std::vector<char> bytes = read_all(path);
  // The record starts with its magic "ZCAL"; a JSON document with '{' after any white space.
  if (bytes.size() >= 4 && std::string(bytes.data(), 4) == "ZCAL") return from_record(path, bytes);
  for (const char ch : bytes) {
    if (ch == '{') return from_json(path, bytes);
    if (ch != ' ' && ch != '\n' && ch != '\r' && ch != '\t') break;
  }
  if (std::string(bytes.begin(), bytes.end()).find("$PZEN,ACK,CAL.GET") != std::string::npos) {
    return from_cal_get(path, bytes);
  }
  throw CommandError(ExitStatus::kUnreadableInput,
                     path +
                         ": neither a calibration record (ZCAL), a `zenith calibrate --json` "
                         "result nor a $PZEN,CAL,GET transcript");
}

nlohmann::json compare_with_previous(const nlohmann::json& current_result,
                                     const PreviousCalibration& previous) {
  const calib::CalibrationParams current = params_from_result(current_result);
  calib::CalibrationParams before = previous.params;
  // A CAL,GET transcript does not carry the optics: take the ones of this calibration.
  if (!previous.optics_known) before.optics = current.optics;
  const Eigen::Matrix<double, 2, 4> corners = current.optics.corners_centred_px();
  nlohmann::json points = nlohmann::json::array();
  double max_shift_arcsec = 0.0;
  for (int i = 0; i < 5; ++i) {
    const Eigen::Vector2d px = i < 4 ? Eigen::Vector2d(corners.col(i)) : Eigen::Vector2d::Zero();
    const Eigen::Vector3d now = current.base_from_measured(px);
    const Eigen::Vector3d then = before.base_from_measured(px);
    // atan2 of cross and dot: accurate for the sub-arcsecond angles a good re-calibration gives.
    const double shift_arcsec = std::atan2(now.cross(then).norm(), now.dot(then)) * kArcsecPerRad;
    const Eigen::Vector2d shift_px =
        current.reference_from_measured(px) - before.reference_from_measured(px);
    max_shift_arcsec = std::max(max_shift_arcsec, shift_arcsec);
    points.push_back({{"name", i < 4 ? kCornerNames[static_cast<std::size_t>(i)] : "centre"},
                      {"x_px", px.x()},
                      {"y_px", px.y()},
                      {"shift_arcsec", shift_arcsec},
                      {"shift_x_px", shift_px.x()},
                      {"shift_y_px", shift_px.y()}});
  }
  nlohmann::json params = nlohmann::json::array();
  const auto now_values = parameter_values(current.model);
  const auto then_values = parameter_values(before.model);
  for (std::size_t i = 0; i < now_values.size(); ++i) {
    params.push_back({{"name", calib::kParameterNames[i]},
                      {"previous", then_values[i]},
                      {"current", now_values[i]}});
  }
  return {{"path", previous.path},
          {"kind", previous.kind},
          {"model", static_cast<int>(before.model.model)},
          {"stars_used", before.stars_used},
          {"rms_px", previous.rms_px_known ? nlohmann::json(before.rms_px) : nlohmann::json()},
          {"residual_rms", residual_rms_json(before.axis_rms)},
          {"residual_rms_missing", previous.axis_rms_missing},
          {"solved_utc", previous.solved_utc},
          {"same_optics", before.optics == current.optics},
          {"optics_known", previous.optics_known},
          {"points", points},
          {"max_shift_arcsec", max_shift_arcsec},
          {"params", params}};
}

}  // namespace zenith::tools
