#include "hal/flash/mtd/mtd_flash.h"

#include <fcntl.h>
#include <mtd/mtd-abi.h>
#include <sys/ioctl.h>

#include <cerrno>

#include "hal/linux_syscalls.h"

namespace zenith::hal {
namespace {

HalError from_result(long result) {
  return result < 0 ? hal_error_from_errno(static_cast<int>(-result)) : HalError::kNone;
}

// Repeats a pread/pwrite-like call (given the bytes done so far, it returns bytes moved or
// -errno) until `total` bytes are through; EINTR and short transfers are retried.
template <typename Transfer>
HalError transfer_all(std::size_t total, Transfer transfer) {
  std::size_t done = 0;
  while (done < total) {
    const long n = transfer(done);
    if (n == -EINTR) continue;
    if (n < 0) return from_result(n);
    if (n == 0) return HalError::kIo;
    done += static_cast<std::size_t>(n);
  }
  return HalError::kNone;
}

}  // namespace

const MtdSyscalls& linux_mtd_syscalls() {
  static constexpr MtdSyscalls kLinux{linux_sys::open, linux_sys::close, linux_sys::ioctl,
                                      linux_sys::pread, linux_sys::pwrite};
  return kLinux;
}

HalError MtdFlash::open(const char* path, bool read_only) {
  close();
  const int fd = sys_.open(path, read_only ? O_RDONLY : O_RDWR);
  if (fd < 0) return from_result(fd);
  mtd_info_user info{};
  if (const int result = sys_.ioctl(fd, MEMGETINFO, &info); result < 0) {
    sys_.close(fd);
    return from_result(result);
  }
  const bool nor_like = info.type == MTD_NORFLASH || info.type == MTD_DATAFLASH ||
                        info.type == MTD_RAM || info.type == MTD_ROM;
  if (!nor_like || info.size == 0 || info.erasesize == 0 || info.size % info.erasesize != 0) {
    sys_.close(fd);
    return HalError::kUnsupported;
  }
  fd_ = fd;
  size_bytes_ = info.size;
  erase_block_bytes_ = info.erasesize;
  write_unit_bytes_ = info.writesize == 0 ? 1 : info.writesize;
  writable_ = !read_only && (info.flags & MTD_WRITEABLE) != 0;
  return HalError::kNone;
}

void MtdFlash::close() {
  if (fd_ >= 0) sys_.close(fd_);
  fd_ = -1;
  size_bytes_ = 0;
  erase_block_bytes_ = 0;
  write_unit_bytes_ = 1;
  writable_ = false;
}

bool MtdFlash::in_range(std::size_t offset, std::size_t length) const {
  return fd_ >= 0 && offset <= size_bytes_ && length <= size_bytes_ - offset;
}

HalError MtdFlash::read(std::size_t offset, std::span<std::byte> out) {
  if (!in_range(offset, out.size())) return HalError::kInvalidArgument;
  return transfer_all(out.size(), [&](std::size_t done) {
    return sys_.pread(fd_, out.data() + done, out.size() - done,
                      static_cast<std::int64_t>(offset + done));
  });
}

HalError MtdFlash::block_ioctl(unsigned long request, std::size_t offset, std::size_t length) {
  if (!in_range(offset, length) || offset % erase_block_bytes_ != 0 ||
      length % erase_block_bytes_ != 0) {
    return HalError::kInvalidArgument;
  }
  if (length == 0) return HalError::kNone;
  // MEMGETINFO sizes are 32-bit, so every in-range offset and length fits erase_info_user.
  erase_info_user range{static_cast<std::uint32_t>(offset), static_cast<std::uint32_t>(length)};
  return from_result(sys_.ioctl(fd_, request, &range));
}

HalError MtdFlash::erase(std::size_t offset, std::size_t length) {
  if (fd_ >= 0 && !writable_) return HalError::kPermission;
  return block_ioctl(MEMERASE, offset, length);
}

HalError MtdFlash::program(std::size_t offset, std::span<const std::byte> data) {
  if (!in_range(offset, data.size()) || offset % write_unit_bytes_ != 0 ||
      data.size() % write_unit_bytes_ != 0) {
    return HalError::kInvalidArgument;
  }
  if (!writable_) return HalError::kPermission;
  return transfer_all(data.size(), [&](std::size_t done) {
    return sys_.pwrite(fd_, data.data() + done, data.size() - done,
                       static_cast<std::int64_t>(offset + done));
  });
}

HalError MtdFlash::set_locked(std::size_t offset, std::size_t length, bool locked) {
  return block_ioctl(locked ? MEMLOCK : MEMUNLOCK, offset, length);
}

}  // namespace zenith::hal
