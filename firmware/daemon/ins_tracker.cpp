#include "firmware/daemon/ins_tracker.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace zenith::firmware::daemon {
namespace {

constexpr double kSecondsPerDay = 86400.0;
// A star attitude within this many of its own 1-sigma of the INS agrees with it.
constexpr double kStarSigmas = 3.0;

// Rotation vector of a rotation matrix (log map) and back.
Eigen::Vector3d log_rotation(const Eigen::Matrix3d& r) {
  const Eigen::AngleAxisd aa(r);
  return aa.angle() * aa.axis();
}

Eigen::Matrix3d exp_rotation(const Eigen::Vector3d& v) {
  const double angle = v.norm();
  if (angle < 1e-15) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, v / angle).toRotationMatrix();
}

}  // namespace

const char* to_string(InsState state) {
  switch (state) {
    case InsState::kValid:
      return "valid";
    case InsState::kStopped:
      return "stopped";
    case InsState::kLate:
      return "late";
    case InsState::kGap:
      return "gap";
    case InsState::kJump:
      return "jump";
    case InsState::kInvalid:
      return "invalid flag";
    case InsState::kDisagrees:
      return "disagrees with the stars";
  }
  return "unknown";
}

const InsTracker::Sample& InsTracker::sample(std::size_t age) const {
  return samples_[(next_ + kInsSamples - 1 - age) % kInsSamples];
}

double InsTracker::unwrap(double seconds_of_day) const {
  if (count_ == 0) return seconds_of_day;
  const double newest = sample(0).t_s;
  return newest + std::remainder(seconds_of_day - newest, kSecondsPerDay);
}

void InsTracker::add(double stamp_s, const Eigen::Matrix3d& r_base_from_ned, bool valid) {
  Sample s;
  s.t_s = unwrap(stamp_s);
  s.r = r_base_from_ned;
  s.valid = valid;
  if (count_ > 0) {
    const Sample& last = sample(0);
    // A stamp that does not advance is not a sample of a stream in order: dropped.
    if (!(s.t_s > last.t_s)) return;
    if (s.t_s - last.t_s > config_.max_gap_s) {
      s.breaks = Sample::Break::kGap;
    } else if (count_ >= 2 && valid && last.valid && sample(1).valid &&
               last.breaks == Sample::Break::kNone) {
      // The new step against the straight continuation of the last one.
      const Sample& before = sample(1);
      const Eigen::Vector3d step_last = log_rotation(last.r * before.r.transpose());
      const Eigen::Vector3d step_new = log_rotation(s.r * last.r.transpose());
      const double ratio = (s.t_s - last.t_s) / (last.t_s - before.t_s);
      if ((step_new - ratio * step_last).norm() > config_.jump_rad) {
        s.breaks = Sample::Break::kJump;
        jump_hold_ = true;
      }
    }
  }
  samples_[next_] = s;
  next_ = (next_ + 1) % kInsSamples;
  count_ = std::min(count_ + 1, kInsSamples);
}

bool InsTracker::fit_cubic(std::size_t newest_age, std::size_t oldest_age, double t0_s,
                           double half_s, const Eigen::Matrix3d& r_ref,
                           Eigen::Matrix<double, 4, 3>& coefficients) const {
  Eigen::Matrix4d normal = Eigen::Matrix4d::Zero();
  Eigen::Matrix<double, 4, 3> rhs = Eigen::Matrix<double, 4, 3>::Zero();
  for (std::size_t age = newest_age; age <= oldest_age; ++age) {
    const Sample& s = sample(age);
    const double u = (s.t_s - t0_s) / half_s;  // scaled for conditioning
    const Eigen::Vector4d basis(1.0, u, u * u, u * u * u);
    normal += basis * basis.transpose();
    rhs += basis * log_rotation(s.r * r_ref.transpose()).transpose();
  }
  const Eigen::LDLT<Eigen::Matrix4d> solver(normal);
  if (solver.info() != Eigen::Success) return false;
  coefficients = solver.solve(rhs);
  return true;
}

