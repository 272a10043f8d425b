// Daemon: the logic of the device program zenithd on hal interfaces, so that one object runs on
// the sensor, on recorded frames and on the simulator. It owns the state machine (idle,
// tracking, calibrating, lost, camera fault, with counters), reads the serial input (GNSS time
// and site, INS attitude, $PZEN commands through firmware/protocol), runs every frame through
// the pipeline, feeds running calibrations and stores their validated results, and outputs the
// attitude every frame with the stored calibration applied. Every buffer is a member (a few MB:
// create the object once at start-up, on the heap); step() never allocates.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>

#include "calib/calibration.h"
#include "calib/calibration_params.h"
#include "calib/optics_file.h"
#include "catalog/astrometry.h"
#include "catalog/catalog.h"
#include "firmware/daemon/calibration_session.h"
#include "firmware/daemon/exposure_planner.h"
#include "firmware/daemon/ins_tracker.h"
#include "firmware/image/dark_frame_map.h"
#include "firmware/pipeline/frame_pipeline.h"
#include "firmware/protocol/access_policy.h"
#include "firmware/protocol/command.h"
#include "firmware/protocol/input_sentences.h"
#include "firmware/protocol/nmea.h"
#include "firmware/protocol/response.h"
#include "firmware/store/calibration_store.h"
#include "hal/camera.h"
#include "hal/clock.h"
#include "hal/flash.h"
#include "hal/frame_capacity.h"
#include "hal/serial.h"

namespace zenith::firmware::daemon {

enum class DaemonError : std::uint8_t {
  kStore = 1,  // the calibration store could not be mounted
  kCamera,     // the camera did not start
};

const char* to_string(DaemonError error);

enum class DaemonState : std::uint8_t {
  kIdle,         // no attitude yet (start-up, or after a camera fault)
  kTracking,     // frames give attitudes
  kCalibrating,  // a calibration is collecting frames (attitudes are still output)
  kLost,         // identification failed several frames in a row: searching from the prior
  kCameraFault,  // the camera failed several times in a row: restarting it
};

const char* to_string(DaemonState state);

struct DaemonCounters {
  std::uint64_t frames = 0;                   // frames the camera delivered
  std::uint64_t attitudes = 0;                // frames with an attitude output
  std::uint64_t dropped_frames = 0;           // frames the camera lost (sequence gaps)
  std::uint64_t camera_errors = 0;            // next_frame failures
  std::uint64_t camera_restarts = 0;          // stop + start after repeated failures
  std::uint64_t identification_failures = 0;  // frames without identified stars
  std::uint64_t frames_without_time = 0;      // no UTC: neither the frame nor GNSS gave one
  std::uint64_t rejected_sentences = 0;       // input lines that failed framing or parsing
  std::uint64_t commands = 0;                 // $PZEN commands received
  std::uint64_t naks = 0;                     // of them answered by NAK
  std::uint64_t output_errors = 0;            // sentences that could not be sent
  std::uint64_t calibrations_stored = 0;
  std::uint64_t calibrations_failed = 0;         // invalid, failed to solve or store, or aborted
  std::uint64_t calibration_frames_skipped = 0;  // CAL,SELF frames with motion not known well
  std::uint64_t lost_in_space = 0;               // frames identified lost in space (no prior)
  std::uint64_t attitudes_refused = 0;  // attitudes refused by the integrity tests (status 4)
};

struct DaemonConfig {
  PipelineConfig pipeline;
  int serial_timeout_ms = 5;     // wait for serial input per step
  int camera_timeout_ms = 200;   // wait for a frame per step
  std::uint64_t max_frames = 0;  // --frames: finish after this many frames; 0: run until stopped
  std::uint32_t lost_after_failures = 3;
  std::uint32_t restart_camera_after_errors = 5;
  std::uint32_t max_failed_restarts = 10;  // then step() says kCameraLost
  // A single INS attitude (no stream the InsTracker can fit: samples sparser than its max_gap_s)
  // is the base attitude of a self-calibration frame only when its time is this close to the
  // frame's: any farther and on a moving ship it would be stale.
  double max_ins_offset_s = 0.02;
  // A self-calibration frame on a base turning faster than this (INS rate) needs the INS clock
  // offset applied: 0.01 deg/s with an unknown 0.1 s is 3.6", about 0.3 px.
  double max_self_calibration_rate_rad_per_s = 0.01 * 3.14159265358979323846 / 180.0;
  InsTrackerConfig ins;
  // Exposures timed to the motion (zenithd --timed-exposures): while the INS is valid, each
  // next exposure is scheduled at the predicted slowest moment and shortened to keep its streak
  // (ExposurePlanConfig); else, and with a camera that cannot start exposures on command, the
  // camera free-runs at the nominal exposure.
  bool timed_exposures = false;
  ExposurePlanConfig exposure_plan;
  // The sensor's colour filter (the optics file's `sensor`): a Bayer mosaic has its four colour
  // sub-lattices equalised (firmware/image/bayer_luminance.h) after the dark map and before
  // centroiding; dark takes and the dark map stay per raw pixel.
  calib::SensorLayout sensor = calib::SensorLayout::kMono;
  // From the end of an exposure until the next can begin: the frame's hand-over and its
  // processing.
  double exposure_dead_time_s = 0.15;
  // Time limit of a lost-in-space solve (after tracking and the prior failed), from its first
  // deadline poll (monotonic clock): half the frame period leaves time for the next frame.
  double lost_in_space_deadline_s = 0.5;
};

enum class StepOutcome : std::uint8_t {
  kContinue,
  kFinished,    // --frames reached, or the camera's recording or simulation ended
  kSerialLost,  // the serial line went away (tty hung up)
  kCameraLost,  // the camera could not be restarted max_failed_restarts times in a row
};

class Daemon {
 public:
  // Every reference must outlive the daemon. Nothing fails here (see start()). With `patterns`
  // (a pattern database built from `catalog`, outliving the daemon) frames that neither
  // tracking nor the prior identify are solved lost in space; without it they are not.
  Daemon(const catalog::CatalogView& catalog, hal::Camera& camera, hal::SerialPort& serial,
         hal::Flash& flash, const hal::Clock& clock, const DaemonConfig& config,
         const catalog::PatternDatabaseView* patterns = nullptr);

