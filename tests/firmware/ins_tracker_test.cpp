// The simulated INS (firmware/sim/ins_stream.h) and the daemon's INS tracker
// (firmware/daemon/ins_tracker.h): the stream's sentences against the ship motion they come
// from; the exposure's attitudes and rate against the truth; the clock offset of an INS 40 ms
// late recovered from star attitudes and applied; each fault detected; and the exposure planner
// (firmware/daemon/exposure_planner.h) finding the slowest moment from the INS's prediction.
#include "firmware/daemon/ins_tracker.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "calib/frames.h"
#include "firmware/daemon/exposure_planner.h"
#include "firmware/protocol/input_sentences.h"
#include "firmware/protocol/nmea.h"
#include "firmware/sim/ins_stream.h"

namespace zenith::firmware::daemon {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kArcsec = kDeg / 3600.0;
// Motion time 0 at 11:53:39.000 UTC of a day (the seed's hour).
constexpr std::int64_t kOriginUnixNs = 1'323'863'619'000'000'000;
constexpr double kOriginSecondsOfDay = 11 * 3600 + 53 * 60 + 39.0;
constexpr double kExposureS = 0.1;
constexpr double kDeliveryS = 0.1;  // frame hand-over after the exposure's end

double angle_rad(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a * b.transpose()).angle();
}

Eigen::Matrix3d exp_rotation(const Eigen::Vector3d& v) {
  return v.norm() < 1e-15 ? Eigen::Matrix3d::Identity()
                          : Eigen::AngleAxisd(v.norm(), v.normalized()).toRotationMatrix();
}

// The stream of sea state `state` into a tracker, sentence by sentence through the parsers.
struct Voyage {
  ShipMotion motion;
  InsStream stream;
  InsTracker tracker;
  std::array<char, 128> line{};
  std::size_t sentences = 0;
  std::size_t invalid_sentences = 0;

  Voyage(int state, const InsStreamConfig& config, const InsTrackerConfig& tracker_config = {})
      : motion(make_motion(state)),
        stream(motion, kOriginUnixNs, config),
        tracker(tracker_config) {}
  static ShipMotion make_motion(int state) {
    ShipMotion m;
    sea_state_motion(state, {37.0 * kDeg, 2.0 * kDeg, -1.5 * kDeg}, m);
    return m;
  }
  // Everything that has arrived by motion time t_s.
  void feed_until(double t_s) {
    const auto now_ns = kOriginUnixNs + static_cast<std::int64_t>(std::llround(t_s * 1e9));
    while (const auto text = stream.next(now_ns, line)) {
      const std::string_view trimmed = text->substr(0, text->find('\r'));
      const auto sentence = protocol::parse_sentence(trimmed);
      ASSERT_TRUE(sentence.ok()) << trimmed;
      const auto pashr = protocol::parse_pashr(*sentence);
      ASSERT_TRUE(pashr.ok()) << trimmed;
      const bool valid = pashr->ins_status.value_or(1) != 0;
      invalid_sentences += valid ? 0 : 1;
      tracker.add(pashr->utc_time.seconds_of_day(),
                  calib::r_base_from_ned(
                      {pashr->heading_deg * kDeg, pashr->pitch_deg * kDeg, pashr->roll_deg * kDeg}),
                  valid);
      ++sentences;
    }
  }
  // The frame at motion time t_mid: the INS as it stands when the frame is handed over.
  Result<ExposureIns, InsState> frame(double t_mid_s) {
    feed_until(t_mid_s + 0.5 * kExposureS + kDeliveryS);
    return tracker.exposure(kOriginSecondsOfDay + t_mid_s, kExposureS);
  }
};

