#include "calib/calibration.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "calib/projection.h"

namespace zenith::calib {
namespace {

constexpr double kRadToArcsec = 180.0 * 3600.0 / std::numbers::pi;
constexpr double kRadToDeg = 180.0 / std::numbers::pi;
constexpr double kMadToSigma = 1.4826;  // sigma of a normal distribution per unit MAD

// Regressors of the models in the scaled coordinates u = x / s, v = y / s: shared columns
// x, y, 1, x^2, x y, y^2, then x (x^2 + y^2) for the x axis and y (x^2 + y^2) for the y axis.
SystemLayout layout_of(CalibrationModel model) {
  SystemLayout layout;
  layout.shared_columns = model == CalibrationModel::kSixParameter ? 3 : 6;
  layout.axis_columns = model == CalibrationModel::kFourteenParameter;
  return layout;
}

// Shared regressors and the two axis columns at (u, v).
struct Regressors {
  std::array<double, 6> shared;
  double axis_x;
  double axis_y;
};
Regressors regressors_at(double u, double v) {
  const double r2 = u * u + v * v;
  return {{u, v, 1.0, u * u, u * v, v * v}, u * r2, v * r2};
}

// Degree in x, y of the regressor of each per-axis unknown (for un-scaling to seed units).
constexpr std::array<int, kMaxAxisUnknowns> kDegree = {1, 1, 0, 2, 2, 2, 3};

// scale^-degree of each unknown: a scaled coefficient times this is in the seed's units.
std::array<double, kMaxAxisUnknowns> unscale_factors(double scale_px) {
  std::array<double, kMaxAxisUnknowns> factors{};
  for (int j = 0; j < kMaxAxisUnknowns; ++j) factors[j] = std::pow(scale_px, -kDegree[j]);
  return factors;
}

// Per-axis regressor vector phi(u, v) of the model (length = unknowns per axis).
AxisVector axis_regressors(const SystemLayout& layout, double u, double v, bool y_axis) {
  const Regressors r = regressors_at(u, v);
  AxisVector phi(layout.unknowns_per_axis());
  for (int j = 0; j < layout.shared_columns; ++j) phi(j) = r.shared[j];
  if (layout.axis_columns) phi(layout.shared_columns) = y_axis ? r.axis_y : r.axis_x;
  return phi;
}

double median_in_place(std::span<double> values) {
  const std::size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid), values.end());
  const double upper = values[mid];
  if (values.size() % 2 == 1) return upper;
  const double lower = *std::max_element(values.begin(), values.begin() + mid);
  return 0.5 * (lower + upper);
}

// Robust centre and sigma (1.4826 MAD) of `values`, which it reorders.
struct RobustScale {
  double centre;
  double sigma;
};
RobustScale robust_scale(std::span<double> values) {
  const double centre = median_in_place(values);
  for (double& v : values) v = std::abs(v - centre);
  return {centre, kMadToSigma * median_in_place(values)};
}

ModelParams params_from_fits(CalibrationModel model, const AxisFit& fit_x, const AxisFit& fit_y,
                             double scale_px) {
  std::array<double, kMaxAxisUnknowns> bx{}, by{};
  const int p = static_cast<int>(fit_x.coefficients.size());
  const std::array<double, kMaxAxisUnknowns> unscale = unscale_factors(scale_px);
  for (int j = 0; j < p; ++j) {
    bx[j] = fit_x.coefficients(j) * unscale[j];
    by[j] = fit_y.coefficients(j) * unscale[j];
  }
  ModelParams params;
  params.model = model;
  params.a = bx[0], params.b = bx[1], params.c = bx[2];
  params.d = by[0], params.e = by[1], params.f = by[2];
  if (model == CalibrationModel::kFourteenParameter) {
    params.k14 = bx[3], params.k15 = bx[4], params.k16 = bx[5], params.k17 = bx[6];
    params.k24 = by[3], params.k25 = by[4], params.k26 = by[5], params.k27 = by[6];
  }
  return params;
}

