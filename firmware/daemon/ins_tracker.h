// InsTracker: the INS stream in the daemon. It keeps the last kInsSamples attitudes of the INS
// ($PASHR) in a fixed ring, detects the stream's faults (stopped, late, gaps, jumps, invalid
// flags, disagreement with the stars), gives each exposure the INS attitude at its start,
// middle and end and the base's angular rate (a cubic fit to the samples around it: differenced
// and filtered in one), all on the camera's clock, and estimates the INS-to-camera clock offset
// from the star attitudes themselves: the lag that best aligns star and INS attitudes, fitted
// with the constant misalignment between the two. docs/ship-motion.md says how; the daemon
// reports it in $PZEN,INS (firmware/PROTOCOL.md). Fixed memory, no heap.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>

#include "calib/result.h"

namespace zenith::firmware::daemon {

// What the INS gives the current exposure; every value but kValid means "run gyro-free". The
// numbers are the state field of $PZEN,INS.
enum class InsState : std::uint8_t {
  kValid = 0,      // attitudes and rate of the exposure from the INS
  kStopped = 1,    // no sample for stop_after_s before the exposure (or none at all yet)
  kLate = 2,       // samples arrive, but not yet up to the end of the exposure: never extrapolated
  kGap = 3,        // samples too far apart within the exposure's window: never interpolated across
  kJump = 4,       // the attitude jumped; held until a star attitude agrees with the INS again
  kInvalid = 5,    // a sample of the exposure's window carries the invalid flag (ins_status 0)
  kDisagrees = 6,  // the INS attitude is farther from the star attitude than the error model
};

const char* to_string(InsState state);

struct InsTrackerConfig {
  double max_gap_s = 0.25;    // longest interval between two samples that is interpolated
  double stop_after_s = 1.0;  // no newer sample than this before mid-exposure: stopped
  double fit_half_s = 0.5;    // half-width of the attitude/rate fit around mid-exposure (min)
  std::size_t min_fit_samples = 6;
  // A sample this far from the straight continuation of the two before it is a jump: noise of
  // 0.01 deg gives ~0.03 deg, a sea state 5 ship's acceleration 0.06 deg at 10 Hz.
  double jump_rad = 0.2 * 3.14159265358979323846 / 180.0;
  // A star attitude this far (after the fitted misalignment and clock offset, plus the rate
  // times the offset's uncertainty, plus 3 times the star attitude's own 1-sigma) from the
  // INS's is a disagreement.
  double max_disagreement_rad = 0.05 * 3.14159265358979323846 / 180.0;
  double ins_sigma_rad = 0.01 * 3.14159265358979323846 / 180.0;  // per axis, for the weights
  // The clock offset: estimated over the last frames (at least min_offset_frames), applied when
  // its 1-sigma is below apply_offset_sigma_s; before that, offsets up to max_unknown_offset_s
  // are allowed for in the disagreement test.
  std::size_t min_offset_frames = 8;
  double apply_offset_sigma_s = 0.002;
  double max_unknown_offset_s = 0.1;
  double max_offset_s = 1.0;  // a larger estimate is refused (not applied)
};

inline constexpr std::size_t kInsSamples = 256;   // 2.5 s at 100 Hz
inline constexpr std::size_t kOffsetFrames = 64;  // frames of the clock-offset fit

// The INS of one exposure, on the camera's clock (offset applied).
struct ExposureIns {
  Eigen::Matrix3d r_base_from_ned_start = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d r_base_from_ned_mid = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d r_base_from_ned_end = Eigen::Matrix3d::Identity();
  Eigen::Vector3d rate_base_rad_per_s = Eigen::Vector3d::Zero();  // at mid-exposure
  Eigen::Vector3d rate_change_base_rad_per_s2 = Eigen::Vector3d::Zero();
  std::size_t samples = 0;  // in the fit
};

// The base's rate extrapolated past the newest INS sample, for planning exposures (never for an
// exposure's own attitudes): the derivative of a cubic fitted to the rotation vectors of the
// last samples, about the newest one.
struct RatePrediction {
  double origin_ins_s = 0.0;  // the newest sample's time, INS clock (unwrapped seconds of day)
  double half_s = 1.0;        // time scale of the fit
  Eigen::Matrix<double, 4, 3> coefficients = Eigen::Matrix<double, 4, 3>::Zero();
  // `base` axes, rad/s, at `ins_s` (INS clock).
  Eigen::Vector3d rate_base_rad_per_s(double ins_s) const;
};

struct ClockOffsetEstimate {
  bool estimated = false;   // enough frames for a fit
  bool applied = false;     // the offset in use (ins_time = camera_time + offset)
  double offset_s = 0.0;    // in use
  double estimate_s = 0.0;  // the latest fit
  double sigma_s = 0.0;     // its 1-sigma
  std::size_t frames = 0;   // in the fit
  Eigen::Vector3d misalignment_rad = Eigen::Vector3d::Zero();  // star minus INS, `base` axes
};

class InsTracker {
 public:
  explicit InsTracker(const InsTrackerConfig& config = {}) : config_(config) {}

