#include "firmware/daemon/daemon.h"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <numbers>

#include "calib/frames.h"
#include "firmware/daemon/daemon_log.h"

namespace zenith::firmware::daemon {

void log_event(const char* format, ...) {
  std::va_list args;
  va_start(args, format);
  std::fputs("zenithd: ", stderr);
  std::vfprintf(stderr, format, args);
  std::fputc('\n', stderr);
  va_end(args);
}

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kRadToArcsec = 180.0 / std::numbers::pi * 3600.0;
constexpr std::int64_t kNsPerS = 1'000'000'000;
constexpr double kSecondsPerDay = 86400.0;

// Days since 1970-01-01 of a proleptic Gregorian date (Hinnant's days_from_civil).
std::int64_t days_from_civil(int year, int month, int day) {
  year -= month <= 2 ? 1 : 0;
  const int era = (year >= 0 ? year : year - 399) / 400;
  const int year_of_era = year - era * 400;
  const int day_of_year = (153 * (month + (month > 2 ? -3 : 9)) + 2) / 5 + day - 1;
  const int day_of_era = year_of_era * 365 + year_of_era / 4 - year_of_era / 100 + day_of_year;
  return std::int64_t{era} * 146097 + day_of_era - 719468;
}

double seconds_of_day(std::int64_t utc_unix_ns) {
  constexpr std::int64_t kNsPerDay = 86'400 * kNsPerS;
  std::int64_t rest = utc_unix_ns % kNsPerDay;
  if (rest < 0) rest += kNsPerDay;
  return static_cast<double>(rest) * 1e-9;
}

Eigen::Matrix3d r_base_from_ned_deg(double heading_deg, double pitch_deg, double roll_deg) {
  return calib::r_base_from_ned({heading_deg * kDeg, pitch_deg * kDeg, roll_deg * kDeg});
}

protocol::NakCode nak_of(store::StoreError error) {
  switch (error) {
    case store::StoreError::kNoCalibration:
      return protocol::NakCode::kNoCalibration;
    case store::StoreError::kNoPrevious:
      return protocol::NakCode::kNoPrevious;
    default:
      return protocol::NakCode::kStoreFailed;
  }
}

}  // namespace

const char* to_string(DaemonError error) {
  switch (error) {
    case DaemonError::kStore:
      return "calibration store could not be mounted";
    case DaemonError::kCamera:
      return "camera did not start";
  }
  return "unknown error";
}

const char* to_string(DaemonState state) {
  switch (state) {
    case DaemonState::kIdle:
      return "idle";
    case DaemonState::kTracking:
      return "tracking";
    case DaemonState::kCalibrating:
      return "calibrating";
    case DaemonState::kLost:
      return "lost";
    case DaemonState::kCameraFault:
      return "camera fault";
  }
  return "unknown";
}

Daemon::Daemon(const catalog::CatalogView& catalog, hal::Camera& camera, hal::SerialPort& serial,
               hal::Flash& flash, const hal::Clock& clock, const DaemonConfig& config,
               const catalog::PatternDatabaseView* patterns)
    : catalog_(catalog),
      camera_(camera),
      serial_(serial),
      clock_(clock),
      config_(config),
      store_(flash),
      pipeline_(catalog_, config.pipeline, patterns),
      ins_tracker_(config.ins) {
  deadline_.clock = &clock_;
  deadline_.limit_ns = static_cast<std::int64_t>(config.lost_in_space_deadline_s * 1e9);
  const calib::Optics& o = config.pipeline.optics;
  settings_.optics.focal_length_mm = o.focal_length_mm;
  settings_.optics.pixel_pitch_x_um = o.pixel_pitch_x_mm * 1000.0;
  settings_.optics.pixel_pitch_y_um = o.pixel_pitch_y_mm * 1000.0;
  params_.optics = o;
}

Status<DaemonError> Daemon::start() {
  const auto mounted = store_.mount();
  if (!mounted.ok()) {
    if (mounted.error() != store::StoreError::kFlash) {
      log_event("flash: %s", store::to_string(mounted.error()));
      return DaemonError::kStore;
    }
    log_event("flash: a slot could not be read (%s); using the others",
              hal::to_string(store_.last_flash_error()));
  }
  const auto key = store_.load_maintenance_key();
  if (key.ok()) {
    policy_.set_key(*key);
  } else {
    log_event("no maintenance code stored: UNLOCK is refused");
  }
  load_active_calibration();
  load_dark_map();
  const hal::HalError started = camera_.start();
  if (started != hal::HalError::kNone) {
    const char* detail = camera_.last_error_detail();
    log_event("camera: %s%s%s", hal::to_string(started), detail[0] != '\0' ? ": " : "", detail);
    return DaemonError::kCamera;
  }
  return Status<DaemonError>::success();
}

void Daemon::stop() { camera_.stop(); }

