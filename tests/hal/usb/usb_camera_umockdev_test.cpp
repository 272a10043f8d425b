// The USB camera against libusb for real: umockdev emulates the usbdevfs device node of a
// camera speaking hal/camera/usb/PROTOCOL.md. Runs under umockdev-wrapper (see CMakeLists).
#include <gtest/gtest.h>
#include <linux/usbdevice_fs.h>
#include <sys/ioctl.h>
#include <time.h>
#include <umockdev.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <mutex>
#include <string>
#include <vector>

#include "hal/camera/usb/usb_camera.h"

namespace zenith::hal {
namespace {

constexpr std::uint16_t kVendorId = 0x1209;
constexpr std::uint16_t kProductId = 0x0001;
constexpr std::uint32_t kWidthPx = 64;
constexpr std::uint32_t kHeightPx = 32;
constexpr std::uint64_t kDeviceClockUs = 7'000'000;

// What the emulated camera does with the next bulk IN transfer.
struct BulkEvent {
  enum Kind { kFrame, kStall, kUnplug } kind = kFrame;
  std::uint32_t sequence = 0;
  std::uint8_t flags = 0;
  std::uint32_t magic = usb_protocol::kFrameMagic;
  std::size_t truncate_to = 0;  // 0: the whole frame
  std::uint16_t fill = 0;
};

struct ControlRecord {
  std::uint8_t request;
  std::uint16_t value;
  std::uint16_t index;
};

std::int64_t monotonic_now_ns() {
  timespec now{};
  ::clock_gettime(CLOCK_MONOTONIC, &now);
  return std::int64_t{now.tv_sec} * 1'000'000'000 + now.tv_nsec;
}

// The camera behind the usbdevfs ioctls. The ioctl handler runs on umockdev's thread.
class EmulatedCamera {
 public:
  void push(const BulkEvent& event) {
    std::lock_guard lock(mutex_);
    script_.push_back(event);
  }
  std::vector<ControlRecord> controls() {
    std::lock_guard lock(mutex_);
    return controls_;
  }
  int clear_halts() {
    std::lock_guard lock(mutex_);
    return clear_halts_;
  }
  ~EmulatedCamera() {
    for (UMockdevIoctlData* urb : in_flight_) g_object_unref(urb);
    for (UMockdevIoctlData* urb : to_reap_) g_object_unref(urb);
  }

  static gboolean on_ioctl(UMockdevIoctlBase*, UMockdevIoctlClient* client, gpointer self) {
    return static_cast<EmulatedCamera*>(self)->handle(client);
  }

 private:
  static usbdevfs_urb* urb_of(UMockdevIoctlData* data) {
    return reinterpret_cast<usbdevfs_urb*>(data->data);
  }

  gboolean handle(UMockdevIoctlClient* client) {
    std::lock_guard lock(mutex_);
    const gulong request = umockdev_ioctl_client_get_request(client);
    UMockdevIoctlData* arg = umockdev_ioctl_client_get_arg(client);
    switch (request) {
      case USBDEVFS_GET_CAPABILITIES: {
        UMockdevIoctlData* caps = umockdev_ioctl_data_resolve(arg, 0, sizeof(guint32), nullptr);
        const guint32 value = USBDEVFS_CAP_BULK_SCATTER_GATHER | USBDEVFS_CAP_NO_PACKET_SIZE_LIM |
                              USBDEVFS_CAP_REAP_AFTER_DISCONNECT | USBDEVFS_CAP_ZERO_PACKET;
        std::memcpy(caps->data, &value, sizeof value);
        g_object_unref(caps);
        umockdev_ioctl_client_complete(client, 0, 0);
        return TRUE;
      }
      case USBDEVFS_CLEAR_HALT:
        ++clear_halts_;
        umockdev_ioctl_client_complete(client, 0, 0);
        return TRUE;
      case USBDEVFS_CLAIMINTERFACE:
      case USBDEVFS_RELEASEINTERFACE:
      case USBDEVFS_RESETEP:
        umockdev_ioctl_client_complete(client, 0, 0);
        return TRUE;
      case USBDEVFS_SUBMITURB:
        return submit(client, arg);
      case USBDEVFS_REAPURB:
      case USBDEVFS_REAPURBNDELAY:
        return reap(client, arg);
      case USBDEVFS_DISCARDURB:
        return discard(client, arg);
      default:
        return FALSE;
    }
  }

  gboolean submit(UMockdevIoctlClient* client, UMockdevIoctlData* arg) {
    if (unplugged_) {
      umockdev_ioctl_client_complete(client, -1, ENODEV);
      return TRUE;
    }
    UMockdevIoctlData* data = umockdev_ioctl_data_resolve(arg, 0, sizeof(usbdevfs_urb), nullptr);
    usbdevfs_urb* urb = urb_of(data);
    if (urb->type == USBDEVFS_URB_TYPE_CONTROL) {
      control(urb);
      to_reap_.push_back(data);
    } else {
      in_flight_.push_back(data);
      deliver();
    }
    umockdev_ioctl_client_complete(client, 0, 0);
    return TRUE;
  }