  // Mounts the store (loads the active calibration and the maintenance key) and starts the
  // camera. A store with an unreadable slot is used with the rest (logged).
  Status<DaemonError> start();
  // One turn of the main loop: reads what the serial line has (waiting at most
  // serial_timeout_ms), then waits at most camera_timeout_ms for a frame and processes it.
  StepOutcome step();
  void stop();

  DaemonState state() const { return state_; }
  const DaemonCounters& counters() const { return counters_; }
  bool calibrated() const { return calibrated_; }
  const calib::CalibrationParams& calibration() const { return params_; }
  const protocol::Settings& settings() const { return settings_; }
  // The dark-frame map in effect (frames 0: none), loaded from flash or made by DARK,TAKE.
  const DarkPixelMap& dark_map() const { return dark_map_; }
  // The frame pipeline (its last centroids, for tests and diagnostics).
  const FramePipeline& pipeline() const { return pipeline_; }

 private:
  struct InsSample {
    Eigen::Matrix3d r_base_from_ned = Eigen::Matrix3d::Identity();
    bool timed = false;  // utc_seconds_of_day is known
    double utc_seconds_of_day = 0.0;
  };
  static constexpr std::size_t kInsHistory = 64;
  static constexpr std::size_t kSerialChunkBytes = 256;
  // 16 KB a step: a 100 Hz INS ($PASHR, ~80 bytes) between frames of a faster-than-real-time
  // simulation of 1 Hz frames, and 1.4 s of a 115200 baud line.
  static constexpr int kMaxSerialChunksPerStep = 64;

  void poll_serial(int timeout_ms);
  void handle_line(std::string_view line);
  void handle_command(const protocol::Sentence& sentence);
  void handle_calibration_command(const protocol::Command& command);
  void send_calibration_get();
  void set_utc(const protocol::UtcDate& date, const protocol::UtcTimeOfDay& time);
  void add_ins(const Eigen::Matrix3d& r_base_from_ned, std::optional<double> utc_seconds_of_day);
  // The INS stream (daemon_ins.cpp): a $PASHR sample; the INS of a frame's exposure (rate and
  // mid-exposure attitude into `context`); the frame's star attitude against it (ATT status 5
  // when the INS that was in use is faulted); $PZEN,INS.
  void add_pashr(const protocol::PashrSentence& pashr);
  void ins_for_frame(const hal::FrameView& frame, double utc_seconds_of_day, FrameContext& context);
  void ins_after_attitude(const AttitudeEstimate& attitude, protocol::AttitudeReport& out);
  void send_ins_report(double utc_seconds_of_day);
  // After a frame: the next exposure's time and length from the INS (config.timed_exposures).
  void plan_next_exposure(const hal::FrameView& frame);
  void free_run_exposures();
  std::optional<Eigen::Matrix3d> ins_at(double utc_seconds_of_day) const;
  Eigen::Matrix3d prior_r_base_from_ned() const;

  static protocol::TimeFlag time_flag(
      const Result<catalog::TimeScales, catalog::AstrometryError>& time);
  void log_time_change(const Result<catalog::TimeScales, catalog::AstrometryError>& time);
  void camera_failed(hal::HalError error);
  // Clears what the last frame left for $PZEN,INS and the calibration (INS, exposure, motion).
  void forget_last_frame();
  void process_frame(const hal::FrameView& frame);
  void feed_calibration(std::int64_t utc_unix_ns, double utc_seconds_of_day);
  void log_calibration_skip(const char* why);
  void finish_calibration(std::int64_t utc_unix_ns);
  void calibration_failed(std::uint32_t stars_used, double rms_ra_arcsec, double rms_dec_arcsec,
                          std::string_view reason);
  void load_active_calibration();
  calib::Optics optics() const;