bool Daemon::Deadline::expired(const void* self) {
  const auto* d = static_cast<const Deadline*>(self);
  const std::int64_t now_ns = d->clock->monotonic_ns();
  if (d->at_monotonic_ns == 0) d->at_monotonic_ns = now_ns + d->limit_ns;
  return now_ns >= d->at_monotonic_ns;
}

StepOutcome Daemon::step() {
  // In a camera fault the serial wait paces the restarts.
  poll_serial(state_ == DaemonState::kCameraFault ? config_.camera_timeout_ms
                                                  : config_.serial_timeout_ms);
  if (serial_lost_) return StepOutcome::kSerialLost;
  if (state_ == DaemonState::kCameraFault) {
    camera_.stop();
    ++counters_.camera_restarts;
    const hal::HalError restarted = camera_.start();
    if (restarted != hal::HalError::kNone) {
      ++consecutive_failed_restarts_;
      const char* detail = camera_.last_error_detail();
      log_event("camera restart failed: %s%s%s", hal::to_string(restarted),
                detail[0] != '\0' ? ": " : "", detail);
      return consecutive_failed_restarts_ >= config_.max_failed_restarts ? StepOutcome::kCameraLost
                                                                         : StepOutcome::kContinue;
    }
    log_event("camera restarted");
    state_ = DaemonState::kIdle;
    consecutive_camera_errors_ = 0;
    consecutive_failed_restarts_ = 0;
  }
  hal::FrameView frame;
  const hal::HalError got = camera_.next_frame(frame, config_.camera_timeout_ms);
  switch (got) {
    case hal::HalError::kNone:
      process_frame(frame);
      if (config_.timed_exposures) plan_next_exposure(frame);
      camera_.release_frame();
      break;
    case hal::HalError::kTimeout:
    case hal::HalError::kWouldBlock:
    case hal::HalError::kInterrupted:
      break;
    case hal::HalError::kEndOfStream:
      log_event("camera: end of stream after %llu frames",
                static_cast<unsigned long long>(counters_.frames));
      return StepOutcome::kFinished;
    default:
      camera_failed(got);
      break;
  }
  if (config_.max_frames != 0 && counters_.frames >= config_.max_frames) {
    return StepOutcome::kFinished;
  }
  return StepOutcome::kContinue;
}

// ---------------------------------------------------------------------------- serial input

void Daemon::poll_serial(int timeout_ms) {
  if (!serial_open_) return;
  for (int chunk = 0; chunk < kMaxSerialChunksPerStep; ++chunk) {
    std::size_t bytes = 0;
    const hal::HalError error = serial_.read(read_buffer_, bytes, timeout_ms);
    for (std::size_t i = 0; i < bytes; ++i) {
      if (const auto line = assembler_.push(read_buffer_[i])) handle_line(*line);
    }
    if (error == hal::HalError::kEndOfStream) {
      log_event("serial: end of input; running on without it");
      serial_open_ = false;
      return;
    }
    if (error == hal::HalError::kDeviceLost) {
      log_event("serial: line lost");
      serial_lost_ = true;
      return;
    }
    if (error != hal::HalError::kNone || bytes == 0) return;
    timeout_ms = 0;  // take what is already there, do not wait again
  }
}

void Daemon::handle_line(std::string_view line) {
  const auto sentence = protocol::parse_sentence(line);
  if (!sentence.ok()) {
    ++counters_.rejected_sentences;
    return;
  }
  const protocol::Sentence& s = *sentence;
  bool parsed = true;
  switch (s.type) {
    case protocol::SentenceType::kZda: {
      const auto zda = protocol::parse_zda(s);
      if ((parsed = zda.ok())) set_utc(zda->utc_date, zda->utc_time);
      break;
    }
    case protocol::SentenceType::kRmc: {
      const auto rmc = protocol::parse_rmc(s);
      if ((parsed = rmc.ok()) && rmc->valid) {
        set_utc(rmc->utc_date, rmc->utc_time);
        if (rmc->position) {
          settings_.site.latitude_deg = rmc->position->latitude_deg;
          settings_.site.longitude_deg = rmc->position->longitude_deg;
        }
      }
      break;
    }
    case protocol::SentenceType::kGga: {
      const auto gga = protocol::parse_gga(s);
      if ((parsed = gga.ok()) && gga->fix_quality > 0 && gga->position) {
        settings_.site.latitude_deg = gga->position->latitude_deg;
        settings_.site.longitude_deg = gga->position->longitude_deg;
        settings_.site.height_m = gga->ellipsoidal_height_m();
      }
      break;
    }
    case protocol::SentenceType::kPashr: {
      const auto a = protocol::parse_pashr(s);
      if ((parsed = a.ok())) add_pashr(*a);
      break;
    }
    case protocol::SentenceType::kPrdid: {
      const auto a = protocol::parse_prdid(s);
      if ((parsed = a.ok())) {
        // No time in the sentence: stamped at reception when GNSS time is known.
        std::optional<double> stamp;
        if (utc_minus_monotonic_ns_) {
          stamp = seconds_of_day(clock_.monotonic_ns() + *utc_minus_monotonic_ns_);
        }
        add_ins(r_base_from_ned_deg(a->heading_deg, a->pitch_deg, a->roll_deg), stamp);
      }
      break;
    }
    case protocol::SentenceType::kPzen:
      handle_command(s);
      break;
    case protocol::SentenceType::kUnknown:
      break;
  }
  if (!parsed) ++counters_.rejected_sentences;
}

