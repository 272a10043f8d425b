// hal benchmarks: reading a 768 x 576 16-bit frame as PGM and as FITS (what the replay camera
// and the CLI do per frame), a preloaded replay frame, and a 4 KiB NOR program on the file
// flash. Files are written once to a temporary directory.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "hal/camera/replay/replay_camera.h"
#include "hal/flash/file/file_flash.h"
#include "hal/frame_file/frame_file.h"

namespace {

using zenith::hal::FrameFileInfo;
using zenith::hal::FrameView;
using zenith::hal::HalError;

// A directory with one PGM and one FITS frame of the sensor's size, kept for the whole run.
const std::string& bench_dir() {
  static const std::string dir = [] {
    std::string pattern = (std::filesystem::temp_directory_path() / "zenith_bench_XXXXXX").string();
    if (::mkdtemp(pattern.data()) == nullptr) std::abort();
    std::vector<std::uint16_t> samples(std::size_t{768} * 576);
    for (std::size_t i = 0; i < samples.size(); ++i) samples[i] = (i * 2654435761u) >> 20 & 4095;
    FrameView frame;
    frame.width_px = 768;
    frame.height_px = 576;
    frame.format = zenith::hal::PixelFormat::kMono16;
    frame.significant_bits = 12;
    frame.stride_bytes = 768 * 2;
    frame.data = std::as_bytes(std::span(samples));
    frame.has_utc = true;
    frame.utc_mid_unix_ns = 1'323'863'619'343'000'000;
    frame.exposure_us = 200'000;
    if (zenith::hal::write_pgm((pattern + "/frame.pgm").c_str(), frame) != HalError::kNone ||
        zenith::hal::write_fits((pattern + "/frame.fits").c_str(), frame) != HalError::kNone) {
      std::abort();
    }
    return pattern;
  }();
  return dir;
}

void read_frame(benchmark::State& state, const char* name) {
  const std::string path = bench_dir() + name;
  std::vector<std::byte> pixels(zenith::hal::kFrameFileCapacityBytes);
  FrameFileInfo info;
  for (auto _ : state) {
    if (zenith::hal::read_frame_file(path.c_str(), pixels, info) != HalError::kNone) {
      state.SkipWithError(info.error_detail);
      break;
    }
    benchmark::DoNotOptimize(pixels.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * 768 * 576 * 2);
}

void BM_ReadPgm16(benchmark::State& state) { read_frame(state, "/frame.pgm"); }
BENCHMARK(BM_ReadPgm16)->Unit(benchmark::kMicrosecond);

void BM_ReadFits16(benchmark::State& state) { read_frame(state, "/frame.fits"); }
BENCHMARK(BM_ReadFits16)->Unit(benchmark::kMicrosecond);

// One preloaded frame per iteration. A one-file recording ends after its frame, so each
// iteration restarts the camera (reading the file again) outside the measured time, which is
// taken by hand around next_frame(); the iteration count is fixed because the untimed restart
// costs four orders of magnitude more than the timed call.
void BM_ReplayPreloadedFrame(benchmark::State& state) {
  zenith::hal::ReplayCamera camera(bench_dir() + "/frame.fits", zenith::hal::ReplayMode::kPreload);
  FrameView frame;
  for (auto _ : state) {
    if (camera.start() != HalError::kNone) {
      state.SkipWithError("replay start failed");
      break;
    }
    const auto begin = std::chrono::steady_clock::now();
    const HalError error = camera.next_frame(frame, 0);
    benchmark::DoNotOptimize(frame.data.data());
    camera.release_frame();
    const auto end = std::chrono::steady_clock::now();
    if (error != HalError::kNone) {
      state.SkipWithError("replay frame failed");
      break;
    }
    state.SetIterationTime(std::chrono::duration<double>(end - begin).count());
  }
}
BENCHMARK(BM_ReplayPreloadedFrame)
    ->UseManualTime()
    ->Iterations(1000)
    ->Unit(benchmark::kMicrosecond);

void BM_FileFlashProgram4k(benchmark::State& state) {
  zenith::hal::FileFlash flash;
  const std::string path = bench_dir() + "/flash.bin";
  if (flash.open(path.c_str(), 64 * 1024, 4096) != HalError::kNone) {
    state.SkipWithError("flash open failed");
    return;
  }
  std::vector<std::byte> data(4096, std::byte{0x5A});
  std::size_t offset = 0;
  for (auto _ : state) {
    if (flash.program(offset, data) != HalError::kNone) state.SkipWithError("program failed");
    offset = (offset + 4096) % (64 * 1024);
  }
}
BENCHMARK(BM_FileFlashProgram4k)->Unit(benchmark::kMicrosecond);

}  // namespace