Status<CalibError> validate(std::span<const StarObservation> stars,
                            std::span<const FrameObservation> frames, const SolveOptions& options) {
  if (stars.size() > kMaxCalibrationStars) return CalibError::kTooManyStars;
  if (stars.size() < min_stars(options.model)) return CalibError::kTooFewStars;
  if (frames.empty() || frames.size() > kMaxCalibrationFrames || !options.optics.valid()) {
    return CalibError::kInvalidInput;
  }
  for (const FrameObservation& frame : frames) {
    if (!frame.r_base_from_ned.allFinite()) return CalibError::kNonFiniteInput;
    if (frame.r_eq_from_ned && !frame.r_eq_from_ned->allFinite()) {
      return CalibError::kNonFiniteInput;
    }
  }
  for (const StarObservation& star : stars) {
    if (!star.measured_px.allFinite() || !star.dir_ned.allFinite() || !std::isfinite(star.weight)) {
      return CalibError::kNonFiniteInput;
    }
    if (!(star.weight > 0.0) || star.frame_index >= frames.size() || !(star.dir_ned.norm() > 0.0)) {
      return CalibError::kInvalidInput;
    }
  }
  return Status<CalibError>::success();
}

// The same (frame, id) or the same (frame, centroid) twice; sorts `order` twice, O(n log n).
bool has_duplicates(std::span<const StarObservation> stars, std::span<std::uint32_t> order) {
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<std::uint32_t>(i);
  const auto by_id = [&](std::uint32_t l, std::uint32_t r) {
    const StarObservation &a = stars[l], &b = stars[r];
    return a.frame_index != b.frame_index ? a.frame_index < b.frame_index : a.star_id < b.star_id;
  };
  std::sort(order.begin(), order.end(), by_id);
  for (std::size_t i = 1; i < order.size(); ++i) {
    if (!by_id(order[i - 1], order[i])) return true;
  }
  const auto by_centroid = [&](std::uint32_t l, std::uint32_t r) {
    const StarObservation &a = stars[l], &b = stars[r];
    if (a.frame_index != b.frame_index) return a.frame_index < b.frame_index;
    if (a.measured_px.x() != b.measured_px.x()) return a.measured_px.x() < b.measured_px.x();
    return a.measured_px.y() < b.measured_px.y();
  };
  std::sort(order.begin(), order.end(), by_centroid);
  for (std::size_t i = 1; i < order.size(); ++i) {
    if (!by_centroid(order[i - 1], order[i])) return true;
  }
  return false;
}

// The frame in which a frame's residual angles are reported: apparent equatorial of date with
// r_eq_from_ned (angles RA, Dec); otherwise east, north, up about the base normal in ned
// (angles east and north of the normal).
Eigen::Matrix3d r_report_from_ned(const FrameObservation& frame) {
  if (frame.r_eq_from_ned) return *frame.r_eq_from_ned;
  const Eigen::Vector3d up_ned = frame.r_base_from_ned.transpose() * Eigen::Vector3d(0, 0, -1);
  const Eigen::Vector3d north = (Eigen::Vector3d::UnitX() - up_ned.x() * up_ned).normalized();
  Eigen::Matrix3d r;
  r.row(0) = up_ned.cross(north).transpose();
  r.row(1) = north.transpose();
  r.row(2) = up_ned.transpose();
  return r;
}

// The two reported angles (rad) of a unit direction already in the report frame.
Eigen::Vector2d report_angles(const Eigen::Vector3d& dir, bool equatorial) {
  if (equatorial) return {std::atan2(dir.y(), dir.x()), std::asin(std::clamp(dir.z(), -1.0, 1.0))};
  return {std::atan2(dir.x(), dir.z()), std::atan2(dir.y(), dir.z())};
}

double wrap_pi(double angle_rad) { return std::remainder(angle_rad, 2.0 * std::numbers::pi); }

void accumulate(ErrorStatistics& stats, double value) {
  stats.rms += value * value;
  stats.mean_abs += std::abs(value);
  stats.max_abs = std::max(stats.max_abs, std::abs(value));
}
void finish(ErrorStatistics& stats, std::size_t count) {
  if (count == 0) return;
  stats.rms = std::sqrt(stats.rms / static_cast<double>(count));
  stats.mean_abs /= static_cast<double>(count);
}

}  // namespace

std::size_t min_stars(CalibrationModel model) {
  return model == CalibrationModel::kSixParameter ? kMinStarsSixParameter
                                                  : kMinStarsFourteenParameter;
}

std::string_view to_string(InvalidReason reason) {
  switch (reason) {
    case InvalidReason::kTooFewStars:
      return "fewer kept stars than the limit for the model";
    case InvalidReason::kRmsTooHigh:
      return "residual RMS above the limit";
    case InvalidReason::kRotationTooLarge:
      return "axis rotation |theta| above the limit";
    case InvalidReason::kScaleOff:
      return "axis scale m or n off by more than the limit";
    case InvalidReason::kCornerUncertain:
      return "predicted corner uncertainty above the limit";
    case InvalidReason::kTooManyRejected:
      return "too many stars rejected as outliers";
  }
  return "unknown reason";
}