void Daemon::set_utc(const protocol::UtcDate& date, const protocol::UtcTimeOfDay& time) {
  const std::int64_t days = days_from_civil(date.year, date.month, date.day);
  const std::int64_t utc_ns = days * 86'400 * kNsPerS + std::llround(time.seconds_of_day() * 1e9);
  utc_minus_monotonic_ns_ = utc_ns - clock_.monotonic_ns();
}

void Daemon::add_ins(const Eigen::Matrix3d& r_base_from_ned,
                     std::optional<double> utc_seconds_of_day) {
  latest_ins_ = r_base_from_ned;
  InsSample& sample = ins_[ins_next_];
  sample.r_base_from_ned = r_base_from_ned;
  sample.timed = utc_seconds_of_day.has_value();
  sample.utc_seconds_of_day = utc_seconds_of_day.value_or(0.0);
  ins_next_ = (ins_next_ + 1) % kInsHistory;
  ins_count_ = std::min(ins_count_ + 1, kInsHistory);
}

std::optional<Eigen::Matrix3d> Daemon::ins_at(double utc_seconds_of_day) const {
  std::optional<Eigen::Matrix3d> best;
  double best_offset_s = config_.max_ins_offset_s;
  for (std::size_t i = 0; i < ins_count_; ++i) {
    const InsSample& sample = ins_[i];
    if (!sample.timed) continue;
    const double offset_s =
        std::abs(std::remainder(sample.utc_seconds_of_day - utc_seconds_of_day, kSecondsPerDay));
    if (offset_s <= best_offset_s) {
      best_offset_s = offset_s;
      best = sample.r_base_from_ned;
    }
  }
  return best;
}

Eigen::Matrix3d Daemon::prior_r_base_from_ned() const {
  if (session_.kind() == protocol::CalibrationKind::kFactory) return factory_r_base_from_ned_;
  if (latest_ins_) return *latest_ins_;
  const protocol::BaseAttitudeDeg& b = settings_.base;
  return r_base_from_ned_deg(b.heading_deg, b.pitch_deg, b.roll_deg);
}

// ---------------------------------------------------------------------------- commands

void Daemon::nak(protocol::CommandId id, protocol::NakCode code) {
  ++counters_.naks;
  send(protocol::format_nak(out_, id, code));
}

void Daemon::handle_command(const protocol::Sentence& sentence) {
  // Our own output sentences echoed back by the line are not commands: never answer them.
  if (protocol::is_device_output(sentence)) return;
  ++counters_.commands;
  const auto parsed = protocol::parse_command(sentence);
  if (!parsed.ok()) {
    nak(protocol::identify_command(sentence), parsed.error());
    return;
  }
  const protocol::Command& command = *parsed;
  const std::int64_t now_ns = clock_.monotonic_ns();
  if (const auto allowed = policy_.authorize(command.id, now_ns); !allowed.ok()) {
    nak(command.id, allowed.error());
    return;
  }
  switch (command.id) {
    case protocol::CommandId::kUnlock: {
      const auto unlocked = policy_.unlock(command.unlock_code(), now_ns);
      if (!unlocked.ok()) {
        log_event("UNLOCK refused: %s", protocol::to_string(unlocked.error()));
        nak(command.id, unlocked.error());
        return;
      }
      send(protocol::format_ack(out_, command, settings_));
      return;
    }
    case protocol::CommandId::kCalFactory:
    case protocol::CommandId::kCalSelf:
    case protocol::CommandId::kCalStatus:
    case protocol::CommandId::kCalAbort:
    case protocol::CommandId::kCalGet:
    case protocol::CommandId::kCalRestore:
      handle_calibration_command(command);
      return;
    case protocol::CommandId::kDarkTake:
    case protocol::CommandId::kDarkClear:
    case protocol::CommandId::kDarkStatus:
      handle_dark_command(command);
      return;
    default:
      if (command.id == protocol::CommandId::kSetOptics && session_.active()) {
        nak(command.id, protocol::NakCode::kBusy);
        return;
      }
      protocol::apply_setting(command, settings_);
      send(protocol::format_ack(out_, command, settings_));
      return;
  }
}

