// libFuzzer target: arbitrary bytes as a PGM frame file through hal::read_pgm (the replay
// camera's and the CLI's reader). A frame it accepts has consistent metadata and no sample
// above maxval, and written again by write_pgm it reads back the same.
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "hal/frame_file/frame_file.h"
#include "tests/fuzz/frame_fuzz_support.h"

namespace {

using namespace zenith;

using fuzz::check;
using fuzz::g_again;
using fuzz::g_pixels;

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const fuzz::InputFile input("pgm_fuzzer_input");
  static const fuzz::InputFile output("pgm_fuzzer_output");
  input.write(data, size);
  hal::FrameFileInfo info;
  if (hal::read_pgm(input.path(), g_pixels, info) != hal::HalError::kNone) {
    check(info.error_detail[0] != '\0');
    return 0;
  }
  const std::size_t sample_bytes = info.format == hal::PixelFormat::kMono8 ? 1 : 2;
  check(info.width_px > 0 && info.height_px > 0);
  check(info.maxval >= 1 && info.maxval <= 65535 && (sample_bytes == 1) == (info.maxval < 256));
  check(info.significant_bits >= 1 && info.significant_bits <= 16);
  check((info.maxval >> (info.significant_bits - 1)) == 1);
  check(info.stride_bytes == info.width_px * sample_bytes);
  check(info.data_bytes == info.stride_bytes * info.height_px && info.data_bytes <= size);
  for (std::size_t i = 0; i < info.data_bytes; i += sample_bytes) {
    std::uint16_t value = std::to_integer<std::uint16_t>(g_pixels[i]);
    if (sample_bytes == 2) std::memcpy(&value, &g_pixels[i], sizeof value);
    check(value <= info.maxval);
  }

  check(hal::write_pgm(output.path(), hal::frame_view(info, g_pixels), info.maxval) ==
        hal::HalError::kNone);
  hal::FrameFileInfo again;
  check(hal::read_pgm(output.path(), g_again, again) == hal::HalError::kNone);
  check(again.width_px == info.width_px && again.height_px == info.height_px);
  check(again.maxval == info.maxval && again.format == info.format);
  check(std::memcmp(g_again.data(), g_pixels.data(), info.data_bytes) == 0);
  return 0;
}
