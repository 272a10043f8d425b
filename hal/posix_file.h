// PosixFile: a file descriptor owned by a backend, with whole-buffer positional reads and
// writes that retry on EINTR and short transfers. errno becomes HalError here, once.
#pragma once

#include <cstddef>
#include <span>

#include "hal/hal_error.h"

namespace zenith::hal {

class PosixFile {
 public:
  PosixFile() = default;
  PosixFile(const PosixFile&) = delete;
  PosixFile& operator=(const PosixFile&) = delete;
  ~PosixFile() { close(); }

  // Opens for reading (O_RDONLY | O_CLOEXEC).
  HalError open_read(const char* path);
  // Creates or truncates for writing (mode 0644).
  HalError open_write(const char* path);
  // Opens for reading and writing, creating the file when `create` is set.
  HalError open_read_write(const char* path, bool create);

  // Reads exactly out.size() bytes at `offset`; kCorrupt if the file ends first.
  HalError read_at(std::size_t offset, std::span<std::byte> out) const;
  // Writes all of `data` at `offset`.
  HalError write_at(std::size_t offset, std::span<const std::byte> data) const;
  // Size of the file in bytes, through fstat; kUnsupported if size_t cannot hold it (32-bit).
  HalError size_bytes(std::size_t& size) const;
  // Closes the descriptor (safe to call twice); reports the close error.
  HalError close();

  bool is_open() const { return fd_ >= 0; }

 private:
  HalError open_with(const char* path, int flags);

  int fd_ = -1;
};

}  // namespace zenith::hal