  // The same address space: the URB's buffer pointer is usable here directly.
  void control(usbdevfs_urb* urb) {
    auto* setup = static_cast<unsigned char*>(urb->buffer);
    const ControlRecord record{setup[1], static_cast<std::uint16_t>(setup[2] | setup[3] << 8),
                               static_cast<std::uint16_t>(setup[4] | setup[5] << 8)};
    controls_.push_back(record);
    urb->status = 0;
    urb->actual_length = 0;
    if (record.request == usb_protocol::kRequestGetTime) {
      std::memcpy(setup + 8, &kDeviceClockUs, sizeof kDeviceClockUs);
      urb->actual_length = sizeof kDeviceClockUs;
    } else if (record.request == usb_protocol::kRequestSetGain && record.value > 1023) {
      urb->status = -EPIPE;  // the camera stalls requests it cannot honour
    }
  }

  void deliver() {
    while (!script_.empty() && !in_flight_.empty()) {
      const BulkEvent event = script_.front();
      script_.pop_front();
      UMockdevIoctlData* data = in_flight_.front();
      in_flight_.pop_front();
      usbdevfs_urb* urb = urb_of(data);
      urb->actual_length = 0;
      if (event.kind == BulkEvent::kStall) {
        urb->status = -EPIPE;
      } else if (event.kind == BulkEvent::kUnplug) {
        urb->status = -ENODEV;
        unplugged_ = true;
      } else {
        urb->status = 0;
        urb->actual_length = write_frame(event, static_cast<std::byte*>(urb->buffer),
                                         static_cast<std::size_t>(urb->buffer_length));
      }
      to_reap_.push_back(data);
    }
  }

  static int write_frame(const BulkEvent& event, std::byte* out, std::size_t capacity) {
    const std::size_t bytes = usb_protocol::kHeaderBytes + kWidthPx * kHeightPx * 2;
    EXPECT_GE(capacity, bytes);
    std::memset(out, 0, usb_protocol::kHeaderBytes);
    const std::uint16_t header_bytes = usb_protocol::kHeaderBytes;
    const std::uint16_t width = kWidthPx;
    const std::uint16_t height = kHeightPx;
    const std::uint8_t bits = 12;
    const std::uint64_t mid_us = kDeviceClockUs + 1000 + std::uint64_t{event.sequence} * 100'000;
    const std::uint32_t exposure_us = 50'000;
    std::memcpy(out, &event.magic, 4);
    std::memcpy(out + 4, &header_bytes, 2);
    std::memcpy(out + 6, &width, 2);
    std::memcpy(out + 8, &height, 2);
    std::memcpy(out + 10, &bits, 1);
    std::memcpy(out + 11, &event.flags, 1);
    std::memcpy(out + 12, &event.sequence, 4);
    std::memcpy(out + 16, &mid_us, 8);
    std::memcpy(out + 24, &exposure_us, 4);
    for (std::size_t i = usb_protocol::kHeaderBytes; i < bytes; i += 2) {
      std::memcpy(out + i, &event.fill, 2);
    }
    return static_cast<int>(event.truncate_to != 0 ? event.truncate_to : bytes);
  }

  gboolean reap(UMockdevIoctlClient* client, UMockdevIoctlData* arg) {
    deliver();
    if (to_reap_.empty()) {
      umockdev_ioctl_client_complete(client, -1, EAGAIN);
      return TRUE;
    }
    UMockdevIoctlData* data = to_reap_.front();
    to_reap_.pop_front();
    UMockdevIoctlData* pointer = umockdev_ioctl_data_resolve(arg, 0, sizeof(gpointer), nullptr);
    umockdev_ioctl_data_set_ptr(pointer, 0, data);
    g_object_unref(pointer);
    g_object_unref(data);
    umockdev_ioctl_client_complete(client, 0, 0);
    return TRUE;
  }

  gboolean discard(UMockdevIoctlClient* client, UMockdevIoctlData* arg) {
    const auto address = reinterpret_cast<gulong>(*reinterpret_cast<void**>(arg->data));
    for (auto it = in_flight_.begin(); it != in_flight_.end(); ++it) {
      if ((*it)->client_addr == address) {
        urb_of(*it)->status = -ENOENT;
        to_reap_.push_back(*it);
        in_flight_.erase(it);
        umockdev_ioctl_client_complete(client, 0, 0);
        return TRUE;
      }
    }
    umockdev_ioctl_client_complete(client, -1, EINVAL);
    return TRUE;
  }