  // The dark-frame map (daemon_dark.cpp): DARK,TAKE / CLEAR / STATUS, the frames of a take, the
  // map at start-up, and each frame with the map applied (the frame itself when none fits).
  void handle_dark_command(const protocol::Command& command);
  void take_dark_frame(const hal::FrameView& frame);
  void dark_take_refused();
  void load_dark_map();
  const hal::FrameView& dark_corrected(const hal::FrameView& frame);
  // The frame the pipeline sees: dark-corrected, and a Bayer mosaic's channels equalised (in
  // dark_frame_; the frame itself when neither applies).
  const hal::FrameView& prepared(const hal::FrameView& frame);

  // SET,RATE: true when a frame at this time is to be output (at most one a frame).
  bool output_due(std::int64_t utc_unix_ns);
  void report(const protocol::AttitudeReport& report);
  void send(const protocol::SentenceResult& sentence);
  void nak(protocol::CommandId id, protocol::NakCode code);

  const catalog::CatalogView& catalog_;
  hal::Camera& camera_;
  hal::SerialPort& serial_;
  const hal::Clock& clock_;
  DaemonConfig config_;
  store::CalibrationStore store_;
  protocol::AccessPolicy policy_;
  protocol::Settings settings_;
  protocol::LineAssembler assembler_;

  FramePipeline pipeline_;
  FrameStars stars_;
  CalibrationSession session_;
  Eigen::Matrix3d factory_r_base_from_ned_ = Eigen::Matrix3d::Identity();
  calib::CalibrationWorkspace workspace_;
  calib::CalibrationSolution solution_;
  calib::CalibrationParams params_;
  bool calibrated_ = false;
  std::uint32_t calibration_sequence_ = 0;

  DaemonState state_ = DaemonState::kIdle;
  DaemonCounters counters_;
  std::uint32_t consecutive_identification_failures_ = 0;
  std::uint32_t consecutive_camera_errors_ = 0;
  std::uint32_t consecutive_failed_restarts_ = 0;
  bool serial_open_ = true;
  bool serial_lost_ = false;

  // What the last frame's time scales rested on (a TimeWarning, or kTimeRefusedState plus the
  // AstrometryError), to log changes only.
  static constexpr int kTimeStateUnknown = -1;
  static constexpr int kTimeRefusedState = 100;
  int logged_time_state_ = kTimeStateUnknown;

  std::optional<std::int64_t> utc_minus_monotonic_ns_;  // from GNSS ZDA / RMC
  std::optional<std::int64_t> last_output_utc_ns_;
  std::array<InsSample, kInsHistory> ins_{};
  std::size_t ins_count_ = 0;
  std::size_t ins_next_ = 0;
  std::optional<Eigen::Matrix3d> latest_ins_;
  InsTracker ins_tracker_;
  std::optional<ExposureIns> frame_ins_;  // the INS of the frame being processed, when valid
  InsState logged_ins_state_ = InsState::kValid;
  bool ins_logged_ = false;
  double logged_offset_s_ = 0.0;
  bool offset_logged_ = false;
  // Timed exposures: off for good once the camera says it cannot; the mid-exposure time (seconds
  // of the UTC day) of the frame being processed and the exposure it was planned with.
  bool calibration_skip_logged_ = false;  // this calibration session's skip is logged
  bool exposures_on_command_ = true;
  bool exposure_planned_ = false;
  double frame_mid_seconds_of_day_ = 0.0;
  std::uint32_t frame_exposure_us_ = 0;

  // The lost-in-space deadline of the frame being processed, polled through the clock: the
  // solver's first poll sets it (the prior search before it takes its own time).
  struct Deadline {
    const hal::Clock* clock = nullptr;
    std::int64_t limit_ns = 0;
    mutable std::int64_t at_monotonic_ns = 0;  // 0: not polled yet this frame
    static bool expired(const void* self);
  };
  Deadline deadline_;

  std::array<std::byte, kSerialChunkBytes> read_buffer_{};
  std::array<char, protocol::kMaxSentenceChars + 1> out_{};
  std::array<std::byte, store::kMaxCalibrationRecordBytes> record_{};
  std::array<char, 64> reason_{};
  std::array<char, 192> refusal_reason_{};  // the log line of an attitude refused
  bool refusing_ = false;                   // the previous frame's attitude was refused
  std::array<StarPair, kMaxStars> calibration_pairs_{};  // the per-frame gate of a calibration
  std::array<double, kMaxStars> calibration_residuals_{};

  DarkTake dark_take_;
  DarkPixelMap dark_map_;
  std::uint32_t dark_sequence_ = 0;
  bool dark_applied_ = false;  // the last frame had the map applied
  bool dark_mismatch_logged_ = false;
  hal::FrameView dark_view_;       // the last frame with the map applied (in dark_frame_)
  hal::FrameView luminance_view_;  // the last Bayer frame equalised (in dark_frame_)
  bool bayer_failure_logged_ = false;
  // 16-bit pixels: the centroider needs rows on a 2-byte boundary.
  alignas(8) std::array<std::byte, hal::kFrameCapacityBytes> dark_frame_{};
  std::array<std::byte, store::kMaxDarkMapRecordBytes> dark_record_{};
  std::array<char, 160> dark_reason_{};
};

}  // namespace zenith::firmware::daemon