TEST(InsStream, SentencesCarryTheMotionAtTheirTimeStampedWithTheOffset) {
  InsStreamConfig config;
  config.rate_hz = 20.0;
  config.clock_offset_s = 0.040;
  config.latency_s = 0.030;
  Voyage v(4, config);
  std::array<char, 128> line{};
  // At motion time 0 the samples up to -0.030 s have arrived: 2 s of lead at 20 Hz, 40 samples.
  std::size_t count = 0;
  std::string_view last;
  while (const auto text = v.stream.next(kOriginUnixNs, line)) {
    last = *text;
    ++count;
  }
  EXPECT_EQ(count, 40u);
  const auto sentence = protocol::parse_sentence(last.substr(0, last.find('\r')));
  ASSERT_TRUE(sentence.ok());
  const auto pashr = protocol::parse_pashr(*sentence);
  ASSERT_TRUE(pashr.ok());
  // The last one is the sample of t = -0.05 s, stamped 40 ms late.
  EXPECT_NEAR(pashr->utc_time.seconds_of_day(), kOriginSecondsOfDay - 0.05 + 0.040, 1e-6);
  const calib::BaseAttitude truth = v.motion.attitude(-0.05);
  EXPECT_NEAR(pashr->roll_deg, truth.roll_rad / kDeg, 1e-4);
  EXPECT_NEAR(pashr->pitch_deg, truth.pitch_rad / kDeg, 1e-4);
  EXPECT_NEAR(pashr->heading_deg, truth.heading_rad / kDeg, 1e-4);
  EXPECT_EQ(pashr->ins_status.value_or(9), 1);
}

TEST(InsTracker, ExposureAttitudesAndRateFollowTheTruth) {
  InsStreamConfig config;
  config.rate_hz = 50.0;
  config.noise_deg = 0.01;
  Voyage v(4, config);
  double worst_attitude_rad = 0.0, worst_rate_rad_per_s = 0.0, worst_rate_change = 0.0;
  for (int k = 0; k < 20; ++k) {
    const double t = 1.0 * k;
    const auto ins = v.frame(t);
    ASSERT_TRUE(ins.ok()) << to_string(ins.error()) << " at " << t;
    for (const auto& [r, dt] : {std::pair{ins->r_base_from_ned_start, -0.5 * kExposureS},
                                std::pair{ins->r_base_from_ned_mid, 0.0},
                                std::pair{ins->r_base_from_ned_end, 0.5 * kExposureS}}) {
      worst_attitude_rad =
          std::max(worst_attitude_rad, angle_rad(r, v.motion.r_base_from_ned(t + dt)));
    }
    worst_rate_rad_per_s = std::max(
        worst_rate_rad_per_s, (ins->rate_base_rad_per_s - v.motion.rate_base_rad_per_s(t)).norm());
    const Eigen::Vector3d rate_change =
        (v.motion.rate_base_rad_per_s(t + 1e-3) - v.motion.rate_base_rad_per_s(t - 1e-3)) / 2e-3;
    worst_rate_change =
        std::max(worst_rate_change, (ins->rate_change_base_rad_per_s2 - rate_change).norm());
  }
  // A cubic fitted to the 50 Hz samples from 0.5 s before mid-exposure to the frame's hand-over
  // (0.13 s after): without noise 0.4" and 0.001 deg/s. With white noise of 0.01 deg per angle
  // and sample the fit's 1-sigma is ~0.003 deg in attitude (a sample's is 0.017 deg as an
  // angle) and ~0.03 deg/s in rate (1 px over a 100 ms streak); the worst of 20 frames' three
  // axes stays within 5 sigma.
  EXPECT_LT(worst_attitude_rad, 0.015 * kDeg);
  EXPECT_LT(worst_rate_rad_per_s, 0.15 * kDeg);
  // The streaks' curvature: sea state 4 changes the rate by up to 3.2 deg/s^2; the fit's second
  // derivative is its noisiest term (the worst of 20 frames 1.3 deg/s^2 here: 0.5 px of bow on
  // a 100 ms streak, against 1.3 px ignored).
  EXPECT_LT(worst_rate_change, 2.0 * kDeg);
  std::printf("worst of 20 frames: attitude %.4f deg, rate %.3f deg/s, rate change %.2f deg/s^2\n",
              worst_attitude_rad / kDeg, worst_rate_rad_per_s / kDeg, worst_rate_change / kDeg);
  EXPECT_EQ(v.tracker.state(), InsState::kValid);
}