void Daemon::handle_calibration_command(const protocol::Command& command) {
  switch (command.id) {
    case protocol::CommandId::kCalFactory:
    case protocol::CommandId::kCalSelf: {
      if (session_.active() || dark_take_.taking()) {
        nak(command.id, protocol::NakCode::kBusy);
        return;
      }
      const bool factory = command.id == protocol::CommandId::kCalFactory;
      session_.begin(
          factory ? protocol::CalibrationKind::kFactory : protocol::CalibrationKind::kSelf,
          command.calibration);
      const protocol::BaseAttitudeDeg& b = settings_.base;
      factory_r_base_from_ned_ = r_base_from_ned_deg(b.heading_deg, b.pitch_deg, b.roll_deg);
      state_ = DaemonState::kCalibrating;
      calibration_skip_logged_ = false;
      log_event("%s calibration started: model %u, %u frames, spacing %.1f s",
                factory ? "factory" : "self", static_cast<unsigned>(command.calibration.model),
                static_cast<unsigned>(command.calibration.frames), command.calibration.spacing_s);
      send(protocol::format_ack(out_, command, settings_));
      return;
    }
    case protocol::CommandId::kCalStatus:
      send(protocol::format_cal_status(out_, session_.progress()));
      return;
    case protocol::CommandId::kCalAbort: {
      if (!session_.active()) {
        nak(command.id, protocol::NakCode::kNotCalibrating);
        return;
      }
      const protocol::CalibrationKind kind = session_.kind();
      session_.end();
      if (kind == protocol::CalibrationKind::kFactory) policy_.lock();
      state_ = DaemonState::kIdle;
      send(protocol::format_ack(out_, command, settings_));
      calibration_failed(0, 0.0, 0.0, "aborted");
      return;
    }
    case protocol::CommandId::kCalGet:
      if (!calibrated_) {
        nak(command.id, protocol::NakCode::kNoCalibration);
        return;
      }
      send_calibration_get();
      return;
    case protocol::CommandId::kCalRestore: {
      if (session_.active()) {
        nak(command.id, protocol::NakCode::kBusy);
        return;
      }
      const auto restored = store_.restore_previous();
      if (!restored.ok()) {
        log_event("CAL,RESTORE: %s", store::to_string(restored.error()));
        nak(command.id, nak_of(restored.error()));
        return;
      }
      load_active_calibration();
      send(protocol::format_ack(out_, command, settings_));
      return;
    }
    default:
      return;
  }
}

void Daemon::send_calibration_get() {
  const bool fourteen = params_.model.model == calib::CalibrationModel::kFourteenParameter;
  protocol::CalibrationSummary summary;
  summary.kind = store_.active().origin == store::CalibrationOrigin::kSelf
                     ? protocol::CalibrationKind::kSelf
                     : protocol::CalibrationKind::kFactory;
  summary.sequence = calibration_sequence_;
  summary.model = fourteen ? protocol::CalibrationModel::kFourteenParameter
                           : protocol::CalibrationModel::kSixParameter;
  summary.stars_used = params_.stars_used;
  summary.rms_radial_px = params_.rms_px;
  summary.per_axis_stored = params_.axis_rms.has_value();
  if (params_.axis_rms) {
    summary.rms_ra_arcsec = params_.axis_rms->ra_arcsec;
    summary.rms_dec_arcsec = params_.axis_rms->dec_arcsec;
    summary.rms_x_px = params_.axis_rms->x_px;
    summary.rms_y_px = params_.axis_rms->y_px;
  }
  const calib::ModelParams& m = params_.model;
  const double values[] = {m.a,   m.b,   m.c,   m.d,   m.e,   m.f,   m.k14,
                           m.k15, m.k16, m.k17, m.k24, m.k25, m.k26, m.k27};
  summary.parameter_count = fourteen ? 14 : 6;
  send(protocol::format_cal_get(out_, summary));
  for (std::uint32_t i = 0; i < summary.parameter_count; ++i) {
    send(protocol::format_cal_param(out_, summary.sequence, i, values[i]));
  }
}

// ---------------------------------------------------------------------------- frames

void Daemon::camera_failed(hal::HalError error) {
  // No frame, no exposure: the last frame's INS attitudes, rate, exposure and streaks are not
  // this moment's.
  forget_last_frame();
  ++counters_.camera_errors;
  ++consecutive_camera_errors_;
  if (error == hal::HalError::kFrameDropped) ++counters_.dropped_frames;
  protocol::AttitudeReport fault;
  fault.status = protocol::AttitudeStatus::kCameraFault;
  fault.calibration_sequence = calibration_sequence_;
  if (utc_minus_monotonic_ns_) {
    fault.utc_seconds_of_day = seconds_of_day(clock_.monotonic_ns() + *utc_minus_monotonic_ns_);
  }
  report(fault);
  if (state_ != DaemonState::kCameraFault &&
      consecutive_camera_errors_ >= config_.restart_camera_after_errors) {
    log_event("camera: %s, %u times in a row: restarting", hal::to_string(error),
              static_cast<unsigned>(consecutive_camera_errors_));
    state_ = DaemonState::kCameraFault;
  }
}

void Daemon::forget_last_frame() {
  frame_ins_.reset();
  frame_exposure_us_ = 0;
  stars_.motion = {};
}

