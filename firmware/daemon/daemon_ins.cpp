// The daemon's hooks into the INS stream (InsTracker): kept out of daemon.cpp so that the INS
// logic stays in one place.
#include <cmath>
#include <cstdio>
#include <numbers>

#include "calib/frames.h"
#include "firmware/daemon/daemon.h"
#include "firmware/daemon/daemon_log.h"
#include "firmware/protocol/ins_report.h"

namespace zenith::firmware::daemon {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
// A change of the applied clock offset worth a log line.
constexpr double kOffsetLogStepS = 0.001;

}  // namespace

void Daemon::add_pashr(const protocol::PashrSentence& pashr) {
  const Eigen::Matrix3d r = calib::r_base_from_ned(
      {pashr.heading_deg * kDeg, pashr.pitch_deg * kDeg, pashr.roll_deg * kDeg});
  // ins_status 0: the INS is not aligned. Its attitude is kept out of everything but the
  // tracker, which marks the stream invalid.
  const bool valid = pashr.ins_status.value_or(1) != 0;
  ins_tracker_.add(pashr.utc_time.seconds_of_day(), r, valid);
  if (valid) add_ins(r, pashr.utc_time.seconds_of_day());
}

void Daemon::ins_for_frame(const hal::FrameView& frame, double utc_seconds_of_day,
                           FrameContext& context) {
  // frame_ins_ was cleared when the frame came in (process_frame).
  if (!ins_tracker_.seen()) return;
  const auto ins = ins_tracker_.exposure(utc_seconds_of_day, frame.exposure_us * 1e-6);
  const InsState state = ins_tracker_.state();
  // Logged once a stream has been in use (a sparse INS is never "faulted").
  if (ins_tracker_.streamed() && (!ins_logged_ || state != logged_ins_state_)) {
    if (state == InsState::kValid) {
      std::fprintf(stderr, "zenithd: INS valid: exposures timed and rated by the INS\n");
    } else {
      std::fprintf(stderr,
                   "zenithd: INS %s (lead %.0f ms): running gyro-free, ATT status 5; no INS "
                   "attitude used for calibration\n",
                   to_string(state), ins_tracker_.last_lead_s() * 1e3);
    }
    logged_ins_state_ = state;
    ins_logged_ = true;
  }
  if (!ins.ok()) return;
  frame_ins_ = *ins;
  // The INS rate shapes the streak search only once the INS clock's offset is known: on the
  // voyage (sea state 4) an INS 40 ms late and not yet corrected put streaked attitudes' tilt
  // 19" off, beyond their protection levels, against 5" with the offset known. Until then a
  // streaked frame takes its rate from its own streaks (--gyro-free-streaks) or is centroided
  // as round stars.
  if (ins_tracker_.clock_offset().applied) {
    context.rate_base_rad_per_s = ins->rate_base_rad_per_s;
    context.rate_change_base_rad_per_s2 = ins->rate_change_base_rad_per_s2;
  }
  if (session_.kind() != protocol::CalibrationKind::kFactory) {
    context.r_base_from_ned = ins->r_base_from_ned_mid;
  }
}

void Daemon::ins_after_attitude(const AttitudeEstimate& attitude, protocol::AttitudeReport& out) {
  // Only a calibrated attitude is the base's: the camera's (status 1) is off by the mounting.
  if (!ins_tracker_.seen() || !calibrated_) return;
  const Eigen::Vector3d sigma_xyz = attitude.covariance_base_rad2.diagonal().cwiseSqrt();
  if (frame_ins_) {
    ins_tracker_.observe_stars(attitude.r_base_from_ned, sigma_xyz, *frame_ins_);
    if (ins_tracker_.state() != InsState::kValid) {
      std::fprintf(stderr, "zenithd: INS %s: %.3f deg from the star attitude\n",
                   to_string(ins_tracker_.state()), ins_tracker_.last_disagreement_rad() / kDeg);
      logged_ins_state_ = ins_tracker_.state();
      frame_ins_.reset();
    }
  } else {
    ins_tracker_.observe_stars_gyro_free(out.utc_seconds_of_day, attitude.r_base_from_ned,
                                         sigma_xyz);
  }
  if (!frame_ins_ && ins_tracker_.streamed() && out.status == protocol::AttitudeStatus::kBase) {
    out.status = protocol::AttitudeStatus::kBaseGyroFree;
  }
  const ClockOffsetEstimate& offset = ins_tracker_.clock_offset();
  if (offset.applied &&
      (!offset_logged_ || std::abs(offset.offset_s - logged_offset_s_) >= kOffsetLogStepS)) {
    std::fprintf(stderr,
                 "zenithd: INS clock offset %.1f ms (1-sigma %.2f ms, %zu frames) applied\n",
                 offset.offset_s * 1e3, offset.sigma_s * 1e3, offset.frames);
    logged_offset_s_ = offset.offset_s;
    offset_logged_ = true;
  }
}

