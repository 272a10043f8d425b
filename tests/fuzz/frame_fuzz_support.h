// Shared by the frame-file fuzzers: the input as a file for readers that take a path (one
// memfd per process, rewritten for every input and named by its /proc/self/fd path: no disk
// I/O, nothing left behind), the pixel buffers, and the frame a reader filled, as writers take
// it.
#pragma once

#include <sys/mman.h>
#include <unistd.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <span>
#include <string>

#include "hal/frame_file/frame_file.h"

namespace zenith::fuzz {

// A broken invariant stops the fuzzer with a crash it reports and saves.
inline void check(bool condition) {
  if (!condition) __builtin_trap();
}

// A frame as read, and the same frame read again after writing it.
inline std::array<std::byte, hal::kFrameFileCapacityBytes> g_pixels;
inline std::array<std::byte, hal::kFrameFileCapacityBytes> g_again;

class InputFile {
 public:
  explicit InputFile(const char* name) : fd_(::memfd_create(name, 0)) {
    if (fd_ < 0) __builtin_trap();
    path_ = "/proc/self/fd/" + std::to_string(fd_);
  }

  // Replaces the file's content with `data`.
  void write(const std::uint8_t* data, std::size_t size) const {
    if (::ftruncate(fd_, 0) != 0) __builtin_trap();
    std::size_t done = 0;
    while (done < size) {
      const ssize_t n = ::pwrite(fd_, data + done, size - done, static_cast<off_t>(done));
      if (n <= 0) __builtin_trap();
      done += static_cast<std::size_t>(n);
    }
  }

  const char* path() const { return path_.c_str(); }

 private:
  int fd_;
  std::string path_;
};

}  // namespace zenith::fuzz
