#include "hal/camera/replay/replay_camera.h"

#include <dirent.h>
#include <sys/stat.h>
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <new>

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

bool is_directory(const char* path) {
  struct stat path_stat {};
  return ::stat(path, &path_stat) == 0 && S_ISDIR(path_stat.st_mode);
}

bool is_regular_file(const char* path) {
  struct stat path_stat {};
  return ::stat(path, &path_stat) == 0 && S_ISREG(path_stat.st_mode);
}

std::int64_t monotonic_now_ns() {
  timespec now{};
  ::clock_gettime(CLOCK_MONOTONIC, &now);
  return std::int64_t{now.tv_sec} * 1'000'000'000 + now.tv_nsec;
}

// Owns a DIR* for one listing pass.
class DirectoryHandle {
 public:
  explicit DirectoryHandle(const char* path) : dir_(::opendir(path)) {}
  DirectoryHandle(const DirectoryHandle&) = delete;
  DirectoryHandle& operator=(const DirectoryHandle&) = delete;
  ~DirectoryHandle() {
    if (dir_ != nullptr) ::closedir(dir_);
  }
  DIR* get() const { return dir_; }

 private:
  DIR* dir_;
};

}  // namespace

ReplayCamera::ReplayCamera(std::string_view source, ReplayMode mode) : mode_(mode) {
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

HalError ReplayCamera::list_directory(const char* directory) {
  const std::string_view directory_view(directory);
  std::size_t count = 0;
  std::size_t bytes = 0;
  {
    DirectoryHandle dir(directory);
    if (dir.get() == nullptr) return hal_error_from_errno(errno);
    while (const dirent* entry = ::readdir(dir.get())) {
      if (!has_frame_extension(entry->d_name)) continue;
      ++count;
      bytes += directory_view.size() + 1 + std::strlen(entry->d_name) + 1;
    }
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
  {
    // A file created between the two passes is left out (the capacity is already fixed).
    DirectoryHandle dir(directory);
    if (dir.get() == nullptr) return hal_error_from_errno(errno);
    while (const dirent* entry = ::readdir(dir.get())) {
      if (!has_frame_extension(entry->d_name)) continue;
      if (add_path(directory_view, entry->d_name) != HalError::kNone) break;
    }
  }
  const char* names = names_.get();
  std::sort(
      name_offsets_.get(), name_offsets_.get() + frame_count_,
      [names](std::size_t a, std::size_t b) { return std::strcmp(names + a, names + b) < 0; });
  // Entries that are directories or vanished are dropped, keeping the order.
  const std::size_t* kept_end =
      std::remove_if(name_offsets_.get(), name_offsets_.get() + frame_count_,
                     [names](std::size_t offset) { return !is_regular_file(names + offset); });
  frame_count_ = static_cast<std::size_t>(kept_end - name_offsets_.get());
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
    if (!is_regular_file(frame_path(frame_count_ - 1))) {
      last_error_detail_ = "a listed replay file does not exist";
      return HalError::kNotFound;
    }
    begin = end + 1;
  }
  return HalError::kNone;
}

HalError ReplayCamera::preload_frames() {
  std::size_t total_bytes = 0;
  for (std::size_t i = 0; i < frame_count_; ++i) {
    struct stat file_stat {};
    if (::stat(frame_path(i), &file_stat) != 0) return hal_error_from_errno(errno);
    // A frame's pixels never take more bytes than its file.
    total_bytes += std::min(static_cast<std::size_t>(file_stat.st_size), kFrameFileCapacityBytes);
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
  HalError error =
      single && is_directory(source_.data()) ? list_directory(source_.data()) : list_files();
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
  last_error_detail_ = info->error_detail;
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
