// HalError: what a hardware interface reports when it fails. Backends convert errno once, at
// their syscall seam (hal_error_from_errno); callers add the context.
#pragma once

#include <cstddef>
#include <cstdint>

namespace zenith::hal {

enum class HalError : std::uint8_t {
  kNone = 0,         // success
  kNotFound,         // no such device or file
  kPermission,       // access denied
  kBusy,             // in use by someone else
  kTimeout,          // nothing arrived in time
  kWouldBlock,       // non-blocking call has nothing now (EAGAIN)
  kInterrupted,      // a signal interrupted the call (EINTR)
  kIo,               // the device reported an I/O error
  kUnsupported,      // the device cannot do what was asked (format, control, ioctl)
  kInvalidArgument,  // a programmer passed a bad offset, size or mode
  kDeviceLost,       // the device went away (unplugged, ENODEV)
  kCorrupt,          // data arrived but failed its checks (error buffer, bad header)
  kEndOfStream,      // a replay or recording has no more frames
  kNoMemory,         // the kernel or library could not allocate buffers
  kFrameDropped,     // frames were lost before this one (sequence gap)
};

const char* to_string(HalError error);

// Maps an errno value to a HalError (unknown values to kIo).
HalError hal_error_from_errno(int errno_value);

// printf into a backend's error-detail buffer of `capacity` chars, cut to fit (a detail may
// name a long path): the text callers add to a HalError.
__attribute__((format(printf, 3, 4))) void format_error_detail(char* out, std::size_t capacity,
                                                               const char* format, ...);

}  // namespace zenith::hal
