// `zenith dark -o DARK FRAME...`: the dark frame that `--dark` subtracts (attitude, calibrate),
// the per-pixel median of 3 to 15 frames taken with the lens capped at the sky frames' exposure,
// gain and temperature (firmware/image/dark_frame.h: median_dark). Reports the hot and warm
// pixels the device's dark map would hold of the same frames (firmware/image/dark_frame_map.h:
// DarkTake, the same threshold and rule), and refuses frames that do not look dark with its
// reason.
#include <algorithm>
#include <array>
#include <cctype>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "firmware/image/dark_frame.h"
#include "firmware/image/dark_frame_map.h"
#include "tools/zenith/cli_support.h"
#include "tools/zenith/commands.h"

namespace zenith::tools {
namespace {

struct DarkArgs {
  std::vector<std::string> frames;
  std::string output;
  bool json = false;
};

std::string layout_text(const hal::FrameFileInfo& info) {
  return std::to_string(info.width_px) + " x " + std::to_string(info.height_px) + " at " +
         std::to_string(info.significant_bits) + " bits";
}

// Whether -o names a FITS file (else PGM); a usage error for other names, before any frame is
// read.
bool fits_output(const std::string& path) {
  std::string lower = path;
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  const bool fits = lower.ends_with(".fits") || lower.ends_with(".fit") || lower.ends_with(".fts");
  if (!fits && !lower.ends_with(".pgm")) {
    throw CommandError(ExitStatus::kUsage,
                       "-o " + path +
                           ": give a .fits or .pgm file name (the formats --dark reads "
                           "back at the frames' bit depth)");
  }
  return fits;
}

// Writes the dark as FITS or PGM. FITS holds 8 or 16 bits only; a frame of other significant
// bits (a 12-bit PGM) keeps them in PGM, where `--dark` reads the same depth back.
void write_dark(const std::string& path, bool fits, const hal::FrameView& dark) {
  if (fits && dark.significant_bits != 8 && dark.significant_bits != 16) {
    throw CommandError(ExitStatus::kUsage,
                       "-o " + path + ": the frames have " + std::to_string(dark.significant_bits) +
                           " significant bits, which FITS does not record: write a .pgm dark "
                           "(it keeps the bit depth)");
  }
  const hal::HalError error =
      fits ? hal::write_fits(path.c_str(), dark) : hal::write_pgm(path.c_str(), dark);
  if (error != hal::HalError::kNone) {
    throw CommandError(ExitStatus::kUnreadableInput,
                       path + ": cannot write the dark frame: " + hal::to_string(error));
  }
}

void run_dark(const DarkArgs& args) {
  const bool fits = fits_output(args.output);
  if (args.frames.size() < firmware::kMinDarkTakeFrames) {
    throw CommandError(ExitStatus::kUsage,
                       "give at least " + std::to_string(firmware::kMinDarkTakeFrames) +
                           " dark frames (got " + std::to_string(args.frames.size()) +
                           "): the median of 1 or 2 frames keeps a cosmic ray as a hot pixel");
  }
  if (args.frames.size() > firmware::kMaxDarkFrames) {
    throw CommandError(ExitStatus::kUsage,
                       "give at most " + std::to_string(firmware::kMaxDarkFrames) +
                           " dark frames (got " + std::to_string(args.frames.size()) + ")");
  }
  std::vector<LoadedFrame> frames;
  for (const std::string& path : args.frames) {
    frames.push_back(load_frame(path));
    const hal::FrameFileInfo& first = frames.front().info;
    const hal::FrameFileInfo& info = frames.back().info;
    if (info.width_px != first.width_px || info.height_px != first.height_px ||
        info.format != first.format || info.significant_bits != first.significant_bits) {
      throw CommandError(ExitStatus::kUnreadableInput,
                         path + ": " + layout_text(info) + ", but " + frames.front().path + " is " +
                             layout_text(first) +
                             " — take every dark frame with the same camera settings");
    }
  }
  std::vector<hal::FrameView> views;
  for (const LoadedFrame& f : frames) views.push_back(f.view());

  // The device's rule for hot and warm pixels, run on the same frames.
  auto take = std::make_unique<firmware::DarkTake>();
  auto map = std::make_unique<firmware::DarkPixelMap>();
  const auto begun = take->begin(static_cast<std::uint32_t>(views.size()));
  bool mapped = begun.ok();
  for (const hal::FrameView& v : views) mapped = mapped && take->add(v).ok();
  mapped = mapped && take->finish(*map).ok();
  if (!mapped) {
    std::array<char, 240> reason{};
    firmware::format_dark_take_refusal(take->refusal(), reason);
    const std::uint32_t frame = take->refusal().frame;
    const std::string named = frame > 0 ? " (" + args.frames[frame - 1] + ")" : "";
    throw CommandError(ExitStatus::kUnreadableInput,
                       std::string("not dark frames") + named + ": " + reason.data());
  }

  std::vector<std::byte> pixels(frames.front().info.data_bytes);
  hal::FrameView dark;
  const auto median = firmware::median_dark(views, pixels, dark);
  if (!median.ok()) {
    throw CommandError(ExitStatus::kUnreadableInput, std::string("cannot take the median: ") +
                                                         firmware::to_string(median.error()));
  }
  dark.exposure_us = frames.front().info.exposure_us;
  write_dark(args.output, fits, dark);

  const nlohmann::json j = {{"output", args.output},
                            {"frames", views.size()},
                            {"width_px", dark.width_px},
                            {"height_px", dark.height_px},
                            {"significant_bits", dark.significant_bits},
                            {"pedestal_adu", map->pedestal_adu},
                            {"noise_adu", map->noise_adu},
                            {"threshold_adu", map->threshold_adu},
                            {"hot_level_adu", map->hot_level_adu()},
                            {"hot_pixels", map->hot_count()},
                            {"warm_pixels", map->warm_count()},
                            {"pixels_not_kept", map->pixels_dropped}};
  if (args.json) {
    std::cout << j.dump(2) << "\n";
    return;
  }
  std::printf(
      "%s: median of %zu frames, %s; level %u ADU, noise %.1f ADU; %zu hot pixels (offset >= "
      "%u ADU) and %zu warm (more than %u ADU above the level in most frames)",
      args.output.c_str(), views.size(), layout_text(frames.front().info).c_str(),
      static_cast<unsigned>(map->pedestal_adu), static_cast<double>(map->noise_adu),
      map->hot_count(), map->hot_level_adu(), map->warm_count(),
      static_cast<unsigned>(map->threshold_adu));
  if (map->pixels_dropped > 0) {
    std::printf("; %u more beyond the device map's %zu", map->pixels_dropped,
                firmware::kMaxDarkPixels);
  }
  std::printf("\n");
}

}  // namespace

void register_dark_command(CLI::App& app) {
  auto args = std::make_shared<DarkArgs>();
  CLI::App* cmd = app.add_subcommand(
      "dark", "Dark frame (for --dark) from frames taken with the lens capped: their median");
  cmd->footer(
      "Take 3 to 15 frames with the lens capped at the sky frames' exposure, gain and "
      "temperature; the median keeps the sensor's pattern (bias, hot and warm pixels) and drops "
      "a cosmic ray of one frame.\nExample: zenith dark -o dark.fits capped1.tiff capped2.tiff "
      "capped3.tiff, then zenith attitude sky.tiff --dark dark.fits ...");
  cmd->add_option("frames", args->frames, "Dark frames: FITS, PGM, PNG or TIFF, one camera setting")
      ->required();
  cmd->add_option("-o,--output", args->output,
                  "Dark frame to write: .fits (8 or 16 bits) or .pgm (any depth)")
      ->required();
  cmd->add_flag("--json", args->json, "Print what was written as JSON");
  cmd->callback([args] { run_dark(*args); });
}

}  // namespace zenith::tools