Result<ExposureIns, InsState> InsTracker::fit(double mid_ins_s, double exposure_s) const {
  const double start_s = mid_ins_s - 0.5 * exposure_s;
  const double end_s = mid_ins_s + 0.5 * exposure_s;
  if (count_ == 0) return InsState::kStopped;
  if (sample(0).t_s < end_s) return InsState::kLate;
  // The samples that bracket the exposure, newest to oldest, must be one unbroken, valid run.
  std::size_t newest_in = 0;  // age of the first sample at or after the end
  while (newest_in + 1 < count_ && sample(newest_in + 1).t_s >= end_s) ++newest_in;
  std::size_t oldest_in = newest_in;  // age of the last sample at or before the start
  for (;;) {
    const Sample& s = sample(oldest_in);
    if (!s.valid) return InsState::kInvalid;
    if (s.t_s <= start_s) break;
    if (s.breaks == Sample::Break::kJump) return InsState::kJump;
    if (s.breaks == Sample::Break::kGap) return InsState::kGap;
    if (oldest_in + 1 >= count_) return InsState::kGap;  // the ring does not reach the start
    ++oldest_in;
  }
  // Widen the run within the fit window while it stays unbroken and valid.
  const double half_s = std::max(config_.fit_half_s, 0.5 * exposure_s + 0.1);
  std::size_t first = oldest_in;  // oldest age in the fit
  while (first + 1 < count_ && sample(first).breaks == Sample::Break::kNone &&
         sample(first + 1).valid && sample(first + 1).t_s >= mid_ins_s - half_s) {
    ++first;
  }
  std::size_t last = newest_in;  // newest age in the fit
  while (last > 0 && sample(last - 1).breaks == Sample::Break::kNone && sample(last - 1).valid &&
         sample(last - 1).t_s <= mid_ins_s + half_s) {
    --last;
  }
  const std::size_t n = first - last + 1;
  if (n < config_.min_fit_samples) return InsState::kGap;

  // A cubic in time of the rotation vectors from the sample nearest mid-exposure: the fit
  // filters the noise, its derivative is the rate, and it spans a gap-free stretch only.
  std::size_t ref = last;
  for (std::size_t age = last; age <= first; ++age) {
    if (std::abs(sample(age).t_s - mid_ins_s) < std::abs(sample(ref).t_s - mid_ins_s)) ref = age;
  }
  const Eigen::Matrix3d r_ref = sample(ref).r;
  Eigen::Matrix<double, 4, 3> c;
  if (!fit_cubic(last, first, mid_ins_s, half_s, r_ref, c)) return InsState::kGap;
  auto at = [&](double t_s) {
    const double u = (t_s - mid_ins_s) / half_s;
    const Eigen::Vector3d v = c.row(0).transpose() + u * c.row(1).transpose() +
                              u * u * c.row(2).transpose() + u * u * u * c.row(3).transpose();
    return Eigen::Matrix3d(exp_rotation(v) * r_ref);
  };
  ExposureIns ins;
  ins.r_base_from_ned_start = at(start_s);
  ins.r_base_from_ned_mid = at(mid_ins_s);
  ins.r_base_from_ned_end = at(end_s);
  // R(t) = exp([v(t)]) R_ref and dR/dt = -[w] R: w = -dv/dt (v is small at mid-exposure).
  ins.rate_base_rad_per_s = -c.row(1).transpose() / half_s;
  ins.rate_change_base_rad_per_s2 = -2.0 * c.row(2).transpose() / (half_s * half_s);
  ins.samples = n;
  return ins;
}

Eigen::Vector3d RatePrediction::rate_base_rad_per_s(double ins_s) const {
  const double u = (ins_s - origin_ins_s) / half_s;
  // w = -dv/dt, as in fit(): the rotation vector stays small over a planning horizon.
  return -(coefficients.row(1).transpose() + 2.0 * u * coefficients.row(2).transpose() +
           3.0 * u * u * coefficients.row(3).transpose()) /
         half_s;
}