void Daemon::process_frame(const hal::FrameView& frame) {
  // Set again by ins_for_frame; a frame refused before it (no time) has no INS of its own.
  forget_last_frame();
  ++counters_.frames;
  counters_.dropped_frames += frame.dropped_before;
  consecutive_camera_errors_ = 0;
  protocol::AttitudeReport out;
  out.calibration_sequence = calibration_sequence_;
  out.status = protocol::AttitudeStatus::kNoSolution;
  // A frame of a dark take (lens capped) gives no attitude: status 2.
  const bool dark_take_frame = dark_take_.taking();
  if (dark_take_frame) take_dark_frame(frame);

  std::int64_t utc_ns = 0;
  if (frame.has_utc) {
    utc_ns = frame.utc_mid_unix_ns;
  } else if (utc_minus_monotonic_ns_) {
    utc_ns = frame.monotonic_mid_ns + *utc_minus_monotonic_ns_;
  } else {
    ++counters_.frames_without_time;
    report(out);
    return;
  }
  out.utc_seconds_of_day = seconds_of_day(utc_ns);
  frame_mid_seconds_of_day_ = out.utc_seconds_of_day;
  frame_exposure_us_ = frame.exposure_us;
  if (dark_take_frame) {
    if (output_due(utc_ns)) report(out);
    return;
  }

  FrameContext context;
  catalog::ObservingConditions& c = context.conditions;
  c.utc = catalog::utc_from_unix_ns(utc_ns);
  c.tai_minus_utc_s = settings_.tai_minus_utc_s;
  c.dut1_s = settings_.dut1_s;
  c.site.latitude_rad = settings_.site.latitude_deg * kDeg;
  c.site.east_longitude_rad = settings_.site.longitude_deg * kDeg;
  c.site.height_m = settings_.site.height_m;
  c.weather.pressure_hpa = settings_.weather.pressure_hpa;
  c.weather.temperature_c = settings_.weather.temperature_c;
  c.weather.relative_humidity = settings_.weather.relative_humidity;
  const auto time = catalog::time_scales(c);
  out.time_flag = time_flag(time);
  log_time_change(time);
  if (!time.ok()) {
    if (output_due(utc_ns)) report(out);
    return;
  }
  context.r_base_from_ned = prior_r_base_from_ned();
  ins_for_frame(frame, out.utc_seconds_of_day, context);
  deadline_.at_monotonic_ns = 0;
  context.lost_in_space_deadline = {&Deadline::expired, &deadline_};

  // A stored calibration tightens identification to its residual scale; a calibration run
  // identifies with the nominal optics (the stored calibration may be what is being replaced).
  pipeline_.set_identification_calibration(calibrated_ && !session_.active() ? &params_ : nullptr);
  const auto processed = pipeline_.process(prepared(frame), context, stars_);
  // The centroider's and the catalog's exclusions, once the frame was centroided.
  out.has_exclusions = processed.ok() || processed.error() != PipelineError::kCentroiding;
  out.excluded_blend = static_cast<std::uint32_t>(stars_.excluded.blend);
  out.excluded_edge = static_cast<std::uint32_t>(stars_.excluded.edge);
  out.excluded_saturated = static_cast<std::uint32_t>(stars_.excluded.saturated);
  if (!processed.ok() && processed.error() == PipelineError::kIdentificationConflict) {
    out.status = protocol::AttitudeStatus::kRefused;
    ++counters_.attitudes_refused;
    if (!refusing_) log_event("attitude refused: %s", to_string(processed.error()));
    refusing_ = true;
  }
  if (!processed.ok()) {
    ++counters_.identification_failures;
    ++consecutive_identification_failures_;
    if (consecutive_identification_failures_ == config_.lost_after_failures) {
      log_event("lost: %s, %u frames in a row", to_string(processed.error()),
                static_cast<unsigned>(consecutive_identification_failures_));
      pipeline_.reset_tracking();
      if (!session_.active()) state_ = DaemonState::kLost;
    }
    if (output_due(utc_ns)) report(out);
    return;
  }
  consecutive_identification_failures_ = 0;
  if (stars_.identified_by == IdentifiedBy::kLostInSpace) {
    ++counters_.lost_in_space;
    // An event when it ends a search (start-up, lost); tracking follows on the next frames.
    if (state_ != DaemonState::kTracking) {
      log_event("identified lost in space: %u stars, log10 P(false) %.0f",
                static_cast<unsigned>(stars_.stars.size()), stars_.log10_false_match_probability);
    }
  }

  const auto attitude = pipeline_.attitude(stars_, params_);
  out.excluded_outlier = static_cast<std::uint32_t>(pipeline_.last_outliers());
  if (attitude.ok()) {
    const calib::BaseAttitude& a = attitude->attitude;
    constexpr double kRadToDeg = 180.0 / std::numbers::pi;
    out.heading_deg = a.heading_rad * kRadToDeg;
    out.pitch_deg = a.pitch_rad * kRadToDeg;
    out.roll_deg = a.roll_rad * kRadToDeg;
    out.sigma_heading_deg = attitude->sigma_hpr_rad(0) * kRadToDeg;
    out.sigma_pitch_deg = attitude->sigma_hpr_rad(1) * kRadToDeg;
    out.sigma_roll_deg = attitude->sigma_hpr_rad(2) * kRadToDeg;
    out.stars = static_cast<std::uint32_t>(attitude->stars);
    constexpr double kRadToArcsec = kRadToDeg * 3600.0;
    out.protection_tilt_arcsec = pipeline_.last_protection().tilt_rad * kRadToArcsec;
    out.protection_heading_arcsec = pipeline_.last_protection().heading_rad * kRadToArcsec;
    out.status = calibrated_ ? protocol::AttitudeStatus::kBase : protocol::AttitudeStatus::kCamera;
    ins_after_attitude(*attitude, out);
    ++counters_.attitudes;
    if (!session_.active()) state_ = DaemonState::kTracking;
    refusing_ = false;
  } else if (attitude.error() == PipelineError::kInconsistentResiduals ||
             attitude.error() == PipelineError::kFaultDetected ||
             attitude.error() == PipelineError::kNoProtectionLevel ||
             attitude.error() == PipelineError::kTooUncertain) {
    out.status = protocol::AttitudeStatus::kRefused;
    out.stars = static_cast<std::uint32_t>(stars_.stars.size());
    ++counters_.attitudes_refused;
    // Every frame says status 4; the log says why once per run of refused frames.
    if (!refusing_) {
      // consistency_reason() also words kTooUncertain (the sigma, its axis and the limit).
      if (attitude.error() == PipelineError::kInconsistentResiduals ||
          attitude.error() == PipelineError::kTooUncertain) {
        pipeline_.consistency_reason(refusal_reason_);
      } else {
        pipeline_.protection_reason(refusal_reason_);
      }
      log_event("attitude refused: %s", refusal_reason_.data());
    }
    refusing_ = true;
    // The identification that gave it is not tracked on.
    pipeline_.reset_tracking();
  }
  if (output_due(utc_ns)) report(out);
  if (session_.active()) feed_calibration(utc_ns, out.utc_seconds_of_day);
}