// Star attitudes of a zenith-looking sensor: 2" tilt and 30" about the boresight (base z).
struct StarNoise {
  std::mt19937 rng{7};
  std::normal_distribution<double> unit{0.0, 1.0};
  Eigen::Vector3d sigma{2.0 * kArcsec, 2.0 * kArcsec, 30.0 * kArcsec};
  Eigen::Matrix3d attitude(const Eigen::Matrix3d& truth) {
    const Eigen::Vector3d n(sigma.x() * unit(rng), sigma.y() * unit(rng), sigma.z() * unit(rng));
    return exp_rotation(n) * truth;
  }
};

TEST(InsTracker, AnIns40MsLateIsRecoveredTo2MsAndCorrected) {
  InsStreamConfig config;
  config.rate_hz = 50.0;
  config.noise_deg = 0.01;
  config.clock_offset_s = 0.040;  // the INS is 40 ms late
  Voyage v(4, config);
  StarNoise stars;
  double first_error_rad = 0.0, last_error_rad = 0.0;
  constexpr int kFrames = 60;
  for (int k = 0; k < kFrames; ++k) {
    const double t = 1.0 * k;
    const auto ins = v.frame(t);
    ASSERT_TRUE(ins.ok()) << to_string(ins.error()) << " at " << t;
    const Eigen::Matrix3d truth = v.motion.r_base_from_ned(t);
    const double error = angle_rad(ins->r_base_from_ned_mid, truth);
    if (k < 10) first_error_rad = std::max(first_error_rad, error);
    if (k >= kFrames - 10) last_error_rad = std::max(last_error_rad, error);
    v.tracker.observe_stars(stars.attitude(truth), stars.sigma, *ins);
    ASSERT_EQ(v.tracker.state(), InsState::kValid) << "frame " << k;
  }
  const ClockOffsetEstimate& offset = v.tracker.clock_offset();
  ASSERT_TRUE(offset.applied);
  EXPECT_NEAR(offset.offset_s, 0.040, 0.002);
  EXPECT_LT(offset.sigma_s, 0.002);
  EXPECT_LT(offset.misalignment_rad.norm(), 0.005 * kDeg);
  // Uncorrected, 40 ms at up to 5 deg/s is up to 0.2 deg; corrected, the INS noise's filtered
  // remainder and the offset's 2 ms (0.01 deg).
  EXPECT_GT(first_error_rad, 0.1 * kDeg);
  EXPECT_LT(last_error_rad, 0.015 * kDeg);
  std::printf(
      "clock offset %.2f ms (1-sigma %.2f ms, %zu frames); INS mid-exposure error "
      "%.4f deg before, %.4f deg after\n",
      offset.offset_s * 1e3, offset.sigma_s * 1e3, offset.frames, first_error_rad / kDeg,
      last_error_rad / kDeg);
}

// A star attitude 0.06 deg about the boresight from an INS that is right: a disagreement for a
// star attitude of 5" sigma, but within 3 sigma of one of 60" (a valid frame at sea with
// --max-boresight-sigma 60), which must not stop the INS. On the sea state 4 voyage such a frame
// held the INS in disagreement for the remaining 44 of 60 minutes.
TEST(InsTracker, TheStarAttitudesOwnSigmaIsPartOfTheDisagreementTest) {
  for (const double sigma_z_arcsec : {5.0, 60.0}) {
    InsStreamConfig config;
    config.rate_hz = 50.0;
    Voyage v(0, config);  // at rest: the unknown clock offset allows for no motion
    const auto ins = v.frame(10.0);
    ASSERT_TRUE(ins.ok());
    const Eigen::Matrix3d truth = v.motion.r_base_from_ned(10.0);
    const Eigen::Matrix3d star = exp_rotation({0.0, 0.0, 0.06 * kDeg}) * truth;
    const Eigen::Vector3d sigma(2.0 * kArcsec, 2.0 * kArcsec, sigma_z_arcsec * kArcsec);
    v.tracker.observe_stars(star, sigma, *ins);
    EXPECT_EQ(v.tracker.state(), sigma_z_arcsec < 10.0 ? InsState::kDisagrees : InsState::kValid)
        << "about-boresight sigma " << sigma_z_arcsec << "\"";
  }
}

