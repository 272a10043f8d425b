#include "hal/hal_error.h"

#include <cerrno>
#include <cstdarg>
#include <cstdio>

namespace zenith::hal {

const char* to_string(HalError error) {
  switch (error) {
    case HalError::kNone:
      return "no error";
    case HalError::kNotFound:
      return "device or file not found";
    case HalError::kPermission:
      return "permission denied";
    case HalError::kBusy:
      return "device busy";
    case HalError::kTimeout:
      return "timed out";
    case HalError::kWouldBlock:
      return "no data available now";
    case HalError::kInterrupted:
      return "interrupted by a signal";
    case HalError::kIo:
      return "I/O error";
    case HalError::kUnsupported:
      return "not supported by the device";
    case HalError::kInvalidArgument:
      return "invalid argument";
    case HalError::kDeviceLost:
      return "device lost";
    case HalError::kCorrupt:
      return "corrupt data";
    case HalError::kEndOfStream:
      return "end of stream";
    case HalError::kNoMemory:
      return "out of memory";
    case HalError::kFrameDropped:
      return "frames dropped";
  }
  return "unknown hal error";
}

HalError hal_error_from_errno(int errno_value) {
  switch (errno_value) {
    case 0:
      return HalError::kNone;
    case ENOENT:
      return HalError::kNotFound;
    case EACCES:
    case EPERM:
      return HalError::kPermission;
    case EBUSY:
      return HalError::kBusy;
    case ETIMEDOUT:
      return HalError::kTimeout;
    case EAGAIN:
      return HalError::kWouldBlock;
    case EINTR:
      return HalError::kInterrupted;
    case ENOTTY:
    case EOPNOTSUPP:
    case ENOSYS:
      return HalError::kUnsupported;
    case EINVAL:
    case ERANGE:
      return HalError::kInvalidArgument;
    case ENODEV:
    case ENXIO:
      return HalError::kDeviceLost;
    case ENOMEM:
      return HalError::kNoMemory;
    default:
      return HalError::kIo;
  }
}

void format_error_detail(char* out, std::size_t capacity, const char* format, ...) {
  if (capacity == 0) return;
  std::va_list args;
  va_start(args, format);
  // Cut to the buffer on purpose: vsnprintf always terminates the text.
  std::vsnprintf(out, capacity, format, args);
  va_end(args);
}

}  // namespace zenith::hal
