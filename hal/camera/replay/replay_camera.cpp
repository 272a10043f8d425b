#include "hal/camera/replay/replay_camera.h"

#include <dirent.h>
#include <sys/stat.h>
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <new>

#include "hal/clock.h"

namespace zenith::hal {
namespace {

bool has_frame_extension(std::string_view name) {
  constexpr std::string_view kExtensions[] = {".fits", ".fit", ".fts", ".pgm"};
  for (const std::string_view extension : kExtensions) {
    if (name.size() <= extension.size()) continue;
    const std::string_view tail = name.substr(name.size() - extension.size());
    const bool same = std::equal(tail.begin(), tail.end(), extension.begin(), [](char a, char b) {
      return (a >= 'A' && a <= 'Z' ? static_cast<char>(a - 'A' + 'a') : a) == b;
    });
    if (same) return true;
  }
  return false;
}

int system_open_directory(const char* path, void*& directory) {
  directory = ::opendir(path);
  return directory == nullptr ? errno : 0;
}

int system_next_entry(void* directory, const char*& name) {
  // readdir returns nullptr both at the end and on an error; only errno tells them apart.
  errno = 0;
  const dirent* entry = ::readdir(static_cast<DIR*>(directory));
  name = entry == nullptr ? nullptr : entry->d_name;
  return entry == nullptr ? errno : 0;
}

void system_close_directory(void* directory) { ::closedir(static_cast<DIR*>(directory)); }

int system_path_status(const char* path, ReplayPathKind& kind, std::uint64_t& size_bytes) {
  struct stat path_stat {};
  kind = ReplayPathKind::kMissing;
  size_bytes = 0;
  if (::stat(path, &path_stat) != 0) return errno == ENOENT ? 0 : errno;
  kind = S_ISDIR(path_stat.st_mode)   ? ReplayPathKind::kDirectory
         : S_ISREG(path_stat.st_mode) ? ReplayPathKind::kRegularFile
                                      : ReplayPathKind::kOther;
  size_bytes = static_cast<std::uint64_t>(path_stat.st_size);
  return 0;
}

std::int64_t monotonic_now_ns() {
  timespec now{};
  ::clock_gettime(CLOCK_MONOTONIC, &now);
  return timespec_ns(now);
}

// Owns a directory of the file system for one listing pass.
class DirectoryHandle {
 public:
  DirectoryHandle(const ReplayFileSystem& file_system, const char* path)
      : file_system_(file_system), open_errno_(file_system.open_directory(path, dir_)) {}
  DirectoryHandle(const DirectoryHandle&) = delete;
  DirectoryHandle& operator=(const DirectoryHandle&) = delete;
  ~DirectoryHandle() {
    if (open_errno_ == 0) file_system_.close_directory(dir_);
  }
  int open_errno() const { return open_errno_; }
  int next(const char*& name) { return file_system_.next_entry(dir_, name); }