// A stream with one fault from `start_s` for `duration_s`, frames every 0.5 s from t = 0; the
// star attitudes (when `with_stars`) confirm or contradict the INS as the daemon's would.
using FaultStates = std::array<InsState, 60>;

FaultStates run_fault(InsFaultKind kind, double start_s, double duration_s,
                      bool with_stars = true) {
  InsStreamConfig config;
  config.rate_hz = 50.0;
  config.noise_deg = 0.01;
  config.fault = {kind, start_s, duration_s, 1.0, 0.5};
  Voyage v(4, config);
  StarNoise stars;
  FaultStates states{};
  for (std::size_t k = 0; k < states.size(); ++k) {
    const double t = 0.5 * static_cast<double>(k);
    const auto ins = v.frame(t);
    const Eigen::Matrix3d star = stars.attitude(v.motion.r_base_from_ned(t));
    if (with_stars && ins.ok()) v.tracker.observe_stars(star, stars.sigma, *ins);
    if (with_stars && !ins.ok())
      v.tracker.observe_stars_gyro_free(kOriginSecondsOfDay + t, star, stars.sigma);
    states[k] = v.tracker.state();
  }
  return states;
}

TEST(InsFaults, AStreamThatStopsIsStoppedThenValidAgain) {
  const FaultStates run = run_fault(InsFaultKind::kStop, 10.0, 5.0);
  // No samples from 10 s to 15 s: the frames whose exposure reaches into the silence are not
  // valid (gap, or stopped once the last sample is 1 s old); valid again from 15.5 s (the fit
  // needs samples on both sides of the exposure).
  for (std::size_t k = 0; k < 20; ++k) EXPECT_EQ(run[k], InsState::kValid) << k;
  for (std::size_t k = 20; k < 31; ++k) EXPECT_NE(run[k], InsState::kValid) << k;
  EXPECT_EQ(run[20], InsState::kLate);  // the silence has just begun
  EXPECT_EQ(run[25], InsState::kStopped);
  EXPECT_EQ(run[30], InsState::kGap);  // samples again, but not before the exposure
  for (std::size_t k = 31; k < run.size(); ++k) EXPECT_EQ(run[k], InsState::kValid) << k;
}

TEST(InsFaults, ADropoutIsAGapNeverInterpolatedAcross) {
  // 9.80 to 10.08 s missing, 0.30 s between the samples on either side (more than max_gap_s):
  // the frame at 10 s (exposure 9.95-10.05 s) sits in the hole once the stream is back.
  const FaultStates run = run_fault(InsFaultKind::kStop, 9.8, 0.28);
  EXPECT_EQ(run[19], InsState::kValid);
  EXPECT_EQ(run[20], InsState::kGap);
  EXPECT_EQ(run[21], InsState::kValid);
}

TEST(InsFaults, AnInsLateBeyondTheFrameIsLateNeverExtrapolated) {
  const FaultStates run = run_fault(InsFaultKind::kLag, 10.0, 5.0);
  // Samples of 10-15 s arrive 0.5 s later than the frame's hand-over allows (0.15 s after
  // mid-exposure): the exposure's end is not covered.
  EXPECT_EQ(run[19], InsState::kValid);
  for (std::size_t k = 20; k < 31; ++k) EXPECT_EQ(run[k], InsState::kLate) << k;
  // The backlog arrives at 15.5 s, and the stream is on time again.
  for (std::size_t k = 31; k < run.size(); ++k) EXPECT_EQ(run[k], InsState::kValid) << k;
}

