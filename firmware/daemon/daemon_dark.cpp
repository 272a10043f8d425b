// The daemon's dark-frame map: DARK,TAKE (the operator caps the lens; the daemon cannot close a
// shutter), DARK,CLEAR and DARK,STATUS, the map loaded at start-up, and each frame with the map
// applied (and a Bayer mosaic's colour channels equalised) before the pipeline centroids it. A take
// that is refused or interrupted stores nothing: the map in flash (and in effect) stays as it was.
#include <cstdio>

#include "firmware/daemon/daemon.h"
#include "firmware/daemon/daemon_log.h"
#include "firmware/image/bayer_luminance.h"

namespace zenith::firmware::daemon {

static_assert(kMaxDarkMapBytes <= store::kMaxDarkMapRecordBytes,
              "a dark map must fit the store's dark record");
static_assert(kMinDarkTakeFrames == protocol::kMinDarkTakeFrames &&
                  kMaxDarkTakeFrames == protocol::kMaxDarkTakeFrames,
              "DARK,TAKE's range is the take's");

void Daemon::handle_dark_command(const protocol::Command& command) {
  switch (command.id) {
    case protocol::CommandId::kDarkTake: {
      if (dark_take_.taking() || session_.active()) {
        nak(command.id, protocol::NakCode::kBusy);
        return;
      }
      if (!store_.dark_available()) {
        log_event(
            "DARK,TAKE: the flash has no blocks for a dark map (8 erase blocks of 4 KiB "
            "or more needed)");
        nak(command.id, protocol::NakCode::kStoreFailed);
        return;
      }
      if (!dark_take_.begin(command.dark_frames).ok()) {
        nak(command.id, protocol::NakCode::kOutOfRange);
        return;
      }
      log_event("dark take started: %u frames; the lens must stay capped until DARK,DONE",
                static_cast<unsigned>(command.dark_frames));
      send(protocol::format_ack(out_, command, settings_));
      return;
    }
    case protocol::CommandId::kDarkClear: {
      if (dark_take_.taking()) {
        nak(command.id, protocol::NakCode::kBusy);
        return;
      }
      // An empty map as the newest record: power lost while writing it leaves the old map.
      const DarkPixelMap cleared;
      const std::size_t length = serialise_dark_map(cleared, dark_record_);
      const auto saved = store_.save_dark_map({dark_record_.data(), length});
      if (!saved.ok()) {
        log_event("DARK,CLEAR: %s", store::to_string(saved.error()));
        nak(command.id, protocol::NakCode::kStoreFailed);
        return;
      }
      dark_map_ = cleared;
      dark_sequence_ = store_.dark_map_sequence();
      dark_applied_ = false;
      log_event("dark map cleared (sequence %u)", static_cast<unsigned>(dark_sequence_));
      send(protocol::format_ack(out_, command, settings_));
      return;
    }
    case protocol::CommandId::kDarkStatus: {
      protocol::DarkStatus status;
      status.state = dark_take_.taking()     ? protocol::DarkState::kTaking
                     : dark_map_.frames != 0 ? protocol::DarkState::kStored
                                             : protocol::DarkState::kNone;
      status.frames_taken = dark_take_.taking() ? dark_take_.frames_taken() : 0;
      status.frames_requested = dark_take_.taking() ? dark_take_.frames_requested() : 0;
      status.pixels = static_cast<std::uint32_t>(dark_map_.count);
      status.masked_pixels = static_cast<std::uint32_t>(dark_map_.hot_count());
      status.sequence = dark_map_.frames != 0 ? dark_sequence_ : 0;
      status.applied = dark_applied_;
      send(protocol::format_dark_status(out_, status));
      return;
    }
    default:
      return;
  }
}

void Daemon::dark_take_refused() {
  format_dark_take_refusal(dark_take_.refusal(), dark_reason_);
  log_event("dark take refused: %s", dark_reason_.data());
  protocol::DarkDone done;
  done.level_adu = dark_take_.level_adu();
  done.noise_adu = dark_take_.noise_adu();
  done.reason = to_string(dark_take_.refusal().error);
  send(protocol::format_dark_done(out_, done));
}

void Daemon::take_dark_frame(const hal::FrameView& frame) {
  if (!dark_take_.add(frame).ok()) {
    dark_take_refused();
    return;
  }
  if (!dark_take_.complete()) return;
  DarkPixelMap map;
  if (!dark_take_.finish(map).ok()) {
    dark_take_refused();
    return;
  }
  const std::size_t length = serialise_dark_map(map, dark_record_);
  const auto saved = store_.save_dark_map({dark_record_.data(), length});
  protocol::DarkDone done;
  done.pixels = static_cast<std::uint32_t>(map.count);
  done.level_adu = map.pedestal_adu;
  done.noise_adu = map.noise_adu;
  if (!saved.ok()) {
    log_event("dark take: the map could not be stored (%s); the previous map stays",
              store::to_string(saved.error()));
    done.reason = store::to_string(saved.error());
    send(protocol::format_dark_done(out_, done));
    return;
  }
  dark_map_ = map;
  dark_sequence_ = store_.dark_map_sequence();
  dark_mismatch_logged_ = false;
  log_event(
      "dark map %u stored: %zu pixels (%zu masked, %u beyond the cap not kept), level "
      "%u ADU, noise %.2f ADU, %u frames",
      static_cast<unsigned>(dark_sequence_), map.count, map.hot_count(),
      static_cast<unsigned>(map.pixels_dropped), static_cast<unsigned>(map.pedestal_adu),
      static_cast<double>(map.noise_adu), static_cast<unsigned>(map.frames));
  done.valid = true;
  send(protocol::format_dark_done(out_, done));
}

void Daemon::load_dark_map() {
  dark_map_ = DarkPixelMap{};
  dark_sequence_ = 0;
  if (!store_.dark_available()) {
    log_event("flash: no blocks for a dark map; DARK,TAKE is refused");
    return;
  }
  const auto length = store_.read_dark_map(dark_record_);
  if (!length.ok()) {
    if (length.error() != store::StoreError::kNoDarkMap) {
      log_event("stored dark map unreadable: %s", store::to_string(length.error()));
    }
    return;
  }
  DarkPixelMap map;
  if (const auto parsed = parse_dark_map({dark_record_.data(), *length}, map); !parsed.ok()) {
    log_event("stored dark map rejected: %s", to_string(parsed.error()));
    return;
  }
  dark_map_ = map;
  dark_sequence_ = store_.dark_map_sequence();
  if (map.frames == 0) return;  // cleared
  log_event("dark map %u loaded: %zu pixels (%zu masked) for %ux%u %u-bit frames",
            static_cast<unsigned>(dark_sequence_), map.count, map.hot_count(),
            static_cast<unsigned>(map.width_px), static_cast<unsigned>(map.height_px),
            static_cast<unsigned>(map.significant_bits));
}

const hal::FrameView& Daemon::dark_corrected(const hal::FrameView& frame) {
  dark_applied_ = false;
  if (dark_map_.frames == 0) return frame;
  if (!dark_map_fits(dark_map_, frame)) {
    if (!dark_mismatch_logged_) {
      log_event(
          "dark map is for %ux%u %u-bit frames, the camera gives %ux%u %u-bit: not applied; "
          "DARK,TAKE a new one",
          static_cast<unsigned>(dark_map_.width_px), static_cast<unsigned>(dark_map_.height_px),
          static_cast<unsigned>(dark_map_.significant_bits), static_cast<unsigned>(frame.width_px),
          static_cast<unsigned>(frame.height_px), static_cast<unsigned>(frame.significant_bits));
      dark_mismatch_logged_ = true;
    }
    return frame;
  }
  if (!apply_dark_map(frame, dark_map_, dark_frame_, dark_view_).ok()) return frame;
  dark_applied_ = true;
  return dark_view_;
}

const hal::FrameView& Daemon::prepared(const hal::FrameView& frame) {
  const hal::FrameView& corrected = dark_corrected(frame);
  if (config_.sensor == calib::SensorLayout::kMono) return corrected;
  // In place when the dark map was applied (each pixel is read before it is written).
  const auto equalised = bayer_luminance(corrected, config_.sensor, dark_frame_, luminance_view_);
  if (!equalised.ok()) {
    if (!bayer_failure_logged_) {
      log_event("Bayer frame not equalised (%s): centroided as it comes",
                to_string(equalised.error()));
      bayer_failure_logged_ = true;
    }
    return corrected;
  }
  return luminance_view_;
}

}  // namespace zenith::firmware::daemon