 private:
  const ReplayFileSystem& file_system_;
  void* dir_ = nullptr;
  int open_errno_;
};

}  // namespace

const ReplayFileSystem& system_replay_file_system() {
  static constexpr ReplayFileSystem kSystem{system_open_directory, system_next_entry,
                                            system_close_directory, system_path_status};
  return kSystem;
}

HalError ReplayCamera::fail_with_errno(const char* call, const char* path, int errno_value) {
  const char* name = ::strerrorname_np(errno_value);
  format_error_detail(detail_text_.data(), detail_text_.size(), "%s %s: %s (%s)", call, path,
                      std::strerror(errno_value), name != nullptr ? name : "unknown errno");
  last_error_detail_ = detail_text_.data();
  return hal_error_from_errno(errno_value);
}

ReplayCamera::ReplayCamera(std::string_view source, ReplayMode mode,
                           const ReplayFileSystem& file_system)
    : mode_(mode), file_system_(&file_system) {
  source_valid_ = !source.empty() && source.size() <= kMaxSourceChars;
  if (source_valid_) std::memcpy(source_.data(), source.data(), source.size());
}

const char* ReplayCamera::frame_path(std::size_t index) const {
  return index < frame_count_ ? names_.get() + name_offsets_[index] : "";
}

HalError ReplayCamera::add_path(std::string_view directory, std::string_view name) {
  const std::size_t bytes = directory.size() + (directory.empty() ? 0 : 1) + name.size() + 1;
  if (frame_count_ == frame_capacity_ || names_used_ + bytes > names_capacity_) {
    return HalError::kInvalidArgument;
  }
  char* out = names_.get() + names_used_;
  std::size_t pos = 0;
  if (!directory.empty()) {
    std::memcpy(out, directory.data(), directory.size());
    pos = directory.size();
    out[pos++] = '/';
  }
  std::memcpy(out + pos, name.data(), name.size());
  out[pos + name.size()] = '\0';
  name_offsets_[frame_count_++] = names_used_;
  names_used_ += bytes;
  return HalError::kNone;
}

template <typename Visit>
HalError ReplayCamera::for_each_frame_name(const char* directory, Visit visit) {
  DirectoryHandle dir(*file_system_, directory);
  if (dir.open_errno() != 0) return fail_with_errno("opendir", directory, dir.open_errno());
  const char* name = nullptr;
  int error = 0;
  while ((error = dir.next(name)) == 0 && name != nullptr) {
    if (has_frame_extension(name) && !visit(name)) break;
  }
  return error != 0 ? fail_with_errno("readdir", directory, error) : HalError::kNone;
}

HalError ReplayCamera::list_directory(const char* directory) {
  const std::string_view directory_view(directory);
  std::size_t count = 0;
  std::size_t bytes = 0;
  const auto count_name = [&](const char* name) {
    ++count;
    bytes += directory_view.size() + 1 + std::strlen(name) + 1;
    return true;
  };
  if (const HalError error = for_each_frame_name(directory, count_name); error != HalError::kNone) {
    return error;
  }
  if (count == 0) {
    last_error_detail_ = "no .fits/.fit/.fts/.pgm files in the replay directory";
    return HalError::kNotFound;
  }
  if (count > kMaxFrames) return HalError::kInvalidArgument;
  names_.reset(new (std::nothrow) char[bytes]);
  name_offsets_.reset(new (std::nothrow) std::size_t[count]);
  if (!names_ || !name_offsets_) return HalError::kNoMemory;
  names_capacity_ = bytes;
  frame_capacity_ = count;
  // A file created between the two passes is left out (the capacity is already fixed).
  if (const HalError error = for_each_frame_name(
          directory,
          [&](const char* name) { return add_path(directory_view, name) == HalError::kNone; });
      error != HalError::kNone) {
    return error;
  }
  const char* names = names_.get();
  std::sort(
      name_offsets_.get(), name_offsets_.get() + frame_count_,
      [names](std::size_t a, std::size_t b) { return std::strcmp(names + a, names + b) < 0; });
  // Entries that are not regular files or vanished are dropped, keeping the order; a file
  // whose status cannot be read is an error.
  std::size_t kept = 0;
  for (std::size_t i = 0; i < frame_count_; ++i) {
    const char* path = names + name_offsets_[i];
    ReplayPathKind kind = ReplayPathKind::kMissing;
    std::uint64_t size_bytes = 0;
    if (const int error = file_system_->path_status(path, kind, size_bytes); error != 0) {
      return fail_with_errno("stat", path, error);
    }
    if (kind == ReplayPathKind::kRegularFile) name_offsets_[kept++] = name_offsets_[i];
  }
  frame_count_ = kept;
  if (frame_count_ == 0) {
    last_error_detail_ = "no frame files in the replay directory";
    return HalError::kNotFound;
  }
  return HalError::kNone;
}

HalError ReplayCamera::list_files() {
  const std::string_view source(source_.data());
  const std::size_t count =
      static_cast<std::size_t>(std::count(source.begin(), source.end(), ',')) + 1;
  if (count > kMaxFrames) return HalError::kInvalidArgument;
  names_.reset(new (std::nothrow) char[source.size() + 1]);
  name_offsets_.reset(new (std::nothrow) std::size_t[count]);
  if (!names_ || !name_offsets_) return HalError::kNoMemory;
  names_capacity_ = source.size() + 1;
  frame_capacity_ = count;
  std::size_t begin = 0;
  while (begin <= source.size()) {
    std::size_t end = source.find(',', begin);
    if (end == std::string_view::npos) end = source.size();
    const std::string_view path = source.substr(begin, end - begin);
    if (path.empty()) {
      last_error_detail_ = "empty file name in the replay list";
      return HalError::kInvalidArgument;
    }
    if (const HalError error = add_path({}, path); error != HalError::kNone) return error;
    const char* listed = frame_path(frame_count_ - 1);
    ReplayPathKind kind = ReplayPathKind::kMissing;
    std::uint64_t size_bytes = 0;
    if (const int error = file_system_->path_status(listed, kind, size_bytes); error != 0) {
      return fail_with_errno("stat", listed, error);
    }
    if (kind != ReplayPathKind::kRegularFile) {
      last_error_detail_ = kind == ReplayPathKind::kMissing ? "a listed replay file does not exist"
                                                            : "a listed replay file is not a file";
      return HalError::kNotFound;
    }
    begin = end + 1;
  }
  return HalError::kNone;
}

HalError ReplayCamera::preload_frames() {
  std::size_t total_bytes = 0;
  for (std::size_t i = 0; i < frame_count_; ++i) {
    ReplayPathKind kind = ReplayPathKind::kMissing;
    std::uint64_t size_bytes = 0;
    if (const int error = file_system_->path_status(frame_path(i), kind, size_bytes); error != 0) {
      return fail_with_errno("stat", frame_path(i), error);
    }
    // A frame's pixels never take more bytes than its file (compared in 64 bits: a file past
    // 4 GiB does not wrap on a 32-bit target).
    total_bytes +=
        static_cast<std::size_t>(std::min<std::uint64_t>(size_bytes, kFrameFileCapacityBytes));
  }
  if (mode_ == ReplayMode::kAuto && total_bytes > kPreloadLimitBytes) return HalError::kNone;
  pixels_.reset(new (std::nothrow) std::byte[total_bytes]);
  preloaded_.reset(new (std::nothrow) PreloadedFrame[frame_count_]);
  if (!pixels_ || !preloaded_) return HalError::kNoMemory;
  std::size_t used_bytes = 0;
  for (std::size_t i = 0; i < frame_count_; ++i) {
    PreloadedFrame& entry = preloaded_[i];
    const std::size_t room = std::min(total_bytes - used_bytes, kFrameFileCapacityBytes);
    entry.offset_bytes = used_bytes;
    entry.error =
        read_frame_file(frame_path(i), std::span(pixels_.get() + used_bytes, room), entry.info);
    if (entry.error == HalError::kNone) used_bytes += entry.info.data_bytes;
  }
  return HalError::kNone;
}

HalError ReplayCamera::start() {
  stop();
  last_error_detail_ = "";
  if (!source_valid_) {
    last_error_detail_ = "replay source empty or too long";
    return HalError::kInvalidArgument;
  }
  const bool single = std::strchr(source_.data(), ',') == nullptr;
  ReplayPathKind kind = ReplayPathKind::kMissing;
  std::uint64_t size_bytes = 0;
  HalError error = HalError::kNone;
  if (const int status_error =
          single ? file_system_->path_status(source_.data(), kind, size_bytes) : 0;
      status_error != 0) {
    error = fail_with_errno("stat", source_.data(), status_error);
  } else {
    error = kind == ReplayPathKind::kDirectory ? list_directory(source_.data()) : list_files();
  }
  if (error == HalError::kNone && mode_ != ReplayMode::kStream) error = preload_frames();
  if (error == HalError::kNone && !preloaded_) {
    pixels_.reset(new (std::nothrow) std::byte[kFrameFileCapacityBytes]);
    if (!pixels_) error = HalError::kNoMemory;
  }
  if (error != HalError::kNone) {
    stop();
    return error;
  }
  start_monotonic_ns_ = monotonic_now_ns();
  started_ = true;
  return HalError::kNone;
}

HalError ReplayCamera::next_frame(FrameView& frame, int /*timeout_ms*/) {
  if (!started_) return HalError::kInvalidArgument;
  if (next_index_ >= frame_count_) return HalError::kEndOfStream;
  const std::size_t index = next_index_++;
  FrameFileInfo streamed;
  const FrameFileInfo* info = &streamed;
  const std::byte* pixels = pixels_.get();
  HalError error = HalError::kNone;
  if (preloaded_) {
    info = &preloaded_[index].info;
    pixels += preloaded_[index].offset_bytes;
    error = preloaded_[index].error;
  } else {
    error = read_frame_file(frame_path(index), std::span(pixels_.get(), kFrameFileCapacityBytes),
                            streamed);
  }
  // The streamed frame's info is gone after this call: the detail is copied.
  format_error_detail(detail_text_.data(), detail_text_.size(), "%s", info->error_detail);
  last_error_detail_ = detail_text_.data();
  if (error != HalError::kNone) return error;

  frame = frame_view(*info, std::span<const std::byte>(pixels, info->data_bytes));
  frame.sequence = index;
  // The monotonic time keeps the recording's spacing when the frames carry their UTC.
  if (info->has_utc && !has_first_utc_) {
    has_first_utc_ = true;
    first_utc_ns_ = info->utc_mid_unix_ns;
  }
  frame.monotonic_mid_ns = info->has_utc
                               ? start_monotonic_ns_ + (info->utc_mid_unix_ns - first_utc_ns_)
                               : monotonic_now_ns();
  return HalError::kNone;
}

HalError ReplayCamera::set_exposure_us(std::uint32_t /*exposure_us*/) {
  return HalError::kUnsupported;
}

HalError ReplayCamera::set_gain(std::uint32_t /*gain*/) { return HalError::kUnsupported; }

void ReplayCamera::stop() {
  started_ = false;
  names_.reset();
  name_offsets_.reset();
  pixels_.reset();
  preloaded_.reset();
  names_capacity_ = 0;
  names_used_ = 0;
  frame_count_ = 0;
  frame_capacity_ = 0;
  next_index_ = 0;
  has_first_utc_ = false;
}

}  // namespace zenith::hal