TEST(InsFaults, InvalidFlagsAreInvalid) {
  const FaultStates run = run_fault(InsFaultKind::kInvalid, 10.0, 5.0);
  EXPECT_EQ(run[19], InsState::kValid);
  // Through 15.0 s: its exposure's first samples (14.96, 14.98 s) are flagged.
  for (std::size_t k = 20; k < 31; ++k) EXPECT_EQ(run[k], InsState::kInvalid) << k;
  for (std::size_t k = 31; k < run.size(); ++k) EXPECT_EQ(run[k], InsState::kValid) << k;
}

TEST(InsFaults, AJumpIsHeldUntilTheStarsAgreeAgain) {
  const FaultStates run = run_fault(InsFaultKind::kJump, 10.0, 5.0);
  EXPECT_EQ(run[19], InsState::kValid);
  // 1 deg in heading and roll from 10 s: a jump, held while the INS is 1 deg off the stars,
  // and again at the jump back; the stars release it once the INS agrees (at 15 s).
  for (std::size_t k = 20; k < 31; ++k) EXPECT_EQ(run[k], InsState::kJump) << k;
  for (std::size_t k = 31; k < run.size(); ++k) EXPECT_EQ(run[k], InsState::kValid) << k;
  // Without star attitudes to confirm it the jump is never trusted again.
  const FaultStates blind = run_fault(InsFaultKind::kJump, 10.0, 5.0, false);
  for (std::size_t k = 20; k < blind.size(); ++k) EXPECT_EQ(blind[k], InsState::kJump) << k;
}

// ------------------------------------------------------------- exposures timed to the motion

// The image rate of the frame centre, px/s, for the base's rate: what plan_exposure minimises.
double centre_rate_px_per_s(const Eigen::Vector3d& rate_base_rad_per_s, double focal_px) {
  const Eigen::Vector3d w = calib::r_cam_from_base_nominal() * rate_base_rad_per_s;
  return focal_px * std::hypot(w.x(), w.y());
}

constexpr double kFocalPx = 19000.0;  // the seed's 160 mm lens over its 8.4 um pixels

// Sea state 4 has its slowest moment of image motion at motion time 7.55 s (0.26 deg/s, from
// docs/ship-motion.md's presets); the planner, 0.5 s before, from the INS alone finds it.
TEST(ExposurePlanner, PicksTheSlowestMomentTheInsPredicts) {
  InsStreamConfig config;
  config.rate_hz = 50.0;
  config.noise_deg = 0.01;
  Voyage v(4, config);
  const double now_s = 7.05;  // the last frame's hand-over: the INS up to here
  v.feed_until(now_s);
  const auto rates = v.tracker.predict_rate(1.0);
  ASSERT_TRUE(rates.ok()) << to_string(rates.error());
  const ExposurePlanConfig plan_config;
  const double earliest_start_s = kOriginSecondsOfDay + now_s;
  const ExposurePlan plan = plan_exposure(*rates, earliest_start_s,
                                          v.tracker.ins_time_s(earliest_start_s) - earliest_start_s,
                                          calib::r_cam_from_base_nominal(), kFocalPx, plan_config);
  // The truth's slowest moment in the same window, by a fine search.
  double best_t = 0.0, best_rate = 1e300;
  for (double t = now_s + 0.05; t <= now_s + 0.05 + plan_config.horizon_s; t += 0.001) {
    const double r = centre_rate_px_per_s(v.motion.rate_base_rad_per_s(t), kFocalPx);
    if (r < best_rate) {
      best_rate = r;
      best_t = t;
    }
  }
  const double chosen_t = plan.mid_s - kOriginSecondsOfDay;
  const double chosen_rate = centre_rate_px_per_s(v.motion.rate_base_rad_per_s(chosen_t), kFocalPx);
  std::printf("slowest moment %.3f s (%.0f px/s); chosen %.3f s (%.0f px/s true, %.0f predicted)\n",
              best_t, best_rate, chosen_t, chosen_rate, plan.image_rate_px_per_s);
  EXPECT_NEAR(best_t, 7.55, 0.05);  // the preset's minimum lies in the window
  // The prediction extrapolates the INS's 0.01 deg noise 0.5 s ahead: about 0.15 deg/s (50 px/s)
  // off, which moves the predicted minimum by up to 0.1 s (the rate changes by ~3 deg/s^2).
  EXPECT_NEAR(chosen_t, best_t, 0.1);
  // What matters is the streak: at most 100 px/s (10 px in 100 ms) above the slowest moment's.
  EXPECT_LT(chosen_rate, best_rate + 100.0);
  EXPECT_GE(plan.mid_s - 0.5 * plan.exposure_s, earliest_start_s - 1e-9);
  // Slow enough for the whole nominal exposure: 100 ms at ~90 px/s is a 9 px streak.
  EXPECT_DOUBLE_EQ(plan.exposure_s, plan_config.nominal_exposure_s);
  EXPECT_NEAR(plan.mid_s * 1e3, std::round(plan.mid_s * 1e3), 1e-6);  // a whole millisecond
}

