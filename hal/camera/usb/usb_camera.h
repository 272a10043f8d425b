// UsbCamera: the `usb:VID:PID` camera, a USB 2.0 camera speaking the vendor protocol of
// hal/camera/usb/PROTOCOL.md, read with libusb-1.0 asynchronous bulk transfers. A fixed ring
// of transfers (one frame buffer each) is allocated in start() and resubmitted frame after
// frame; libusb events are handled inside next_frame(), no thread of our own.
#pragma once

#include <poll.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>

#include "hal/camera.h"

struct libusb_context;
struct libusb_device_handle;
struct libusb_transfer;

namespace zenith::hal {

// The protocol's constants (PROTOCOL.md).
namespace usb_protocol {
inline constexpr std::uint32_t kFrameMagic = 0x31464E5A;
inline constexpr std::size_t kHeaderBytes = 32;
inline constexpr std::uint8_t kBulkInEndpoint = 0x81;
inline constexpr std::uint8_t kRequestSetExposure = 0x01;
inline constexpr std::uint8_t kRequestSetGain = 0x02;
inline constexpr std::uint8_t kRequestStartStream = 0x03;
inline constexpr std::uint8_t kRequestStopStream = 0x04;
inline constexpr std::uint8_t kRequestGetTime = 0x05;
inline constexpr std::uint8_t kFlagDamaged = 0x01;
}  // namespace usb_protocol

struct UsbCameraConfig {
  std::uint16_t vendor_id = 0;
  std::uint16_t product_id = 0;
  std::uint32_t width_px = 768;
  std::uint32_t height_px = 576;
  std::uint32_t transfer_count = 3;  // frames in flight, at most UsbCamera::kMaxTransfers
  // A transfer that saw no frame for this long completes as timed out and is resubmitted.
  std::uint32_t transfer_timeout_ms = 2000;
  std::uint32_t control_timeout_ms = 500;
};

class UsbCamera final : public Camera {
 public:
  static constexpr std::uint32_t kMaxTransfers = 8;

  explicit UsbCamera(const UsbCameraConfig& config);
  UsbCamera(const UsbCamera&) = delete;
  UsbCamera& operator=(const UsbCamera&) = delete;
  ~UsbCamera() override;

  // Opens the first device with the configured ids (kNotFound if none), claims interface 0,
  // reads the device clock, submits the transfers and starts the stream.
  HalError start() override;
  // Handles USB events until a frame arrived or timeout_ms (< 0: no limit) passed (kTimeout).
  // kCorrupt for a damaged or malformed frame, kDeviceLost once the camera was unplugged.
  // Sequence gaps are reported in FrameView::dropped_before with kNone.
  HalError next_frame(FrameView& frame, int timeout_ms) override;
  // Resubmits the transfer of the frame last returned (next_frame does it too).
  void release_frame() override;
  // Control transfers (PROTOCOL.md); a STALL (value refused) gives kInvalidArgument.
  HalError set_exposure_us(std::uint32_t exposure_us) override;
  HalError set_gain(std::uint32_t gain) override;
  void stop() override;

  std::uint64_t corrupt_frames() const { return corrupt_frames_; }
  std::uint64_t dropped_frames() const { return dropped_frames_; }
  std::uint64_t stalls_cleared() const { return stalls_cleared_; }
  std::uint64_t transfer_timeouts() const { return transfer_timeouts_; }
  // What was wrong with the last malformed frame (kCorrupt): its header against the config.
  const char* last_error_detail() const override { return detail_.data(); }

 private:
  enum class SlotState : std::uint8_t { kIdle, kInFlight, kReady, kHeld, kStalled };
  struct Slot {
    UsbCamera* camera = nullptr;
    libusb_transfer* transfer = nullptr;
    std::unique_ptr<std::byte[]> buffer;
    SlotState state = SlotState::kIdle;
    std::size_t received_bytes = 0;
  };

  static void on_transfer_done(libusb_transfer* transfer);
  static void on_pollfd_added(int fd, short events, void* user_data);
  static void on_pollfd_removed(int fd, void* user_data);
  // Waits up to timeout_ms for libusb's descriptors, then handles what is pending; a libusb
  // code. We poll ourselves so that no struct timeval (time_t) other than a zero one crosses
  // into libusb: Debian 12's armhf libusb is built with a 32-bit time_t, our code with 64.
  int handle_events_for(int timeout_ms);
  void handle_completion(Slot& slot, int status, std::size_t received_bytes);
  HalError submit(Slot& slot);
  HalError control_out(std::uint8_t request, std::uint16_t value, std::uint16_t index);
  HalError read_device_clock();
  HalError recover_stalls();
  HalError take_ready(FrameView& frame, bool& taken);
  std::size_t frame_bytes() const;

  UsbCameraConfig config_;
  libusb_context* context_ = nullptr;
  libusb_device_handle* handle_ = nullptr;
  bool interface_claimed_ = false;
  bool streaming_ = false;
  bool device_lost_ = false;
  std::array<Slot, kMaxTransfers> slots_{};
  std::uint32_t slot_count_ = 0;
  // Completed slots in arrival order.
  std::array<std::uint32_t, kMaxTransfers> ready_{};
  std::uint32_t ready_head_ = 0;
  std::uint32_t ready_size_ = 0;
  bool holding_ = false;
  std::uint32_t held_slot_ = 0;
  std::int64_t device_to_monotonic_ns_ = 0;
  bool have_sequence_ = false;
  std::uint32_t last_sequence_ = 0;
  std::uint64_t corrupt_frames_ = 0;
  std::uint64_t dropped_frames_ = 0;
  std::uint64_t stalls_cleared_ = 0;
  std::uint64_t transfer_timeouts_ = 0;
  // libusb's file descriptors (its event and timer fds, the device's), kept by its notifiers.
  static constexpr std::size_t kMaxPollFds = 8;
  std::array<pollfd, kMaxPollFds> poll_fds_{};
  std::size_t poll_fd_count_ = 0;
  std::array<char, 192> detail_{};
};

}  // namespace zenith::hal