protocol::TimeFlag Daemon::time_flag(
    const Result<catalog::TimeScales, catalog::AstrometryError>& time) {
  if (!time.ok()) {
    return time.error() == catalog::AstrometryError::kTimeScalesNeeded
               ? protocol::TimeFlag::kTimeScalesNeeded
               : protocol::TimeFlag::kKnown;
  }
  switch (time->warning) {
    case catalog::TimeWarning::kNone:
      return protocol::TimeFlag::kKnown;
    case catalog::TimeWarning::kTaiMinusUtcPastTable:
      return protocol::TimeFlag::kTaiMinusUtcPastTable;
    case catalog::TimeWarning::kOperatorTimeScales:
      return protocol::TimeFlag::kOperatorTimeScales;
  }
  return protocol::TimeFlag::kKnown;
}

void Daemon::log_time_change(const Result<catalog::TimeScales, catalog::AstrometryError>& time) {
  // One line when what the time scales rest on changes, not every frame.
  const int state = time.ok() ? static_cast<int>(time->warning)
                              : kTimeRefusedState + static_cast<int>(time.error());
  if (state == logged_time_state_) return;
  const bool first = logged_time_state_ == kTimeStateUnknown;
  logged_time_state_ = state;
  const catalog::CalendarDay& last = catalog::kLastDayOfDefaultTimeScales;
  if (!time.ok()) {
    const std::string_view why = catalog::to_string(time.error());
    if (time.error() == catalog::AstrometryError::kTimeScalesNeeded) {
      log_event(
          "time: frames dated after %04d-%02d-%02d are refused without TAI - UTC and "
          "UT1 - UTC: send $PZEN,SET,TIME,<tai_utc_s>,<dut1_s> (TAI - UTC from IERS "
          "Bulletin C, UT1 - UTC from Bulletin A); ATT status 2, time flag 3",
          last.year, last.month, last.day);
    } else {
      log_event("time: the frame's time was refused: %.*s", static_cast<int>(why.size()),
                why.data());
    }
    return;
  }
  const catalog::TimeScales& t = *time;
  switch (t.warning) {
    case catalog::TimeWarning::kNone:
      if (!first) {
        log_event("time: TAI - UTC %.0f s, UT1 - UTC %.4f s (no time warning)", t.tai_minus_utc_s,
                  t.dut1_s);
      }
      return;
    case catalog::TimeWarning::kTaiMinusUtcPastTable:
      log_event(
          "time: warning: frame dated %04d-%02d-%02d is past ERFA's leap-second table; "
          "TAI - UTC taken as its last value, %.0f s, which misses any leap second "
          "announced since: send $PZEN,SET,TIME,<tai_utc_s>,<dut1_s> from IERS Bulletins C "
          "and A; ATT time flag 1",
          t.utc_day.year, t.utc_day.month, t.utc_day.day, t.tai_minus_utc_s);
      return;
    case catalog::TimeWarning::kOperatorTimeScales:
      log_event(
          "time: warning: frame dated %04d-%02d-%02d is after %04d-%02d-%02d; TAI - UTC "
          "%.0f s and UT1 - UTC %.4f s are SET,TIME's values alone: keep them current "
          "from IERS Bulletins C and A; ATT time flag 2",
          t.utc_day.year, t.utc_day.month, t.utc_day.day, last.year, last.month, last.day,
          t.tai_minus_utc_s, t.dut1_s);
      return;
  }
}