// Where even the slowest moment of the window is fast, the exposure is cut so that the streak
// stays within max_streak_px.
TEST(ExposurePlanner, AFastWindowShortensTheExposureToTheStreakLimit) {
  InsStreamConfig config;
  config.rate_hz = 50.0;
  Voyage v(4, config);
  const double now_s = 4.5;  // roll near its fastest (5 deg/s at 5 s)
  v.feed_until(now_s);
  const auto rates = v.tracker.predict_rate(1.0);
  ASSERT_TRUE(rates.ok());
  ExposurePlanConfig plan_config;
  plan_config.horizon_s = 0.2;
  const double earliest_start_s = kOriginSecondsOfDay + now_s;
  const ExposurePlan plan = plan_exposure(*rates, earliest_start_s,
                                          v.tracker.ins_time_s(earliest_start_s) - earliest_start_s,
                                          calib::r_cam_from_base_nominal(), kFocalPx, plan_config);
  ASSERT_GT(plan.image_rate_px_per_s, 600.0);
  EXPECT_LT(plan.exposure_s, plan_config.nominal_exposure_s);
  // 30 px at that rate, unless that is below the shortest exposure.
  EXPECT_DOUBLE_EQ(plan.exposure_s, std::max(plan_config.min_exposure_s,
                                             plan_config.max_streak_px / plan.image_rate_px_per_s));
  // And a window where the limit itself is the exposure: a moment of ~600 px/s.
  Voyage slower(4, config);
  slower.feed_until(3.8);
  const auto slower_rates = slower.tracker.predict_rate(1.0);
  ASSERT_TRUE(slower_rates.ok());
  const double slower_start_s = kOriginSecondsOfDay + 3.8;
  const ExposurePlan cut = plan_exposure(*slower_rates, slower_start_s,
                                         slower.tracker.ins_time_s(slower_start_s) - slower_start_s,
                                         calib::r_cam_from_base_nominal(), kFocalPx, plan_config);
  std::printf("fast windows: %.0f px/s -> %.1f ms, %.0f px/s -> %.1f ms\n",
              plan.image_rate_px_per_s, plan.exposure_s * 1e3, cut.image_rate_px_per_s,
              cut.exposure_s * 1e3);
  ASSERT_GT(cut.exposure_s, plan_config.min_exposure_s);
  ASSERT_LT(cut.exposure_s, plan_config.nominal_exposure_s);
  EXPECT_NEAR(cut.exposure_s * cut.image_rate_px_per_s, plan_config.max_streak_px, 1e-6);
}

// No plan from a stream that cannot give one: nothing yet, or a jump held.
TEST(ExposurePlanner, NoRatePredictionWithoutAnUnbrokenStream) {
  InsTracker empty;
  EXPECT_EQ(empty.predict_rate(1.0).error(), InsState::kStopped);
  InsStreamConfig config;
  config.rate_hz = 50.0;
  config.fault = {InsFaultKind::kJump, 2.0, 1.0, 1.0, 0.5};
  Voyage v(4, config);
  v.feed_until(2.5);
  EXPECT_EQ(v.tracker.predict_rate(1.0).error(), InsState::kJump);
}

}  // namespace
}  // namespace zenith::firmware::daemon