Result<RatePrediction, InsState> InsTracker::predict_rate(double span_s) const {
  if (count_ == 0) return InsState::kStopped;
  if (jump_hold_) return InsState::kJump;
  if (disagree_hold_) return InsState::kDisagrees;
  const Sample& newest = sample(0);
  if (!newest.valid) return InsState::kInvalid;
  std::size_t oldest = 0;
  while (oldest + 1 < count_ && sample(oldest).breaks == Sample::Break::kNone &&
         sample(oldest + 1).t_s >= newest.t_s - span_s) {
    if (!sample(oldest + 1).valid) return InsState::kInvalid;
    ++oldest;
  }
  if (oldest + 1 < config_.min_fit_samples) return InsState::kGap;
  RatePrediction p;
  p.origin_ins_s = newest.t_s;
  p.half_s = std::max(newest.t_s - sample(oldest).t_s, 1e-3);
  if (!fit_cubic(0, oldest, p.origin_ins_s, p.half_s, newest.r, p.coefficients)) {
    return InsState::kGap;
  }
  return p;
}

Result<ExposureIns, InsState> InsTracker::exposure(double mid_s, double exposure_s) {
  if (count_ == 0) {
    state_ = InsState::kStopped;
    return state_;
  }
  const double mid_ins_s = unwrap(mid_s + offset_.offset_s);
  last_lead_s_ = sample(0).t_s - (mid_ins_s + 0.5 * exposure_s);
  if (sample(0).t_s < mid_ins_s - config_.stop_after_s) {
    state_ = InsState::kStopped;
    return state_;
  }
  const auto fitted = fit(mid_ins_s, exposure_s);
  if (!fitted.ok()) {
    state_ = fitted.error();
    return state_;
  }
  if (jump_hold_ || disagree_hold_) {
    state_ = jump_hold_ ? InsState::kJump : InsState::kDisagrees;
    return state_;
  }
  state_ = InsState::kValid;
  streamed_ = true;
  return *fitted;
}

void InsTracker::observe_stars(const Eigen::Matrix3d& r_star_base_from_ned,
                               const Eigen::Vector3d& sigma_xyz_rad, const ExposureIns& ins) {
  const Eigen::Vector3d e =
      log_rotation(r_star_base_from_ned * ins.r_base_from_ned_mid.transpose());
  const Eigen::Vector3d& w = ins.rate_base_rad_per_s;
  // e = b + w (offset_used - c) for the misalignment b and the true offset c.
  Eigen::Vector3d predicted = Eigen::Vector3d::Zero();
  double offset_uncertainty_s = config_.max_unknown_offset_s;
  if (offset_.estimated) {
    predicted = offset_.misalignment_rad + w * (offset_.offset_s - offset_.estimate_s);
    offset_uncertainty_s = std::min(offset_uncertainty_s, 3.0 * offset_.sigma_s);
  }
  last_disagreement_rad_ = (e - predicted).norm();
  // The star attitude's own error counts too: at sea a frame of 6-15 streaked stars is valid with
  // an about-boresight sigma up to 60" (--max-boresight-sigma), and on the sea state 4 voyage one
  // 0.060 deg off an INS that was right put the INS in disagreement for the remaining 44 minutes.
  const double limit_rad = config_.max_disagreement_rad + w.norm() * offset_uncertainty_s +
                           kStarSigmas * sigma_xyz_rad.norm();
  if (last_disagreement_rad_ > limit_rad) {
    disagree_hold_ = true;
    state_ = InsState::kDisagrees;
    return;
  }
  disagree_hold_ = false;
  jump_hold_ = false;
  OffsetFrame& f = frames_[frame_next_];
  f.y = e - w * offset_.offset_s;
  f.w = w;
  for (int axis = 0; axis < 3; ++axis) {
    const double sigma2 =
        sigma_xyz_rad(axis) * sigma_xyz_rad(axis) + config_.ins_sigma_rad * config_.ins_sigma_rad;
    f.weight(axis) = 1.0 / sigma2;
  }
  frame_next_ = (frame_next_ + 1) % kOffsetFrames;
  frame_count_ = std::min(frame_count_ + 1, kOffsetFrames);
  fit_offset();
}

