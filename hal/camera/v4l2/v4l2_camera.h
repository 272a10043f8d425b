// V4l2Camera: the `v4l2:/dev/videoN` camera. V4L2 memory-mapped streaming of a monochrome
// 768 x 576 frame (GREY, Y10, Y12 or Y16, honouring the driver's bytesperline), exposure and
// gain through the standard controls, mid-exposure monotonic timestamps from the buffers and
// dropped frames from sequence gaps. Every system call goes through V4l2Syscalls, which tests
// replace with a scripted fake device.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "hal/camera.h"

namespace zenith::hal {

// The syscall seam: each function returns its non-negative result or -errno; mmap returns
// nullptr and stores errno in *error_out on failure.
struct V4l2Syscalls {
  int (*open)(const char* path, int flags);
  int (*close)(int fd);
  int (*ioctl)(int fd, unsigned long request, void* argument);
  void* (*mmap)(int fd, std::size_t bytes, std::int64_t offset, int* error_out);
  int (*munmap)(void* address, std::size_t bytes);
  // Returns the revents of the one descriptor (0 on timeout) or -errno.
  int (*poll)(int fd, short events, int timeout_ms);
};

// The real Linux calls.
const V4l2Syscalls& linux_v4l2_syscalls();

struct V4l2CameraConfig {
  static constexpr std::size_t kMaxPathChars = 63;
  std::array<char, kMaxPathChars + 1> device{};  // NUL-terminated, e.g. "/dev/video0"
  std::uint32_t width_px = 768;
  std::uint32_t height_px = 576;
  std::uint32_t buffer_count = 4;  // asked of REQBUFS; the driver may give 2 ... kMaxBuffers
  // Microseconds per unit of V4L2_CID_EXPOSURE, whose unit is driver specific (often sensor
  // lines); V4L2_CID_EXPOSURE_ABSOLUTE is always 100 us and ignores this.
  std::uint32_t exposure_unit_us = 1;
  // Time from the last row's exposure end to the end-of-frame timestamp (sensor readout),
  // used when the driver stamps at the end of the frame.
  std::uint32_t readout_us = 0;
};

// Fills a config for `device` (kInvalidArgument when the path is empty or too long).
HalError v4l2_config_for(const char* device, V4l2CameraConfig& config);

class V4l2Camera final : public Camera {
 public:
  static constexpr std::uint32_t kMinBuffers = 2;
  static constexpr std::uint32_t kMaxBuffers = 8;

  explicit V4l2Camera(const V4l2CameraConfig& config,
                      const V4l2Syscalls& syscalls = linux_v4l2_syscalls());
  V4l2Camera(const V4l2Camera&) = delete;
  V4l2Camera& operator=(const V4l2Camera&) = delete;
  ~V4l2Camera() override;

  // Opens the device, checks it captures by streaming, sets the first of Y16, Y12, Y10, GREY
  // the driver accepts at exactly the configured size, maps its buffers, finds the exposure
  // and gain controls and starts streaming. kUnsupported when no format fits; on any error
  // everything is released again.
  HalError start() override;
  // Waits up to timeout_ms (< 0: no limit) for a frame (poll, then DQBUF; a spurious EAGAIN
  // waits on).
  // kTimeout when none came, kCorrupt for a buffer the driver flagged V4L2_BUF_FLAG_ERROR or
  // that is too short (it is requeued at once), kDeviceLost after ENODEV (the camera must be
  // restarted). A sequence gap is reported in FrameView::dropped_before, with kNone.
  HalError next_frame(FrameView& frame, int timeout_ms) override;
  // Requeues the buffer of the frame last returned (next_frame does it too).
  void release_frame() override;
  // kUnsupported without an exposure or gain control, kInvalidArgument outside its range;
  // the value is rounded to the control's step.
  HalError set_exposure_us(std::uint32_t exposure_us) override;
  HalError set_gain(std::uint32_t gain) override;
  void stop() override;

  std::uint32_t pixel_format() const { return pixel_format_; }  // V4L2 fourcc
  std::size_t stride_bytes() const { return stride_bytes_; }
  std::uint32_t buffer_count() const { return buffer_count_; }
  std::uint32_t exposure_us() const { return exposure_us_; }
  std::uint64_t error_buffers() const { return error_buffers_; }
  std::uint64_t dropped_frames() const { return dropped_frames_; }
  // Why start() refused the device: what it offered and what this build takes.
  const char* last_error_detail() const override { return detail_.data(); }

 private:
  struct Control {
    std::uint32_t id = 0;  // 0: the device has none
    std::int64_t minimum = 0;
    std::int64_t maximum = 0;
    std::int64_t step = 1;
  };
  struct Buffer {
    void* address = nullptr;
    std::size_t length = 0;
  };

  int ioctl(unsigned long request, void* argument) const;
  HalError negotiate_format();
  HalError map_buffers();
  void find_controls();
  bool query_control(std::uint32_t id, Control& control) const;
  // The value the control takes for `value`: rounded to the nearest step.
  static std::int64_t stepped(const Control& control, std::int64_t value);
  HalError set_control(const Control& control, std::int64_t value);
  HalError queue(std::uint32_t index);
  std::int64_t mid_exposure_ns(std::int64_t stamp_ns, std::uint32_t flags) const;

  V4l2CameraConfig config_;
  const V4l2Syscalls& sys_;
  int fd_ = -1;
  bool streaming_ = false;
  std::array<Buffer, kMaxBuffers> buffers_{};
  std::uint32_t buffer_count_ = 0;
  std::uint32_t pixel_format_ = 0;
  PixelFormat format_ = PixelFormat::kMono8;
  std::uint8_t significant_bits_ = 8;
  std::size_t stride_bytes_ = 0;
  std::size_t frame_bytes_ = 0;
  Control exposure_;
  std::uint32_t exposure_unit_us_ = 1;
  Control gain_;
  std::uint32_t exposure_us_ = 0;
  bool holding_ = false;
  std::uint32_t held_index_ = 0;
  bool have_sequence_ = false;
  std::uint32_t last_sequence_ = 0;
  std::uint64_t error_buffers_ = 0;
  std::uint64_t dropped_frames_ = 0;
  std::array<char, 192> detail_{};
};

}  // namespace zenith::hal
