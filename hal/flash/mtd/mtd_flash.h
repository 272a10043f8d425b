// MtdFlash: the `mtd:/dev/mtdN` flash, a Linux MTD character device (NOR, DataFlash or RAM;
// NAND is refused: it needs ECC and bad-block handling the store does not do). Geometry from
// MEMGETINFO, erase by MEMERASE, locks by MEMLOCK/MEMUNLOCK, data by pread/pwrite. Every
// system call goes through MtdSyscalls, which tests replace with a fake device.
#pragma once

#include <cstddef>
#include <cstdint>

#include "hal/flash.h"

namespace zenith::hal {

// The syscall seam: each function returns its non-negative result or -errno.
struct MtdSyscalls {
  int (*open)(const char* path, int flags);
  int (*close)(int fd);
  int (*ioctl)(int fd, unsigned long request, void* argument);
  long (*pread)(int fd, void* buffer, std::size_t bytes, std::int64_t offset);
  long (*pwrite)(int fd, const void* buffer, std::size_t bytes, std::int64_t offset);
};

// The real Linux calls.
const MtdSyscalls& linux_mtd_syscalls();

class MtdFlash final : public Flash {
 public:
  explicit MtdFlash(const MtdSyscalls& syscalls = linux_mtd_syscalls()) : sys_(syscalls) {}
  MtdFlash(const MtdFlash&) = delete;
  MtdFlash& operator=(const MtdFlash&) = delete;
  ~MtdFlash() override { close(); }

  // Opens the device (read-write, or read-only when `read_only`) and reads its geometry.
  // kUnsupported for NAND, UBI or absent devices; errors of open/ioctl as HalError.
  HalError open(const char* path, bool read_only = false);
  void close();

  std::size_t size_bytes() const override { return size_bytes_; }
  std::size_t erase_block_bytes() const override { return erase_block_bytes_; }
  // Smallest programmable unit: program() offsets and lengths are multiples of it.
  std::size_t write_unit_bytes() const { return write_unit_bytes_; }
  bool writable() const { return writable_; }

  // Out-of-range or misaligned requests return kInvalidArgument without a system call;
  // erase/program on a read-only device kPermission.
  HalError read(std::size_t offset, std::span<std::byte> out) override;
  HalError erase(std::size_t offset, std::size_t length) override;
  HalError program(std::size_t offset, std::span<const std::byte> data) override;
  HalError set_locked(std::size_t offset, std::size_t length, bool locked) override;

 private:
  bool in_range(std::size_t offset, std::size_t length) const;
  HalError block_ioctl(unsigned long request, std::size_t offset, std::size_t length);

  const MtdSyscalls& sys_;
  int fd_ = -1;
  std::size_t size_bytes_ = 0;
  std::size_t erase_block_bytes_ = 0;
  std::size_t write_unit_bytes_ = 1;
  bool writable_ = false;
};

}  // namespace zenith::hal