  std::mutex mutex_;
  std::deque<BulkEvent> script_;
  std::deque<UMockdevIoctlData*> in_flight_;
  std::deque<UMockdevIoctlData*> to_reap_;
  std::vector<ControlRecord> controls_;
  int clear_halts_ = 0;
  bool unplugged_ = false;
};

class UsbCameraTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // umockdev_in_mock_environment() probes /sys in a way this sandbox defeats; the preload
    // library in LD_PRELOAD is what umockdev-wrapper sets up.
    const char* preload = std::getenv("LD_PRELOAD");
    if (preload == nullptr || std::strstr(preload, "libumockdev-preload") == nullptr) {
      GTEST_SKIP() << "needs umockdev-wrapper";
    }
    testbed_ = umockdev_testbed_new();
    handler_ = umockdev_ioctl_base_new();
    g_signal_connect(
        handler_, "handle-ioctl",
        reinterpret_cast<GCallback>(reinterpret_cast<void*>(&EmulatedCamera::on_ioctl)), &camera_);
    ASSERT_TRUE(umockdev_testbed_attach_ioctl(testbed_, "/dev/bus/usb/001/002", handler_, nullptr));
    // Device descriptor (vendor class, 1209:0001), then configuration, interface 0 and the
    // bulk IN endpoint 0x81 of 512 bytes.
    umockdev_testbed_add_from_string(testbed_,
                                     "P: /devices/usb1/1-1\n"
                                     "N: bus/usb/001/002\n"
                                     "E: SUBSYSTEM=usb\n"
                                     "E: DRIVER=usb\n"
                                     "E: BUSNUM=001\n"
                                     "E: DEVNUM=002\n"
                                     "E: DEVNAME=/dev/bus/usb/001/002\n"
                                     "E: DEVTYPE=usb_device\n"
                                     "A: busnum=1\\n\n"
                                     "A: devnum=2\\n\n"
                                     "A: bConfigurationValue=1\\n\n"
                                     "A: speed=480\\n\n"
                                     "A: idVendor=1209\\n\n"
                                     "A: idProduct=0001\\n\n"
                                     "H: descriptors=12010002ff00004009120100000100000001"
                                     "0902190001010080320904000001ff00000007058102000200\n",
                                     nullptr);
    config_.vendor_id = kVendorId;
    config_.product_id = kProductId;
    config_.width_px = kWidthPx;
    config_.height_px = kHeightPx;
    config_.transfer_timeout_ms = 200;
  }
  void TearDown() override {
    if (handler_ != nullptr) g_object_unref(handler_);
    if (testbed_ != nullptr) g_object_unref(testbed_);
  }

  EmulatedCamera camera_;
  UMockdevTestbed* testbed_ = nullptr;
  UMockdevIoctlBase* handler_ = nullptr;
  UsbCameraConfig config_;
};

