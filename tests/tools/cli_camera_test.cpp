// A user's own camera through the `zenith` CLI: `zenith dark` makes the dark frame of three
// frames with the lens capped (warm pixels kept, a cosmic ray of one frame dropped, the warm
// pixels counted; too few frames, frames of other sizes and depths or with stars refused naming
// the file, as are an output of another format and one that cannot be written),
// and `zenith attitude --dark` with it sees no star at the warm pixels of a star frame; a raw
// Bayer mosaic (a rendered frame behind an RGGB filter with gains R 0.5, G 1.0, B 0.35) solved
// with Bayer optics gives the mono frame's centroids within their noise and its attitude.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <vector>

#include "hal/frame_file/frame_file.h"
#include "tests/tools/process_runner.h"

namespace zenith::tools::test {
namespace {

constexpr const char* kUtc = "2011-12-14T11:53:39.343Z";
const std::vector<std::string> kSite = {"--lat",       "38.5222222", "--lon",
                                        "121.3944444", "--height",   "50"};
constexpr std::uint16_t kWarmExcessAdu = 300;
// The centroider's window (about the rendered PSF's sigma), px: a centroid's noise is this over
// its SNR per axis.
constexpr double kPsfSigmaPx = 1.5;

// A 16-bit FITS frame in memory.
struct Fits {
  hal::FrameFileInfo info;
  std::vector<std::uint16_t> samples;
  std::uint16_t& at(std::uint32_t col, std::uint32_t row) {
    return samples[std::size_t{row} * info.width_px + col];
  }
};

Fits read(const std::string& path) {
  Fits f;
  std::vector<std::byte> bytes(hal::kFrameFileCapacityBytes);
  EXPECT_EQ(hal::read_fits(path.c_str(), bytes, f.info), hal::HalError::kNone) << path;
  f.samples.resize(f.info.data_bytes / 2);
  std::memcpy(f.samples.data(), bytes.data(), f.info.data_bytes);
  return f;
}

void write(const std::string& path, const Fits& f) {
  hal::FrameView view = hal::frame_view(f.info, std::as_bytes(std::span(f.samples)));
  const hal::FrameSite site = f.info.site;
  ASSERT_EQ(hal::write_fits(path.c_str(), view, f.info.has_site ? &site : nullptr),
            hal::HalError::kNone);
}

// A warm 2 x 2 defect at (col, row) .. (col + 1, row + 1): the centroider takes it for a star.
struct Defect {
  std::uint32_t col = 0, row = 0;
};

void add_defects(Fits& f, const std::vector<Defect>& defects) {
  for (const Defect& d : defects) {
    for (std::uint32_t dr = 0; dr < 2; ++dr) {
      for (std::uint32_t dc = 0; dc < 2; ++dc) f.at(d.col + dc, d.row + dr) += kWarmExcessAdu;
    }
  }
}

std::size_t centroids_near(const nlohmann::json& r, double col, double row, double radius_px) {
  std::size_t n = 0;
  for (const nlohmann::json& c : r["centroids"]) {
    if (std::hypot(c["col_px"].get<double>() - col, c["row_px"].get<double>() - row) <= radius_px)
      ++n;
  }
  return n;
}

class CliCamera : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { folder_ = new TestFolder("zenith_cli_camera"); }
  static void TearDownTestSuite() {
    delete folder_;
    folder_ = nullptr;
  }
  static std::string path(const std::string& name) { return *folder_ / name; }
  static void simulate(const std::string& name, const std::vector<std::string>& extra) {
    const ProcessResult r = simulate_frame(path(name), kUtc, kSite, extra, path("simulate"));
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static ProcessResult zenith(std::vector<std::string> args, const std::string& name) {
    args.insert(args.begin(), ZENITH_CLI);
    return run(args, path(name));
  }
  // The seed's sensor as an optics file with the given sensor layout.
  static std::string seed_optics(const std::string& name, const std::string& sensor) {
    std::ofstream out(path(name));
    out << "focal_length_mm = 160\npixel_pitch_x_um = " << 6467.2 / 768.0
        << "\npixel_pitch_y_um = " << 4830.6 / 576.0
        << "\nwidth_px = 768\nheight_px = 576\nfocal_length_tolerance = 0.01\nsensor = " << sensor
        << "\n";
    return path(name);
  }
  static TestFolder* folder_;
};

TestFolder* CliCamera::folder_ = nullptr;

TEST_F(CliCamera, DarkKeepsWarmPixelsDropsACosmicRayAndRemovesThemFromStarFrames) {
  simulate("sky.fits", {});
  const ProcessResult plain =
      zenith({"attitude", "--lost-in-space", path("sky.fits"), "--json"}, "plain");
  ASSERT_EQ(plain.exit_code, 0) << plain.err;
  const nlohmann::json sky = nlohmann::json::parse(plain.out);
  // Warm defects where the frame has no star (20 px from every centroid).
  std::vector<Defect> defects;
  for (std::uint32_t k = 0; k < 60 && defects.size() < 8; ++k) {
    const Defect d{40 + (k * 97) % 680, 40 + (k * 61) % 490};
    if (centroids_near(sky, d.col, d.row, 20.0) == 0) defects.push_back(d);
  }
  ASSERT_EQ(defects.size(), 8u);
  const Defect cosmic{defects[0].col + 30, defects[0].row + 30};

  // Three frames with the shutter closed (no stars), the defects in each, a cosmic ray in one.
  std::vector<std::string> darks;
  for (int k = 1; k <= 3; ++k) {
    const std::string name = "capped" + std::to_string(k) + ".fits";
    simulate(name, {"--zero-point", "1e-6", "--seed", std::to_string(10 + k)});
    Fits f = read(path(name));
    add_defects(f, defects);
    if (k == 2) {
      for (std::uint32_t i = 0; i < 3; ++i) f.at(cosmic.col + i, cosmic.row + i) += 5000;
    }
    write(path(name), f);
    darks.push_back(path(name));
  }
  std::vector<std::string> args = {"dark", "-o", path("dark.fits"), "--json"};
  args.insert(args.end(), darks.begin(), darks.end());
  const ProcessResult made = zenith(args, "dark");
  ASSERT_EQ(made.exit_code, 0) << made.err;
  const nlohmann::json report = nlohmann::json::parse(made.out);
  EXPECT_EQ(report["frames"].get<int>(), 3);
  EXPECT_EQ(report["warm_pixels"].get<int>(), 4 * 8) << made.out;
  EXPECT_EQ(report["hot_pixels"].get<int>(), 0) << made.out;
  Fits dark = read(path("dark.fits"));
  const int level = report["pedestal_adu"].get<int>();
  const int threshold = report["threshold_adu"].get<int>();
  for (const Defect& d : defects) EXPECT_GT(dark.at(d.col, d.row), level + threshold);
  for (std::uint32_t i = 0; i < 3; ++i) {
    EXPECT_LT(dark.at(cosmic.col + i, cosmic.row + i), level + threshold) << "cosmic ray kept";
  }
  // The text says what it counted.
  args.erase(args.begin() + 3);
  const ProcessResult text = zenith(args, "dark_text");
  ASSERT_EQ(text.exit_code, 0) << text.err;
  EXPECT_TRUE(contains(text.out, "median of 3 frames, 768 x 576 at 16 bits")) << text.out;
  EXPECT_TRUE(contains(text.out, "0 hot pixels")) << text.out;
  EXPECT_TRUE(contains(text.out, "and 32 warm")) << text.out;

  // A star frame of the same sensor: its warm defects are stars without the dark, gone with it.
  Fits warm = read(path("sky.fits"));
  add_defects(warm, defects);
  write(path("sky_warm.fits"), warm);
  const ProcessResult raw =
      zenith({"attitude", "--lost-in-space", path("sky_warm.fits"), "--json"}, "raw");
  const ProcessResult corrected = zenith(
      {"attitude", "--lost-in-space", path("sky_warm.fits"), "--dark", path("dark.fits"), "--json"},
      "corrected");
  ASSERT_EQ(corrected.exit_code, 0) << corrected.err;
  const nlohmann::json before = nlohmann::json::parse(raw.out);
  const nlohmann::json after = nlohmann::json::parse(corrected.out);
  std::size_t seen_before = 0;
  for (const Defect& d : defects) {
    seen_before += centroids_near(before, d.col + 0.5, d.row + 0.5, 1.5);
    EXPECT_EQ(centroids_near(after, d.col + 0.5, d.row + 0.5, 3.0), 0u)
        << "a star at the warm pixels " << d.col << ", " << d.row;
  }
  EXPECT_GE(seen_before, 6u) << "the defects should look like stars without the dark";
  EXPECT_TRUE(after["valid"].get<bool>());
}

TEST_F(CliCamera, DarkRefusesTooFewFramesFramesOfAnotherLayoutAndBadOutputs) {
  simulate("a.fits", {"--zero-point", "1e-6", "--seed", "21"});
  simulate("b.fits", {"--zero-point", "1e-6", "--seed", "22"});
  simulate("b8.fits", {"--zero-point", "1e-6", "--seed", "23", "--bits", "8"});
  {
    std::ofstream out(path("small.pgm"), std::ios::binary);
    out << "P5\n64 48\n65535\n" << std::string(64 * 48 * 2, '\0');
  }
  const ProcessResult two =
      zenith({"dark", "-o", path("d.fits"), path("a.fits"), path("b.fits")}, "two");
  EXPECT_EQ(two.exit_code, 2);
  EXPECT_TRUE(contains(two.err, "give at least 3 dark frames (got 2)")) << two.err;
  EXPECT_TRUE(contains(two.err, "cosmic ray")) << two.err;
  const ProcessResult size = zenith(
      {"dark", "-o", path("d.fits"), path("a.fits"), path("b.fits"), path("small.pgm")}, "size");
  EXPECT_EQ(size.exit_code, 3);
  EXPECT_TRUE(contains(size.err, "small.pgm: 64 x 48 at 16 bits, but")) << size.err;
  EXPECT_TRUE(contains(size.err, "a.fits is 768 x 576 at 16 bits")) << size.err;
  const ProcessResult depth = zenith(
      {"dark", "-o", path("d.fits"), path("a.fits"), path("b.fits"), path("b8.fits")}, "depth");
  EXPECT_EQ(depth.exit_code, 3);
  EXPECT_TRUE(contains(depth.err, "b8.fits: 768 x 576 at 8 bits")) << depth.err;
  const ProcessResult name =
      zenith({"dark", "-o", path("d.txt"), path("a.fits"), path("b.fits"), path("a.fits")}, "name");
  EXPECT_EQ(name.exit_code, 2);
  EXPECT_TRUE(contains(name.err, "d.txt: give a .fits or .pgm file name")) << name.err;
  const ProcessResult unwritable = zenith(
      {"dark", "-o", "/proc/zenith_dark.fits", path("a.fits"), path("b.fits"), path("a.fits")},
      "unwritable");
  EXPECT_EQ(unwritable.exit_code, 3);
  EXPECT_TRUE(contains(unwritable.err, "cannot write the dark frame")) << unwritable.err;
  // A frame with stars is not a dark.
  simulate("stars.fits", {"--seed", "24"});
  const ProcessResult light = zenith(
      {"dark", "-o", path("d.fits"), path("a.fits"), path("b.fits"), path("stars.fits")}, "light");
  EXPECT_EQ(light.exit_code, 3);
  EXPECT_TRUE(contains(light.err, "not dark frames (" + path("stars.fits") + ")")) << light.err;
  EXPECT_FALSE(std::filesystem::exists(path("d.fits")));
}

TEST_F(CliCamera, BayerMosaicSolvesWithTheMonoFramesCentroidsAndAttitude) {
  simulate("mono.fits", {"--seed", "31"});
  // Behind an RGGB filter: R at even rows and columns, B at odd ones, G between.
  Fits f = read(path("mono.fits"));
  for (std::uint32_t row = 0; row < f.info.height_px; ++row) {
    for (std::uint32_t col = 0; col < f.info.width_px; ++col) {
      const double gain = row % 2 == 0 ? (col % 2 == 0 ? 0.5 : 1.0) : (col % 2 == 0 ? 1.0 : 0.35);
      f.at(col, row) = static_cast<std::uint16_t>(std::lround(gain * f.at(col, row)));
    }
  }
  write(path("bayer.fits"), f);
  const ProcessResult mono = zenith({"attitude", "--lost-in-space", path("mono.fits"), "--optics",
                                     seed_optics("mono.optics", "mono"), "--json"},
                                    "mono");
  const ProcessResult bayer = zenith({"attitude", "--lost-in-space", path("bayer.fits"), "--optics",
                                      seed_optics("bayer.optics", "bayer_rggb"), "--json"},
                                     "bayer");
  ASSERT_EQ(mono.exit_code, 0) << mono.err;
  ASSERT_EQ(bayer.exit_code, 0) << bayer.err;
  const nlohmann::json m = nlohmann::json::parse(mono.out), b = nlohmann::json::parse(bayer.out);
  // Every isolated mono star of SNR 10 or more is found in the mosaic within 4 sigma of both
  // centroids.
  std::size_t compared = 0;
  for (const nlohmann::json& s : m["centroids"]) {
    const double snr = s["snr"].get<double>();
    if (snr < 10.0) continue;
    const double col = s["col_px"].get<double>(), row = s["row_px"].get<double>();
    // Blends (another star within 10 px) split or merge with the noise: not compared.
    if (centroids_near(m, col, row, 10.0) > 1) continue;
    const nlohmann::json* nearest = nullptr;
    double distance = 1e9;
    for (const nlohmann::json& t : b["centroids"]) {
      const double d = std::hypot(t["col_px"].get<double>() - col, t["row_px"].get<double>() - row);
      if (d < distance) {
        distance = d;
        nearest = &t;
      }
    }
    ASSERT_NE(nearest, nullptr);
    const double sigma =
        std::hypot(kPsfSigmaPx / snr, kPsfSigmaPx / (*nearest)["snr"].get<double>());
    EXPECT_LT(distance, 4.0 * std::sqrt(2.0) * sigma)
        << "star at " << col << ", " << row << " (SNR " << snr << ") and in the mosaic "
        << *nearest;
    ++compared;
  }
  EXPECT_GE(compared, 10u);
  // The same attitude within the noise of both.
  for (const char* axis : {"heading", "pitch", "roll"}) {
    const double tolerance =
        4.0 * std::hypot(m["sigma_deg"][axis].get<double>(), b["sigma_deg"][axis].get<double>());
    EXPECT_NEAR(b[std::string(axis) + "_deg"].get<double>(),
                m[std::string(axis) + "_deg"].get<double>(), tolerance)
        << axis;
  }
}

}  // namespace
}  // namespace zenith::tools::test
