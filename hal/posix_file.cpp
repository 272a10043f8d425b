#include "hal/posix_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>

namespace zenith::hal {

HalError PosixFile::open_with(const char* path, int flags) {
  close();
  do {
    fd_ = ::open(path, flags | O_CLOEXEC, 0644);
  } while (fd_ < 0 && errno == EINTR);
  return fd_ < 0 ? hal_error_from_errno(errno) : HalError::kNone;
}

HalError PosixFile::open_read(const char* path) { return open_with(path, O_RDONLY); }

HalError PosixFile::open_write(const char* path) {
  return open_with(path, O_WRONLY | O_CREAT | O_TRUNC);
}

HalError PosixFile::open_read_write(const char* path, bool create) {
  return open_with(path, O_RDWR | (create ? O_CREAT : 0));
}

HalError PosixFile::read_at(std::size_t offset, std::span<std::byte> out) const {
  std::size_t done = 0;
  while (done < out.size()) {
    const ssize_t n =
        ::pread(fd_, out.data() + done, out.size() - done, static_cast<off_t>(offset + done));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return hal_error_from_errno(errno);
    if (n == 0) return HalError::kCorrupt;
    done += static_cast<std::size_t>(n);
  }
  return HalError::kNone;
}

HalError PosixFile::write_at(std::size_t offset, std::span<const std::byte> data) const {
  std::size_t done = 0;
  while (done < data.size()) {
    const ssize_t n =
        ::pwrite(fd_, data.data() + done, data.size() - done, static_cast<off_t>(offset + done));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return hal_error_from_errno(errno);
    done += static_cast<std::size_t>(n);
  }
  return HalError::kNone;
}

HalError PosixFile::size_bytes(std::size_t& size) const {
  struct stat file_stat {};
  if (::fstat(fd_, &file_stat) != 0) return hal_error_from_errno(errno);
  // On a 32-bit target a file can be larger than size_t counts (off_t is 64-bit everywhere).
  if (static_cast<std::uint64_t>(file_stat.st_size) > SIZE_MAX) return HalError::kUnsupported;
  size = static_cast<std::size_t>(file_stat.st_size);
  return HalError::kNone;
}

HalError PosixFile::close() {
  if (fd_ < 0) return HalError::kNone;
  const int result = ::close(fd_);
  fd_ = -1;
  // Linux releases the descriptor even when close reports EINTR: never retry.
  return result == 0 || errno == EINTR ? HalError::kNone : hal_error_from_errno(errno);
}

}  // namespace zenith::hal