void Daemon::free_run_exposures() {
  if (!exposure_planned_) return;
  exposure_planned_ = false;
  camera_.set_exposure_us(
      static_cast<std::uint32_t>(std::lround(config_.exposure_plan.nominal_exposure_s * 1e6)));
  log_event("exposures: free-running at %.0f ms (no valid INS to time them)",
            config_.exposure_plan.nominal_exposure_s * 1e3);
}

void Daemon::plan_next_exposure(const hal::FrameView& frame) {
  if (!exposures_on_command_) return;
  // Only a frame with its own time and a valid INS says when the next should be: else the
  // camera free-runs (never a plan from a stale or faulted stream).
  if (frame_exposure_us_ == 0 || !frame_ins_) {
    free_run_exposures();
    return;
  }
  const auto rates = ins_tracker_.predict_rate(config_.exposure_plan.fit_span_s);
  if (!rates.ok()) {
    free_run_exposures();
    return;
  }
  const double earliest_start_s =
      frame_mid_seconds_of_day_ + 0.5 * frame.exposure_us * 1e-6 + config_.exposure_dead_time_s;
  const ExposurePlan plan = plan_exposure(
      *rates, earliest_start_s, ins_tracker_.ins_time_s(earliest_start_s) - earliest_start_s,
      calib::r_cam_from_base_nominal(),
      0.5 * (optics().focal_length_x_px() + optics().focal_length_y_px()), config_.exposure_plan);
  const double after_frame_s = std::remainder(plan.mid_s - frame_mid_seconds_of_day_, 86400.0);
  const std::int64_t mid_monotonic_ns =
      frame.monotonic_mid_ns + static_cast<std::int64_t>(std::llround(after_frame_s * 1e9));
  // The time first: a camera that cannot take it is left as it was (its own exposure).
  hal::HalError error = camera_.schedule_exposure(mid_monotonic_ns);
  if (error == hal::HalError::kUnsupported) {
    exposures_on_command_ = false;
    log_event("exposures: the camera cannot start an exposure on command: free-running");
    free_run_exposures();
    return;
  }
  if (error == hal::HalError::kNone) {
    error = camera_.set_exposure_us(static_cast<std::uint32_t>(std::lround(plan.exposure_s * 1e6)));
  }
  if (error != hal::HalError::kNone) {
    log_event("exposures: the planned exposure was refused: %s", hal::to_string(error));
    exposure_planned_ = true;  // so that free-running restores the nominal exposure
    free_run_exposures();
    return;
  }
  if (!exposure_planned_) {
    log_event("exposures: timed to the motion from the INS (at most %.0f ms, streaks <= %.0f px)",
              config_.exposure_plan.nominal_exposure_s * 1e3, config_.exposure_plan.max_streak_px);
  }
  exposure_planned_ = true;
}

void Daemon::send_ins_report(double utc_seconds_of_day) {
  constexpr double kRadToDeg = 180.0 / std::numbers::pi;
  const ClockOffsetEstimate& offset = ins_tracker_.clock_offset();
  protocol::InsReport r;
  r.utc_seconds_of_day = utc_seconds_of_day;
  r.state = static_cast<std::uint8_t>(frame_ins_ ? InsState::kValid : ins_tracker_.state());
  r.offset_estimated = offset.estimated;
  r.offset_ms = offset.estimate_s * 1e3;
  r.offset_sigma_ms = offset.sigma_s * 1e3;
  r.offset_applied = offset.applied;
  if (frame_ins_) {
    r.has_rate = true;
    r.rate_x_deg_per_s = frame_ins_->rate_base_rad_per_s.x() * kRadToDeg;
    r.rate_y_deg_per_s = frame_ins_->rate_base_rad_per_s.y() * kRadToDeg;
    r.rate_z_deg_per_s = frame_ins_->rate_base_rad_per_s.z() * kRadToDeg;
  }
  r.lead_ms = ins_tracker_.last_lead_s() * 1e3;
  r.exposure_ms = frame_exposure_us_ * 1e-3;
  r.streak_px = stars_.motion.streak_length_px;
  send(protocol::format_ins(out_, r));
}

}  // namespace zenith::firmware::daemon
