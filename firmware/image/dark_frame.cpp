#include "firmware/image/dark_frame.h"

#include <algorithm>
#include <array>
#include <cstring>

namespace zenith::firmware {

const char* to_string(DarkError error) {
  switch (error) {
    case DarkError::kInvalidFrame:
      return "invalid frame (size, stride or data length)";
    case DarkError::kSizeMismatch:
      return "the dark frame's size differs from the frame's";
    case DarkError::kFormatMismatch:
      return "the dark frame's pixel format or bit depth differs from the frame's";
    case DarkError::kBufferTooSmall:
      return "the output buffer cannot hold the frame";
    case DarkError::kFrameCount:
      return "a median dark needs 1 to kMaxDarkFrames frames";
  }
  return "unknown dark frame error";
}

namespace {

bool is_mono16(const hal::FrameView& frame) { return frame.format == hal::PixelFormat::kMono16; }

std::size_t row_bytes(const hal::FrameView& frame) {
  return std::size_t{frame.width_px} * (is_mono16(frame) ? 2u : 1u);
}

void put(std::span<std::byte> out, bool mono16, std::size_t index, std::uint32_t value) {
  if (!mono16) {
    out[index] = static_cast<std::byte>(value);
    return;
  }
  const auto v = static_cast<std::uint16_t>(value);
  std::memcpy(&out[2 * index], &v, sizeof v);
}

// The frame's view of packed rows in `out`.
hal::FrameView packed_view(const hal::FrameView& like, std::span<const std::byte> out) {
  hal::FrameView view = like;
  view.stride_bytes = row_bytes(like);
  view.data = out.first(view.stride_bytes * like.height_px);
  return view;
}

DarkError mismatch(const hal::FrameView& a, const hal::FrameView& b) {
  if (a.width_px != b.width_px || a.height_px != b.height_px) return DarkError::kSizeMismatch;
  return DarkError::kFormatMismatch;
}

bool same_layout(const hal::FrameView& a, const hal::FrameView& b) {
  return a.width_px == b.width_px && a.height_px == b.height_px && a.format == b.format &&
         a.significant_bits == b.significant_bits;
}

}  // namespace

bool dark_frame_valid(const hal::FrameView& frame) {
  if (frame.width_px == 0 || frame.height_px == 0 || frame.stride_bytes < row_bytes(frame)) {
    return false;
  }
  return frame.data.size() >= (frame.height_px - 1) * frame.stride_bytes + row_bytes(frame);
}

std::uint32_t pixel_adu(const hal::FrameView& frame, std::size_t col, std::size_t row) {
  const std::byte* p = frame.data.data() + row * frame.stride_bytes;
  if (!is_mono16(frame)) return std::to_integer<std::uint32_t>(p[col]);
  std::uint16_t value = 0;
  std::memcpy(&value, p + 2 * col, sizeof value);
  return value;
}

Result<DarkLevel, DarkError> dark_level(const hal::FrameView& dark) {
  return lattice_level(dark, 0, 0, 1);
}

Result<DarkLevel, DarkError> lattice_level(const hal::FrameView& frame, std::size_t col0,
                                           std::size_t row0, std::size_t spacing) {
  if (!dark_frame_valid(frame) || spacing == 0 || col0 >= frame.width_px ||
      row0 >= frame.height_px) {
    return DarkError::kInvalidFrame;
  }
  const std::size_t cols = (frame.width_px - col0 + spacing - 1) / spacing;
  const std::size_t rows = (frame.height_px - row0 + spacing - 1) / spacing;
  const std::size_t pixels = cols * rows;
  // An odd step walks across columns as well as rows.
  std::size_t step = pixels / kPedestalSamples + 1;
  if (step % 2 == 0) ++step;
  std::array<std::uint16_t, kPedestalSamples> values{};
  std::size_t count = 0;
  for (std::size_t i = 0; i < pixels && count < values.size(); i += step) {
    values[count++] = static_cast<std::uint16_t>(
        pixel_adu(frame, col0 + spacing * (i % cols), row0 + spacing * (i / cols)));
  }
  const auto end = values.begin() + static_cast<std::ptrdiff_t>(count);
  const auto middle = values.begin() + static_cast<std::ptrdiff_t>(count / 2);
  std::nth_element(values.begin(), middle, end);
  DarkLevel level;
  level.median_adu = *middle;
  for (auto it = values.begin(); it != end; ++it) {
    const int deviation = static_cast<int>(*it) - static_cast<int>(level.median_adu);
    *it = static_cast<std::uint16_t>(deviation < 0 ? -deviation : deviation);
  }
  std::nth_element(values.begin(), middle, end);
  constexpr double kMadToSigma = 1.4826;
  level.sigma_adu = std::max(0.5, kMadToSigma * *middle);
  return level;
}

Result<std::uint32_t, DarkError> dark_pedestal_adu(const hal::FrameView& dark) {
  const auto level = dark_level(dark);
  if (!level) return level.error();
  return level->median_adu;
}

Status<DarkError> subtract_dark(const hal::FrameView& frame, const hal::FrameView& dark,
                                std::uint32_t pedestal_adu, std::span<std::byte> out,
                                hal::FrameView& corrected) {
  if (!dark_frame_valid(frame) || !dark_frame_valid(dark)) return DarkError::kInvalidFrame;
  if (!same_layout(frame, dark)) return mismatch(frame, dark);
  if (out.size() < row_bytes(frame) * frame.height_px) return DarkError::kBufferTooSmall;
  const bool mono16 = is_mono16(frame);
  const std::int64_t max_code = (std::int64_t{1} << frame.significant_bits) - 1;
  for (std::size_t row = 0; row < frame.height_px; ++row) {
    for (std::size_t col = 0; col < frame.width_px; ++col) {
      const std::int64_t value = std::int64_t{pixel_adu(frame, col, row)} -
                                 std::int64_t{pixel_adu(dark, col, row)} + pedestal_adu;
      put(out, mono16, row * frame.width_px + col,
          static_cast<std::uint32_t>(std::clamp<std::int64_t>(value, 0, max_code)));
    }
  }
  corrected = packed_view(frame, out);
  return Status<DarkError>::success();
}

Status<DarkError> median_dark(std::span<const hal::FrameView> frames, std::span<std::byte> out,
                              hal::FrameView& dark) {
  if (frames.empty() || frames.size() > kMaxDarkFrames) return DarkError::kFrameCount;
  const hal::FrameView& first = frames[0];
  for (const hal::FrameView& frame : frames) {
    if (!dark_frame_valid(frame)) return DarkError::kInvalidFrame;
    if (!same_layout(frame, first)) return mismatch(first, frame);
  }
  if (out.size() < row_bytes(first) * first.height_px) return DarkError::kBufferTooSmall;
  const bool mono16 = is_mono16(first);
  const std::size_t n = frames.size();
  std::array<std::uint32_t, kMaxDarkFrames> values{};
  for (std::size_t row = 0; row < first.height_px; ++row) {
    for (std::size_t col = 0; col < first.width_px; ++col) {
      for (std::size_t k = 0; k < n; ++k) values[k] = pixel_adu(frames[k], col, row);
      std::sort(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(n));
      const std::uint32_t median =
          n % 2 == 1 ? values[n / 2] : (values[n / 2 - 1] + values[n / 2]) / 2;
      put(out, mono16, row * first.width_px + col, median);
    }
  }
  dark = packed_view(first, out);
  dark.sequence = 0;
  dark.has_utc = false;
  return Status<DarkError>::success();
}

}  // namespace zenith::firmware