  // An INS sample stamped at `stamp_s` (seconds of the UTC day on the INS's clock); `valid`
  // false for a sample flagged invalid.
  void add(double stamp_s, const Eigen::Matrix3d& r_base_from_ned, bool valid);

  // The INS of the exposure centred at `mid_s` (seconds of the UTC day, camera clock) lasting
  // `exposure_s`, or why there is none. Sets state().
  Result<ExposureIns, InsState> exposure(double mid_s, double exposure_s);

  // A star attitude of the exposure last asked for (valid attitude; `sigma_xyz_rad` 1-sigma
  // about `base` x, y, z) against that exposure's INS: feeds the clock offset, tests
  // agreement, and releases a jump hold when they agree. `ins` is what exposure() gave.
  void observe_stars(const Eigen::Matrix3d& r_star_base_from_ned,
                     const Eigen::Vector3d& sigma_xyz_rad, const ExposureIns& ins);
  // A star attitude of an exposure the INS was not valid for: only ends a jump or
  // disagreement hold when the INS (interpolated without the hold) agrees again.
  void observe_stars_gyro_free(double mid_s, const Eigen::Matrix3d& r_star_base_from_ned,
                               const Eigen::Vector3d& sigma_xyz_rad);

  // The rate prediction from the newest samples within `span_s`: kStopped without samples,
  // kGap when that stretch is broken or too short, kInvalid for a flagged sample in it, kJump or
  // kDisagrees while such a hold lasts.
  Result<RatePrediction, InsState> predict_rate(double span_s) const;
  // A camera-clock time (seconds of the UTC day) on the INS clock, the offset in use applied.
  double ins_time_s(double camera_seconds_of_day) const {
    return unwrap(camera_seconds_of_day + offset_.offset_s);
  }

  InsState state() const { return state_; }
  bool seen() const { return count_ > 0; }
  // Whether an exposure has had its INS from the stream (a sparse INS, one sample now and then,
  // never has: it gives no rates, so its absence is no fault).
  bool streamed() const { return streamed_; }
  const ClockOffsetEstimate& clock_offset() const { return offset_; }
  // How far the newest sample reaches past the end of the last exposure asked for, s
  // (negative: the INS had not reached the exposure's end).
  double last_lead_s() const { return last_lead_s_; }
  // The last disagreement (angle between star and INS after misalignment and offset), rad.
  double last_disagreement_rad() const { return last_disagreement_rad_; }

 private:
  struct Sample {
    double t_s = 0.0;  // unwrapped seconds of day, INS clock
    Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
    bool valid = true;
    // What lies between this sample and the one before it: never interpolated across a break.
    enum class Break : std::uint8_t { kNone, kGap, kJump } breaks = Break::kNone;
  };
  struct OffsetFrame {
    Eigen::Vector3d y = Eigen::Vector3d::Zero();  // e - w * offset_used
    Eigen::Vector3d w = Eigen::Vector3d::Zero();  // rate, rad/s
    Eigen::Vector3d weight = Eigen::Vector3d::Zero();
  };

  const Sample& sample(std::size_t age) const;  // 0: newest
  double unwrap(double seconds_of_day) const;
  Result<ExposureIns, InsState> fit(double mid_ins_s, double exposure_s) const;
  // Least squares of a cubic in u = (t - t0_s) / half_s to the rotation vectors
  // log(R R_ref^T) of the samples aged newest_age..oldest_age; false if singular.
  bool fit_cubic(std::size_t newest_age, std::size_t oldest_age, double t0_s, double half_s,
                 const Eigen::Matrix3d& r_ref, Eigen::Matrix<double, 4, 3>& coefficients) const;
  void fit_offset();

  InsTrackerConfig config_;
  std::array<Sample, kInsSamples> samples_{};
  std::size_t count_ = 0;
  std::size_t next_ = 0;
  std::array<OffsetFrame, kOffsetFrames> frames_{};
  std::size_t frame_count_ = 0;
  std::size_t frame_next_ = 0;
  ClockOffsetEstimate offset_;
  InsState state_ = InsState::kStopped;
  bool streamed_ = false;
  bool jump_hold_ = false;
  bool disagree_hold_ = false;
  double last_lead_s_ = 0.0;
  double last_disagreement_rad_ = 0.0;
};

}  // namespace zenith::firmware::daemon
