// ReplayCamera: the `replay:DIR_OR_FILES` camera. Plays recorded FITS or PGM frames in order
// (a directory's *.fits/*.fit/*.fts/*.pgm files sorted by name, or a comma-separated list of
// files) with the times from their headers, then reports kEndOfStream. Everything is
// allocated in start(): the file list and either all frames read in advance (kPreload; then
// next_frame() does no file I/O and no library allocates, the way for reproducible runs and
// heap-counting tests) or one frame buffer that next_frame() reads each file into (kStream;
// cfitsio allocates internally while it reads a FITS file, PGM reading does not).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string_view>

#include "hal/camera.h"
#include "hal/frame_file/frame_file.h"

namespace zenith::hal {

// What a path is, for the replay camera's listing.
enum class ReplayPathKind : std::uint8_t { kMissing, kDirectory, kRegularFile, kOther };

// The directory and file-status calls the replay camera makes (opendir/readdir/closedir and
// stat by default), a seam so that tests can inject the errors a filesystem gives (EOVERFLOW,
// EIO). Each returns 0 or the call's errno value.
struct ReplayFileSystem {
  int (*open_directory)(const char* path, void*& directory);
  // `name` is nullptr after the last entry.
  int (*next_entry)(void* directory, const char*& name);
  void (*close_directory)(void* directory);
  // kMissing (return 0) for ENOENT: a file that vanished or was never there.
  int (*path_status)(const char* path, ReplayPathKind& kind, std::uint64_t& size_bytes);
};

// opendir/readdir/closedir/stat.
const ReplayFileSystem& system_replay_file_system();

enum class ReplayMode : std::uint8_t {
  kAuto,     // kPreload when the frame files take at most kPreloadLimitBytes, else kStream
  kPreload,  // read every frame in start()
  kStream,   // read each frame in next_frame()
};

class ReplayCamera final : public Camera {
 public:
  static constexpr std::size_t kPreloadLimitBytes = std::size_t{64} * 1024 * 1024;
  // Longest `source` text accepted (a comma list of many paths).
  static constexpr std::size_t kMaxSourceChars = 8192;
  // Most frames one replay plays.
  static constexpr std::size_t kMaxFrames = 100'000;

  // `source` is copied; start() returns kInvalidArgument if it was empty or too long.
  explicit ReplayCamera(std::string_view source, ReplayMode mode = ReplayMode::kAuto,
                        const ReplayFileSystem& file_system = system_replay_file_system());

  // Lists the frames and allocates the frame buffer. kNotFound if a listed file or the
  // directory does not exist, kEndOfStream never (an empty directory gives kNotFound); a
  // failed directory or status call gives its errno's HalError, and last_error_detail() names
  // the call, the path and the errno (never "no files").
  HalError start() override;
  // The next frame. kEndOfStream after the last; kCorrupt/kUnsupported for a bad file (see
  // last_error_detail(); the next call goes on with the following file), in either mode at
  // the same place. timeout_ms is not used: files are always ready.
  HalError next_frame(FrameView& frame, int timeout_ms) override;
  void release_frame() override {}
  // A recording's exposure and gain are fixed: both return kUnsupported.
  HalError set_exposure_us(std::uint32_t exposure_us) override;
  HalError set_gain(std::uint32_t gain) override;
  void stop() override;

  std::size_t frame_count() const { return frame_count_; }
  // The path of frame `index` (< frame_count()), NUL-terminated.
  const char* frame_path(std::size_t index) const;
  // What was wrong with the last file that failed to read, or why start() failed ("" if none).
  const char* last_error_detail() const override { return last_error_detail_; }
  bool preloaded() const { return static_cast<bool>(preloaded_); }

 private:
  HalError list_directory(const char* directory);
  // Calls visit(name) for each frame file name of `directory` until it returns false.
  template <typename Visit>
  HalError for_each_frame_name(const char* directory, Visit visit);
  HalError list_files();
  HalError add_path(std::string_view directory, std::string_view name);
  HalError preload_frames();
  // Records "<call> <path>: <errno text> (<errno name>)" as the detail; returns the HalError.
  HalError fail_with_errno(const char* call, const char* path, int errno_value);

  struct PreloadedFrame {
    std::size_t offset_bytes = 0;  // of the pixels in pixels_
    HalError error = HalError::kNone;
    FrameFileInfo info;
  };

  std::array<char, kMaxSourceChars + 1> source_{};
  bool source_valid_ = false;
  std::unique_ptr<char[]> names_;  // NUL-terminated paths, one after another
  std::size_t names_capacity_ = 0;
  std::size_t names_used_ = 0;
  std::unique_ptr<std::size_t[]> name_offsets_;  // start of each path in names_, play order
  std::size_t frame_count_ = 0;
  std::size_t frame_capacity_ = 0;
  ReplayMode mode_;
  std::unique_ptr<std::byte[]> pixels_;          // all frames, or the one frame buffer
  std::unique_ptr<PreloadedFrame[]> preloaded_;  // per frame, when preloaded
  std::size_t next_index_ = 0;
  bool started_ = false;
  bool has_first_utc_ = false;
  std::int64_t first_utc_ns_ = 0;
  std::int64_t start_monotonic_ns_ = 0;
  const char* last_error_detail_ = "";
  const ReplayFileSystem* file_system_;
  std::array<char, kFrameErrorDetailCapacity> detail_text_{};  // a formatted detail
};

}  // namespace zenith::hal
