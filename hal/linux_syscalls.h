// The Linux system calls that hardware backends reach through their syscall seams, wrapped to
// return -errno instead of setting errno (each retries EINTR itself where that is safe). A
// seam is a struct of pointers to functions of these signatures; tests put fakes in it.
#pragma once

#include <cstddef>
#include <cstdint>

namespace zenith::hal::linux_sys {

// Each returns the call's non-negative result, or -errno.
int open(const char* path, int flags);
int close(int fd);
int ioctl(int fd, unsigned long request, void* argument);
long pread(int fd, void* buffer, std::size_t bytes, std::int64_t offset);
long pwrite(int fd, const void* buffer, std::size_t bytes, std::int64_t offset);
long read(int fd, void* buffer, std::size_t bytes);
long write(int fd, const void* buffer, std::size_t bytes);
// poll on one descriptor: returns the revents (0 on timeout) or -errno.
int poll_one(int fd, short events, int timeout_ms);
// mmap of a shared, read-write mapping; returns nullptr and sets *error_out to errno on error.
void* mmap_shared(int fd, std::size_t bytes, std::int64_t offset, int* error_out);
int munmap(void* address, std::size_t bytes);

}  // namespace zenith::hal::linux_sys
