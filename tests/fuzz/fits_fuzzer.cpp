// libFuzzer target: arbitrary bytes as a FITS frame file through hal::read_fits (cfitsio for
// the container; our code for the image checks and the time, exposure and site keywords). A
// frame it accepts has consistent metadata, and written again by write_fits it reads back with
// the same pixels, exposure, time (to the microsecond FITS dates keep) and site.
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "hal/frame_file/frame_file.h"
#include "tests/fuzz/frame_fuzz_support.h"

namespace {

using namespace zenith;

using fuzz::check;
using fuzz::g_again;
using fuzz::g_pixels;

// write_fits replaces its file by unlinking it first, which a /proc/self/fd path does not
// allow: the written copy goes to a temporary file of this process, removed at exit (the name
// is a plain array so that it outlives every static destructor).
const char* output_path() {
  static char path[64] = {};
  if (path[0] == '\0') {
    std::snprintf(path, sizeof path, "/tmp/fits_fuzzer_%d.fits", static_cast<int>(::getpid()));
    std::atexit([] { ::unlink(output_path()); });
  }
  return path;
}

std::int64_t floor_to_us(std::int64_t ns) { return ns - ((ns % 1000) + 1000) % 1000; }

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const fuzz::InputFile input("fits_fuzzer_input");
  input.write(data, size);
  hal::FrameFileInfo info;
  if (hal::read_fits(input.path(), g_pixels, info) != hal::HalError::kNone) {
    check(info.error_detail[0] != '\0');
    return 0;
  }
  const std::size_t sample_bytes = info.format == hal::PixelFormat::kMono8 ? 1 : 2;
  check(info.width_px > 0 && info.height_px > 0);
  check(info.stride_bytes == info.width_px * sample_bytes);
  check(info.data_bytes == info.stride_bytes * info.height_px);
  check(info.data_bytes <= g_pixels.size());
  check(!info.has_site ||
        (std::fabs(info.site.latitude_deg) <= 90.0 && std::fabs(info.site.longitude_deg) <= 360.0));
  check(!info.has_utc || info.utc_mid_iso[0] != '\0');

  const hal::FrameView frame = hal::frame_view(info, g_pixels);
  check(hal::write_fits(output_path(), frame, info.has_site ? &info.site : nullptr) ==
        hal::HalError::kNone);
  hal::FrameFileInfo again;
  check(hal::read_fits(output_path(), g_again, again) == hal::HalError::kNone);
  check(again.width_px == info.width_px && again.height_px == info.height_px);
  check(again.format == info.format && again.data_bytes == info.data_bytes);
  check(std::memcmp(g_again.data(), g_pixels.data(), info.data_bytes) == 0);
  check(again.exposure_us == info.exposure_us);
  check(again.has_utc == info.has_utc);
  if (info.has_utc) check(again.utc_mid_unix_ns == floor_to_us(info.utc_mid_unix_ns));
  check(again.has_site == info.has_site);
  if (info.has_site) {
    check(std::fabs(again.site.latitude_deg - info.site.latitude_deg) <= 1e-9);
    check(std::fabs(again.site.longitude_deg - info.site.longitude_deg) <= 1e-9);
  }
  return 0;
}