void Daemon::feed_calibration(std::int64_t utc_unix_ns, double utc_seconds_of_day) {
  Eigen::Matrix3d r_base_from_ned = factory_r_base_from_ned_;
  if (session_.kind() == protocol::CalibrationKind::kSelf) {
    // At sea only frames whose motion is well known: round stars (a streak's position along
    // itself is known to a fraction of a pixel at best, and its mid-exposure time rests on the
    // rate), and, on a moving base, an INS clock offset already applied (40 ms at 1 deg/s is
    // 144" of base attitude, which the calibration would absorb into its mounting).
    if (stars_.motion.streaked) {
      log_calibration_skip("streaked (the base turned during the exposure)");
      return;
    }
    if (frame_ins_ && !ins_tracker_.clock_offset().applied &&
        frame_ins_->rate_base_rad_per_s.norm() > config_.max_self_calibration_rate_rad_per_s) {
      log_calibration_skip("the base turns and the INS clock offset is not yet known");
      return;
    }
    // The INS stream's mid-exposure attitude; else (an INS too sparse to fit) a sample at the
    // frame's time, unless the INS jumped or disagrees. Never a stale or faulted one.
    std::optional<Eigen::Matrix3d> ins;
    if (frame_ins_) {
      ins = frame_ins_->r_base_from_ned_mid;
    } else if (const InsState s = ins_tracker_.state();
               s != InsState::kJump && s != InsState::kDisagrees) {
      ins = ins_at(utc_seconds_of_day);
    }
    if (!ins) return;  // no INS attitude for this frame's time: not usable
    r_base_from_ned = *ins;
  }
  session_.offer(stars_, r_base_from_ned, utc_unix_ns, config_.pipeline);
  if (session_.complete()) finish_calibration(utc_unix_ns);
}

void Daemon::log_calibration_skip(const char* why) {
  ++counters_.calibration_frames_skipped;
  // Once per session: at sea most frames may be skipped.
  if (calibration_skip_logged_) return;
  calibration_skip_logged_ = true;
  log_event("self-calibration: frame skipped: %s; waiting for a frame of round stars", why);
}

void Daemon::calibration_failed(std::uint32_t stars_used, double rms_ra_arcsec,
                                double rms_dec_arcsec, std::string_view reason) {
  ++counters_.calibrations_failed;
  log_event("calibration failed: %.*s", static_cast<int>(reason.size()), reason.data());
  protocol::CalibrationDone done;
  done.valid = false;
  done.stars_used = stars_used;
  done.rms_ra_arcsec = rms_ra_arcsec;
  done.rms_dec_arcsec = rms_dec_arcsec;
  done.reason = reason;
  send(protocol::format_cal_done(out_, done));
}

void Daemon::finish_calibration(std::int64_t utc_unix_ns) {
  const protocol::CalibrationKind kind = session_.kind();
  const auto solved = session_.solve(optics(), workspace_, solution_);
  session_.end();
  if (kind == protocol::CalibrationKind::kFactory) policy_.lock();
  state_ = DaemonState::kTracking;
  if (!solved.ok()) {
    calibration_failed(0, 0.0, 0.0, calib::to_string(solved.error()));
    return;
  }
  const calib::QualityReport& q = solution_.quality;
  const auto stars_used = static_cast<std::uint32_t>(q.stars_used);
  if (!q.valid()) {
    // The reasons as words, e.g. "rms too high, too many rejected".
    std::size_t length = 0;
    for (std::uint32_t bit = 1; bit != 0 && bit <= q.invalid_reasons; bit <<= 1) {
      if ((q.invalid_reasons & bit) == 0) continue;
      const std::string_view word = calib::to_string(static_cast<calib::InvalidReason>(bit));
      const std::size_t room = reason_.size() - length;
      const int written =
          std::snprintf(reason_.data() + length, room, "%s%.*s", length == 0 ? "" : " ",
                        static_cast<int>(word.size()), word.data());
      if (written < 0 || static_cast<std::size_t>(written) >= room) break;
      length += static_cast<std::size_t>(written);
    }
    calibration_failed(stars_used, q.d_alpha_arcsec.rms, q.d_delta_arcsec.rms,
                       {reason_.data(), length});
    return;
  }
  const calib::CalibrationParams params =
      calib::CalibrationParams::from_solution(solution_, optics(), utc_unix_ns / kNsPerS);
  // Each frame must fit the calibration it made, as a frame of attitude must (the gate).
  const CalibrationFramesTest frames_test =
      test_calibration_frames(session_.stars(), session_.snr(), session_.frame_count(), params,
                              config_.pipeline, calibration_pairs_, calibration_residuals_);
  if (!frames_test.consistent) {
    format_consistency_reason(frames_test.test, true, refusal_reason_);
    log_event("calibration frame %u: %s", static_cast<unsigned>(frames_test.failed_frame),
              refusal_reason_.data());
    std::snprintf(reason_.data(), reason_.size(), "frame %u inconsistent: %.1f\" RMS vs %.1f\"",
                  static_cast<unsigned>(frames_test.failed_frame),
                  frames_test.test.residual_rms_rad * kRadToArcsec,
                  frames_test.test.expected_rms_rad * kRadToArcsec);
    calibration_failed(stars_used, q.d_alpha_arcsec.rms, q.d_delta_arcsec.rms, reason_.data());
    return;
  }
  std::span<std::byte, calib::kCalibrationRecordSize> record{record_.data(),
                                                             calib::kCalibrationRecordSize};
  params.serialise(record);
  const auto saved = kind == protocol::CalibrationKind::kFactory ? store_.save_factory(record)
                                                                 : store_.save_self(record);
  if (!saved.ok()) {
    calibration_failed(stars_used, q.d_alpha_arcsec.rms, q.d_delta_arcsec.rms,
                       store::to_string(saved.error()));
    return;
  }
  load_active_calibration();
  ++counters_.calibrations_stored;
  log_event("calibration stored: sequence %u, %u stars, rms %.3f px",
            static_cast<unsigned>(calibration_sequence_), static_cast<unsigned>(stars_used),
            q.rms_px);
  protocol::CalibrationDone done;
  done.valid = true;
  done.stars_used = stars_used;
  done.rms_ra_arcsec = q.d_alpha_arcsec.rms;
  done.rms_dec_arcsec = q.d_delta_arcsec.rms;
  send(protocol::format_cal_done(out_, done));
}