Eigen::Vector2d CalibrationSolution::predicted_sigma_px(const Eigen::Vector2d& measured_px) const {
  const SystemLayout layout = layout_of(params.model);
  const double u = measured_px.x() / scale_px, v = measured_px.y() / scale_px;
  const AxisVector phi_x = axis_regressors(layout, u, v, false);
  const AxisVector phi_y = axis_regressors(layout, u, v, true);
  return {quality.sigma_x_px * (r_inverse_x.transpose() * phi_x).norm(),
          quality.sigma_y_px * (r_inverse_y.transpose() * phi_y).norm()};
}

Status<CalibError> solve_calibration(std::span<const StarObservation> stars,
                                     std::span<const FrameObservation> frames,
                                     const SolveOptions& options, CalibrationWorkspace& ws,
                                     CalibrationSolution& solution) {
  if (const auto valid = validate(stars, frames, options); !valid) return valid;
  const std::size_t n = stars.size();
  if (has_duplicates(stars, std::span(ws.order).first(n))) return CalibError::kDuplicateStar;

  for (std::size_t i = 0; i < n; ++i) {
    const auto reference = reference_from_ned(
        stars[i].dir_ned, frames[stars[i].frame_index].r_base_from_ned, options.optics);
    if (!reference) return reference.error();
    ws.reference_px[i] = *reference;
    ws.active[i] = true;
  }
  double weight_sum = 0.0;
  for (const StarObservation& star : stars) weight_sum += star.weight;
  const double mean_weight = weight_sum / static_cast<double>(n);

  const SystemLayout layout = layout_of(options.model);
  const int p = layout.unknowns_per_axis();
  // One scale for both axes keeps the radial terms single columns; half the larger frame side
  // puts the frame in [-1, 1].
  const double scale_px = 0.5 * std::max(options.optics.width_px, options.optics.height_px);
  const std::size_t minimum = min_stars(options.model);

  AxisFit fit_x, fit_y;
  std::size_t active_count = n;
  int rejection_passes = 0;
  for (int pass = 0;; ++pass) {
    Eigen::Map<Eigen::MatrixXd> system =
        ws.system.view(static_cast<int>(active_count), layout.total_columns());
    Eigen::Index row = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (!ws.active[i]) continue;
      const StarObservation& star = stars[i];
      const double root_w = std::sqrt(star.weight / mean_weight);
      const Regressors r =
          regressors_at(star.measured_px.x() / scale_px, star.measured_px.y() / scale_px);
      for (int j = 0; j < layout.shared_columns; ++j) system(row, j) = root_w * r.shared[j];
      if (layout.axis_columns) {
        system(row, layout.shared_columns) = root_w * r.axis_x;
        system(row, layout.shared_columns + 1) = root_w * r.axis_y;
      }
      const Eigen::Vector2d offset = ws.reference_px[i] - star.measured_px;
      system(row, layout.rhs_x_column()) = root_w * offset.x();
      system(row, layout.rhs_y_column()) = root_w * offset.y();
      ++row;
    }
    if (const auto solved =
            solve_two_axis_qr(system, layout, options.max_condition_number, fit_x, fit_y);
        !solved) {
      return solved;
    }
    solution.params = params_from_fits(options.model, fit_x, fit_y, scale_px);
    if (pass >= options.max_rejection_passes) break;

    // Standardised residuals r sqrt(w) / sqrt(1 - h), h the star's leverage: raw residuals of
    // well-constrained stars (frame corners) are smaller than the noise, so without this the
    // rejection would trim good low-leverage stars and shrink the noise estimate.
    std::size_t k = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (!ws.active[i]) continue;
      const StarObservation& star = stars[i];
      const Eigen::Vector2d residual =
          reference_from_measured(solution.params, star.measured_px) - ws.reference_px[i];
      const double w = star.weight / mean_weight;
      const double u = star.measured_px.x() / scale_px, v = star.measured_px.y() / scale_px;
      const double h_x =
          w * (fit_x.r_inverse.transpose() * axis_regressors(layout, u, v, false)).squaredNorm();
      const double h_y =
          w * (fit_y.r_inverse.transpose() * axis_regressors(layout, u, v, true)).squaredNorm();
      // A star with leverage 1 fixes its own fit and cannot be tested: standardised to 0.
      constexpr double kMaxLeverage = 1.0 - 1e-9;
      ws.scratch_x[k] = h_x < kMaxLeverage ? residual.x() * std::sqrt(w / (1.0 - h_x)) : 0.0;
      ws.scratch_y[k] = h_y < kMaxLeverage ? residual.y() * std::sqrt(w / (1.0 - h_y)) : 0.0;
      ws.order[i] = static_cast<std::uint32_t>(k);
      ++k;
    }
    // Robust scale from copies (robust_scale reorders), then test each star's own value.
    std::copy_n(ws.scratch_x.begin(), k, ws.scratch_x.begin() + static_cast<std::ptrdiff_t>(k));
    std::copy_n(ws.scratch_y.begin(), k, ws.scratch_y.begin() + static_cast<std::ptrdiff_t>(k));
    const RobustScale rx = robust_scale(std::span(ws.scratch_x).subspan(k, k));
    const RobustScale ry = robust_scale(std::span(ws.scratch_y).subspan(k, k));
    const double limit_x = options.rejection_sigma * std::max(rx.sigma, options.rejection_floor_px);
    const double limit_y = options.rejection_sigma * std::max(ry.sigma, options.rejection_floor_px);
    std::size_t rejected = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (!ws.active[i]) continue;
      const std::size_t j = ws.order[i];
      // Marked in `order` first: a pass that would leave too few stars is not applied.
      const bool outlier = std::abs(ws.scratch_x[j] - rx.centre) > limit_x ||
                           std::abs(ws.scratch_y[j] - ry.centre) > limit_y;
      ws.order[i] = outlier ? 1u : 0u;
      rejected += outlier ? 1 : 0;
    }
    if (rejected == 0 || active_count - rejected < minimum) break;
    for (std::size_t i = 0; i < n; ++i) {
      if (ws.active[i] && ws.order[i] == 1u) ws.active[i] = false;
    }
    active_count -= rejected;
    ++rejection_passes;
  }

  // Quality report.
  QualityReport& q = solution.quality;
  q = QualityReport{};
  q.stars_total = n;
  q.stars_used = active_count;
  q.stars_rejected = n - active_count;
  q.frames = frames.size();
  q.rejection_passes = rejection_passes;
  q.equatorial = std::all_of(frames.begin(), frames.end(), [](const FrameObservation& frame) {
    return frame.r_eq_from_ned.has_value();
  });
  const double dof = static_cast<double>(active_count) - p;
  q.sigma_x_px = std::sqrt(fit_x.residual_sum_squares / dof);
  q.sigma_y_px = std::sqrt(fit_y.residual_sum_squares / dof);
  q.condition_number = std::max(fit_x.condition_number, fit_y.condition_number);
  solution.axes = decompose(solution.params);
  solution.scale_px = scale_px;
  solution.r_inverse_x = fit_x.r_inverse;
  solution.r_inverse_y = fit_y.r_inverse;

  for (std::size_t f = 0; f < frames.size(); ++f) {
    ws.r_report_from_ned[f] = r_report_from_ned(frames[f]);
    ws.r_report_from_base[f] = ws.r_report_from_ned[f] * frames[f].r_base_from_ned.transpose();
  }
  solution.residuals.clear();
  double radial_sum = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const StarObservation& star = stars[i];
    const bool equatorial = frames[star.frame_index].r_eq_from_ned.has_value();
    StarResidual r;
    r.frame_index = star.frame_index;
    r.star_id = star.star_id;
    r.rejected = !ws.active[i];
    r.measured_px = star.measured_px;
    r.reference_px = ws.reference_px[i];
    const Eigen::Vector2d calibrated_px =
        reference_from_measured(solution.params, star.measured_px);
    r.residual_px = calibrated_px - ws.reference_px[i];
    const Eigen::Vector2d angles_b =
        report_angles(ws.r_report_from_base[star.frame_index] *
                          base_from_reference(calibrated_px, options.optics),
                      equatorial);
    const Eigen::Vector2d angles = report_angles(
        ws.r_report_from_ned[star.frame_index] * star.dir_ned.normalized(), equatorial);
    r.alpha_b_deg = angles_b.x() * kRadToDeg;
    r.alpha_deg = angles.x() * kRadToDeg;
    r.delta_b_deg = angles_b.y() * kRadToDeg;
    r.delta_deg = angles.y() * kRadToDeg;
    r.d_alpha_arcsec = wrap_pi(angles_b.x() - angles.x()) * kRadToArcsec;
    r.d_delta_arcsec = (angles.y() - angles_b.y()) * kRadToArcsec;
    if (!r.rejected) {
      accumulate(q.x_px, r.residual_px.x());
      accumulate(q.y_px, r.residual_px.y());
      accumulate(q.d_alpha_arcsec, r.d_alpha_arcsec);
      accumulate(q.d_delta_arcsec, r.d_delta_arcsec);
      radial_sum += r.residual_px.squaredNorm();
    }
    // Capacity equals kMaxCalibrationStars, which validate() enforced.
    (void)solution.residuals.push_back(r);
  }
  finish(q.x_px, active_count);
  finish(q.y_px, active_count);
  finish(q.d_alpha_arcsec, active_count);
  finish(q.d_delta_arcsec, active_count);
  q.rms_px = std::sqrt(radial_sum / static_cast<double>(active_count));

  // Covariance in seed units: parameter j of an axis is its scaled coefficient / s^degree.
  const std::array<double, kMaxAxisUnknowns> unscale = unscale_factors(scale_px);
  for (int axis = 0; axis < 2; ++axis) {
    const AxisMatrix& r_inverse = axis == 0 ? fit_x.r_inverse : fit_y.r_inverse;
    const double sigma = axis == 0 ? q.sigma_x_px : q.sigma_y_px;
    const AxisMatrix cov = sigma * sigma * r_inverse * r_inverse.transpose();
    for (int i = 0; i < p; ++i) {
      for (int j = 0; j < p; ++j) {
        q.covariance(axis * kMaxAxisUnknowns + i, axis * kMaxAxisUnknowns + j) =
            cov(i, j) * unscale[i] * unscale[j];
      }
    }
  }
  const Eigen::Matrix<double, 2, 4> corners = options.optics.corners_centred_px();
  for (int c = 0; c < 4; ++c) {
    const double u = corners(0, c) / scale_px, v = corners(1, c) / scale_px;
    const double dilution_x =
        (fit_x.r_inverse.transpose() * axis_regressors(layout, u, v, false)).norm();
    const double dilution_y =
        (fit_y.r_inverse.transpose() * axis_regressors(layout, u, v, true)).norm();
    q.corner_dilution = std::max({q.corner_dilution, dilution_x, dilution_y});
    q.corner_sigma_px[c] = {q.sigma_x_px * dilution_x, q.sigma_y_px * dilution_y};
    q.max_corner_sigma_px = std::max(q.max_corner_sigma_px, q.corner_sigma_px[c].norm());
  }
  const double max_dilution = options.model == CalibrationModel::kSixParameter
                                  ? options.max_corner_dilution_six_parameter
                                  : options.max_corner_dilution_fourteen_parameter;
  if (!(q.corner_dilution <= max_dilution)) return CalibError::kIllConditioned;

  // Verdict.
  const ValidityLimits& limits = options.limits;
  const auto flag = [&q](InvalidReason reason) {
    q.invalid_reasons |= static_cast<std::uint32_t>(reason);
  };
  const std::size_t min_trusted = options.model == CalibrationModel::kSixParameter
                                      ? limits.min_stars_six_parameter
                                      : limits.min_stars_fourteen_parameter;
  if (active_count < min_trusted) flag(InvalidReason::kTooFewStars);
  if (!(q.rms_px <= limits.max_rms_px)) flag(InvalidReason::kRmsTooHigh);
  const double max_theta_rad = limits.max_theta_deg / kRadToDeg;
  if (!(std::abs(solution.axes.theta1_rad) <= max_theta_rad) ||
      !(std::abs(solution.axes.theta2_rad) <= max_theta_rad)) {
    flag(InvalidReason::kRotationTooLarge);
  }
  if (!(std::abs(solution.axes.m - 1.0) <= limits.max_scale_error) ||
      !(std::abs(solution.axes.n - 1.0) <= limits.max_scale_error)) {
    flag(InvalidReason::kScaleOff);
  }
  if (!(q.max_corner_sigma_px <= limits.max_corner_sigma_px)) {
    flag(InvalidReason::kCornerUncertain);
  }
  if (!(static_cast<double>(q.stars_rejected) <=
        limits.max_rejected_fraction * static_cast<double>(n))) {
    flag(InvalidReason::kTooManyRejected);
  }
  return Status<CalibError>::success();
}

}  // namespace zenith::calib
