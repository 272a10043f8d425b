#include "hal/linux_syscalls.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <sys/types.h>
#include <time.h>

#include <cerrno>

// Every Linux target, 32-bit ones too (the root CMakeLists.txt sets _FILE_OFFSET_BITS=64 and
// _TIME_BITS=64 there): file offsets past 2 GiB, 64-bit inode numbers and times past 2038-01-19.
static_assert(sizeof(off_t) == 8, "off_t must be 64-bit: build with -D_FILE_OFFSET_BITS=64");
static_assert(sizeof(time_t) == 8, "time_t must be 64-bit: build with -D_TIME_BITS=64");

namespace zenith::hal::linux_sys {

int open(const char* path, int flags) {
  int fd = -1;
  do {
    fd = ::open(path, flags | O_CLOEXEC);
  } while (fd < 0 && errno == EINTR);
  return fd < 0 ? -errno : fd;
}

int close(int fd) {
  // Linux frees the descriptor even when close reports EINTR: never retry.
  return ::close(fd) == 0 || errno == EINTR ? 0 : -errno;
}

int ioctl(int fd, unsigned long request, void* argument) {
  int result = -1;
  do {
    result = ::ioctl(fd, request, argument);
  } while (result < 0 && errno == EINTR);
  return result < 0 ? -errno : result;
}

long pread(int fd, void* buffer, std::size_t bytes, std::int64_t offset) {
  const ssize_t n = ::pread(fd, buffer, bytes, static_cast<off_t>(offset));
  return n < 0 ? -errno : n;
}

long pwrite(int fd, const void* buffer, std::size_t bytes, std::int64_t offset) {
  const ssize_t n = ::pwrite(fd, buffer, bytes, static_cast<off_t>(offset));
  return n < 0 ? -errno : n;
}

long read(int fd, void* buffer, std::size_t bytes) {
  const ssize_t n = ::read(fd, buffer, bytes);
  return n < 0 ? -errno : n;
}

long write(int fd, const void* buffer, std::size_t bytes) {
  const ssize_t n = ::write(fd, buffer, bytes);
  return n < 0 ? -errno : n;
}

int poll_one(int fd, short events, int timeout_ms) {
  pollfd entry{fd, events, 0};
  const int result = ::poll(&entry, 1, timeout_ms);
  if (result < 0) return -errno;
  return result == 0 ? 0 : entry.revents;
}

void* mmap_shared(int fd, std::size_t bytes, std::int64_t offset, int* error_out) {
  void* address =
      ::mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_SHARED, fd, static_cast<off_t>(offset));
  if (address == MAP_FAILED) {
    *error_out = errno;
    return nullptr;
  }
  return address;
}

int munmap(void* address, std::size_t bytes) { return ::munmap(address, bytes) == 0 ? 0 : -errno; }

}  // namespace zenith::hal::linux_sys