void InsTracker::observe_stars_gyro_free(double mid_s, const Eigen::Matrix3d& r_star_base_from_ned,
                                         const Eigen::Vector3d& sigma_xyz_rad) {
  if (!jump_hold_ && !disagree_hold_) return;
  if (count_ == 0) return;
  // The exposure's INS as exposure() would give it without the hold; agreement ends the hold.
  const auto fitted = fit(unwrap(mid_s + offset_.offset_s), 0.0);
  if (!fitted.ok()) return;
  const Eigen::Vector3d e =
      log_rotation(r_star_base_from_ned * fitted->r_base_from_ned_mid.transpose());
  const Eigen::Vector3d predicted =
      offset_.estimated ? offset_.misalignment_rad : Eigen::Vector3d::Zero();
  const double offset_uncertainty_s =
      offset_.estimated ? std::min(config_.max_unknown_offset_s, 3.0 * offset_.sigma_s)
                        : config_.max_unknown_offset_s;
  last_disagreement_rad_ = (e - predicted).norm();
  const double limit_rad = config_.max_disagreement_rad +
                           fitted->rate_base_rad_per_s.norm() * offset_uncertainty_s +
                           kStarSigmas * sigma_xyz_rad.norm();
  if (last_disagreement_rad_ <= limit_rad) {
    jump_hold_ = false;
    disagree_hold_ = false;
  }
}

void InsTracker::fit_offset() {
  // Least squares of y = b - w c over the frames: the misalignment b (3) and the offset c.
  Eigen::Matrix4d normal = Eigen::Matrix4d::Zero();
  Eigen::Vector4d rhs = Eigen::Vector4d::Zero();
  for (std::size_t k = 0; k < frame_count_; ++k) {
    const OffsetFrame& f = frames_[k];
    for (int axis = 0; axis < 3; ++axis) {
      Eigen::Vector4d row = Eigen::Vector4d::Zero();
      row(axis) = 1.0;
      row(3) = -f.w(axis);
      normal += f.weight(axis) * row * row.transpose();
      rhs += f.weight(axis) * row * f.y(axis);
    }
  }
  offset_.frames = frame_count_;
  if (frame_count_ < config_.min_offset_frames) return;
  const Eigen::LDLT<Eigen::Matrix4d> solver(normal);
  if (solver.info() != Eigen::Success) return;
  const Eigen::Vector4d p = solver.solve(rhs);
  // The stated sigmas scaled up when the residuals say they are too small.
  double chi2 = 0.0;
  for (std::size_t k = 0; k < frame_count_; ++k) {
    const OffsetFrame& f = frames_[k];
    const Eigen::Vector3d r = f.y - p.head<3>() + f.w * p(3);
    chi2 += r.cwiseAbs2().dot(f.weight);
  }
  const double dof = static_cast<double>(3 * frame_count_) - 4.0;
  const double scale = std::max(1.0, chi2 / dof);
  const Eigen::Vector4d unit_c(0.0, 0.0, 0.0, 1.0);
  const double variance_c = unit_c.dot(solver.solve(unit_c)) * scale;
  if (!(variance_c > 0.0) || !std::isfinite(variance_c)) return;
  offset_.estimated = true;
  offset_.estimate_s = p(3);
  offset_.sigma_s = std::sqrt(variance_c);
  offset_.misalignment_rad = p.head<3>();
  if (offset_.sigma_s <= config_.apply_offset_sigma_s && std::abs(p(3)) <= config_.max_offset_s) {
    offset_.offset_s = p(3);
    offset_.applied = true;
  }
}

}  // namespace zenith::firmware::daemon