TEST_F(UsbCameraTest, StreamsFramesWithTimesAndControls) {
  UsbCamera usb(config_);
  const std::int64_t before_ns = monotonic_now_ns();
  ASSERT_EQ(usb.start(), HalError::kNone);
  camera_.push({BulkEvent::kFrame, 1, 0, usb_protocol::kFrameMagic, 0, 0x0abc});
  camera_.push({BulkEvent::kFrame, 2, 0, usb_protocol::kFrameMagic, 0, 0x0123});
  FrameView frame;
  ASSERT_EQ(usb.next_frame(frame, 2000), HalError::kNone);
  EXPECT_EQ(frame.width_px, kWidthPx);
  EXPECT_EQ(frame.height_px, kHeightPx);
  EXPECT_EQ(frame.format, PixelFormat::kMono16);
  EXPECT_EQ(frame.significant_bits, 12);
  EXPECT_EQ(frame.sequence, 1u);
  EXPECT_EQ(frame.exposure_us, 50'000u);
  ASSERT_EQ(frame.data.size(), kWidthPx * kHeightPx * 2);
  std::uint16_t sample = 0;
  std::memcpy(&sample, frame.data.data() + 200, 2);
  EXPECT_EQ(sample, 0x0abc);
  // The device clock read at start maps device time onto CLOCK_MONOTONIC: the frame's middle
  // was 1 ms + 100 ms of device time after that reading.
  EXPECT_GE(frame.monotonic_mid_ns, before_ns + 101'000'000);
  EXPECT_LT(frame.monotonic_mid_ns, monotonic_now_ns() + 101'000'000);
  ASSERT_EQ(usb.next_frame(frame, 2000), HalError::kNone);
  EXPECT_EQ(frame.sequence, 2u);
  std::memcpy(&sample, frame.data.data(), 2);
  EXPECT_EQ(sample, 0x0123);
  EXPECT_EQ(frame.dropped_before, 0u);

  ASSERT_EQ(usb.set_exposure_us(1'234'567), HalError::kNone);
  EXPECT_EQ(usb.set_gain(2000), HalError::kInvalidArgument);  // stalled by the camera
  ASSERT_EQ(usb.set_gain(100), HalError::kNone);
  usb.stop();

  const std::vector<ControlRecord> controls = camera_.controls();
  ASSERT_EQ(controls.size(), 6u);
  EXPECT_EQ(controls[0].request, usb_protocol::kRequestGetTime);
  EXPECT_EQ(controls[1].request, usb_protocol::kRequestStartStream);
  EXPECT_EQ(controls[2].request, usb_protocol::kRequestSetExposure);
  EXPECT_EQ(controls[2].value, 1'234'567 & 0xFFFF);
  EXPECT_EQ(controls[2].index, 1'234'567 >> 16);
  EXPECT_EQ(controls[4].request, usb_protocol::kRequestSetGain);
  EXPECT_EQ(controls[4].value, 100);
  EXPECT_EQ(controls[5].request, usb_protocol::kRequestStopStream);
}

TEST_F(UsbCameraTest, CorruptFramesGapsStallsAndTimeouts) {
  UsbCamera usb(config_);
  ASSERT_EQ(usb.start(), HalError::kNone);
  FrameView frame;
  // Nothing sent: the transfers time out, are resubmitted, and next_frame times out.
  EXPECT_EQ(usb.next_frame(frame, 500), HalError::kTimeout);
  EXPECT_GE(usb.transfer_timeouts(), 1u);

  camera_.push({BulkEvent::kFrame, 10, 0, 0xdeadbeef, 0, 0});  // bad magic
  camera_.push(
      {BulkEvent::kFrame, 11, usb_protocol::kFlagDamaged, usb_protocol::kFrameMagic, 0, 0});
  camera_.push({BulkEvent::kFrame, 12, 0, usb_protocol::kFrameMagic, 100, 0});  // short
  camera_.push({BulkEvent::kStall});
  camera_.push({BulkEvent::kFrame, 15, 0, usb_protocol::kFrameMagic, 0, 7});
  camera_.push({BulkEvent::kFrame, 16, 0, usb_protocol::kFrameMagic, 0, 8});
  EXPECT_EQ(usb.next_frame(frame, 2000), HalError::kCorrupt);
  EXPECT_EQ(usb.next_frame(frame, 2000), HalError::kCorrupt);
  EXPECT_STREQ(usb.last_error_detail(), "the camera flagged frame 11 damaged");
  EXPECT_EQ(usb.next_frame(frame, 2000), HalError::kCorrupt);
  // The short frame: what arrived against what this build takes.
  EXPECT_NE(std::string(usb.last_error_detail()).find("a frame of 100 bytes"), std::string::npos)
      << usb.last_error_detail();
  EXPECT_NE(std::string(usb.last_error_detail()).find("this build takes 64 x 32, 8- to 16-bit"),
            std::string::npos)
      << usb.last_error_detail();
  EXPECT_EQ(usb.corrupt_frames(), 3u);
  ASSERT_EQ(usb.next_frame(frame, 2000), HalError::kNone);
  EXPECT_EQ(frame.sequence, 15u);
  ASSERT_EQ(usb.next_frame(frame, 2000), HalError::kNone);
  EXPECT_EQ(frame.sequence, 16u);
  EXPECT_EQ(frame.dropped_before, 0u);
  EXPECT_EQ(usb.stalls_cleared(), 1u);
  EXPECT_EQ(camera_.clear_halts(), 1);

  camera_.push({BulkEvent::kFrame, 20, 0, usb_protocol::kFrameMagic, 0, 9});
  ASSERT_EQ(usb.next_frame(frame, 2000), HalError::kNone);
  EXPECT_EQ(frame.dropped_before, 3u);
  EXPECT_EQ(usb.dropped_frames(), 3u);
  usb.stop();
}

TEST_F(UsbCameraTest, UnplugStopsAndReports) {
  UsbCamera usb(config_);
  ASSERT_EQ(usb.start(), HalError::kNone);
  camera_.push({BulkEvent::kFrame, 1, 0, usb_protocol::kFrameMagic, 0, 1});
  camera_.push({BulkEvent::kUnplug});
  FrameView frame;
  ASSERT_EQ(usb.next_frame(frame, 2000), HalError::kNone);
  EXPECT_EQ(usb.next_frame(frame, 2000), HalError::kDeviceLost);
  EXPECT_EQ(usb.next_frame(frame, 10), HalError::kDeviceLost);
  usb.stop();
}

TEST_F(UsbCameraTest, NoSuchDevice) {
  config_.product_id = 0x0002;
  UsbCamera usb(config_);
  EXPECT_EQ(usb.start(), HalError::kNotFound);
  FrameView frame;
  EXPECT_EQ(usb.next_frame(frame, 10), HalError::kInvalidArgument);
}

}  // namespace
}  // namespace zenith::hal