void Daemon::load_active_calibration() {
  calibrated_ = false;
  calibration_sequence_ = 0;
  params_ = calib::CalibrationParams{};
  params_.optics = config_.pipeline.optics;
  if (!store_.calibrated()) {
    log_event("no calibration stored: attitude is the camera's (ATT status 1)");
    return;
  }
  const auto length = store_.read_active(record_);
  if (!length.ok()) {
    log_event("stored calibration unreadable: %s", store::to_string(length.error()));
    return;
  }
  const auto parsed = calib::CalibrationParams::parse({record_.data(), *length});
  if (!parsed.ok()) {
    const std::string_view why = calib::to_string(parsed.error());
    log_event("stored calibration rejected: %.*s", static_cast<int>(why.size()), why.data());
    return;
  }
  params_ = *parsed;
  calibrated_ = true;
  calibration_sequence_ = store_.active().sequence;
  log_event("calibration %u loaded (%s, %u stars)%s", static_cast<unsigned>(calibration_sequence_),
            store_.active().origin == store::CalibrationOrigin::kSelf ? "self" : "factory",
            static_cast<unsigned>(params_.stars_used),
            params_.axis_rms ? ""
                             : "; a version-1 record: no per-axis residual RMS stored, CAL,GET "
                               "leaves those fields empty");
}

calib::Optics Daemon::optics() const {
  calib::Optics o = config_.pipeline.optics;
  o.focal_length_mm = settings_.optics.focal_length_mm;
  o.pixel_pitch_x_mm = settings_.optics.pixel_pitch_x_um / 1000.0;
  o.pixel_pitch_y_mm = settings_.optics.pixel_pitch_y_um / 1000.0;
  return o;
}

// ---------------------------------------------------------------------------- output

bool Daemon::output_due(std::int64_t utc_unix_ns) {
  // 5% below the period, so that frame-time jitter does not skip a due output.
  const auto period_ns = static_cast<std::int64_t>(0.95e9 / settings_.rate_hz);
  if (last_output_utc_ns_ && utc_unix_ns >= *last_output_utc_ns_ &&
      utc_unix_ns - *last_output_utc_ns_ < period_ns) {
    return false;
  }
  last_output_utc_ns_ = utc_unix_ns;
  return true;
}

void Daemon::report(const protocol::AttitudeReport& report) {
  const protocol::OutputSelection& output = settings_.output;
  if (output.att) {
    send(protocol::format_att(out_, report));
    send(protocol::format_ati(out_, report));
    if (ins_tracker_.seen()) send_ins_report(report.utc_seconds_of_day);
  }
  if (output.hdt) send(protocol::format_hdt(out_, report));
  if (output.ths) send(protocol::format_ths(out_, report));
  if (output.pashr && report.has_angles()) send(protocol::format_pashr(out_, report));
}

void Daemon::send(const protocol::SentenceResult& sentence) {
  if (!sentence.ok()) {
    ++counters_.output_errors;
    return;
  }
  const std::string_view text = *sentence;
  const std::span<const std::byte> bytes{reinterpret_cast<const std::byte*>(text.data()),
                                         text.size()};
  if (serial_.write(bytes) != hal::HalError::kNone) ++counters_.output_errors;
}

}  // namespace zenith::firmware::daemon
