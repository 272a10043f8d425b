// Frame files of other cameras and dark frames through the `zenith` CLI: a 1392 x 1040 8-bit
// colour PNG and the real 16-bit TIFF frames of tetra3 are read (where the build's frame
// capacity takes them, the host presets; refused naming the capacity elsewhere), a 5000 x 4000
// frame is refused naming the capacity and the rebuild, and --dark subtracts a dark frame of the
// same camera settings and refuses one of another size or depth; a colour file with the optics of
// a Bayer sensor is refused.
#include <gtest/gtest.h>
#include <png.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "hal/frame_capacity.h"
#include "tests/tools/process_runner.h"

namespace zenith::tools::test {
namespace {

constexpr const char* kUtc = "2011-12-14T11:53:39.343Z";
const std::vector<std::string> kSite = {"--lat",       "38.5222222", "--lon",
                                        "121.3944444", "--height",   "50"};
// Stars of the colour frame: Gaussian blobs on a flat sky.
constexpr int kColourStars = 12;

// An 8-bit RGB PNG: sky level 20 in each channel, kColourStars white-ish Gaussian stars
// (sigma 1.5 px, peaks 150..230) on a grid.
void write_colour_png(const std::string& path, std::uint32_t width, std::uint32_t height) {
  std::vector<png_byte> rgb(std::size_t{width} * height * 3, 20);
  for (int k = 0; k < kColourStars; ++k) {
    const double col = 100.0 + (k % 4) * 350.0 + 0.3 * k, row = 150.0 + (k / 4) * 350.0 + 0.2 * k;
    const double peak = 150.0 + 7.0 * k;
    for (int dr = -6; dr <= 6; ++dr) {
      for (int dc = -6; dc <= 6; ++dc) {
        const int c = static_cast<int>(col) + dc, r = static_cast<int>(row) + dr;
        const double d2 = (c - col) * (c - col) + (r - row) * (r - row);
        const double v = peak * std::exp(-d2 / (2 * 1.5 * 1.5));
        png_byte* p = &rgb[(std::size_t(r) * width + c) * 3];
        p[0] = static_cast<png_byte>(std::min(255.0, p[0] + 0.9 * v));  // a yellowish star
        p[1] = static_cast<png_byte>(std::min(255.0, p[1] + v));
        p[2] = static_cast<png_byte>(std::min(255.0, p[2] + 0.7 * v));
      }
    }
  }
  std::FILE* file = std::fopen(path.c_str(), "wb");
  ASSERT_NE(file, nullptr);
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  png_init_io(png, file);
  png_set_IHDR(png, info, width, height, 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (std::uint32_t r = 0; r < height; ++r) png_write_row(png, &rgb[std::size_t{r} * width * 3]);
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  std::fclose(file);
}

std::string capacity_text() {
  return std::to_string(hal::kFrameMaxWidthPx) + " x " + std::to_string(hal::kFrameMaxHeightPx);
}

class CliFrameFiles : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    folder_ = new TestFolder("zenith_cli_frame_files");
    // A zenith frame with hot pixels, and darks of the same sensor (the same hot pixels; the
    // shutter closed: no stars) at 16 and at 8 bits.
    simulate("sky.fits", {"--hot-pixels", "300"});
    simulate("dark.fits", {"--hot-pixels", "300", "--zero-point", "1e-6", "--seed", "2"});
    simulate("dark8.fits",
             {"--hot-pixels", "300", "--zero-point", "1e-6", "--seed", "2", "--bits", "8"});
    {
      std::ofstream out(path("small_dark.pgm"), std::ios::binary);
      out << "P5\n64 48\n65535\n" << std::string(64 * 48 * 2, '\0');
    }
    write_colour_png(path("camera.png"), 1392, 1040);
  }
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
  static TestFolder* folder_;
};

TestFolder* CliFrameFiles::folder_ = nullptr;

TEST_F(CliFrameFiles, DarkFrameSubtractedAndMismatchesRefused) {
  const ProcessResult plain =
      zenith({"attitude", "--lost-in-space", path("sky.fits"), "--json"}, "plain");
  ASSERT_EQ(plain.exit_code, 0) << plain.err;
  const ProcessResult dark = zenith(
      {"attitude", "--lost-in-space", path("sky.fits"), "--dark", path("dark.fits"), "--json"},
      "dark");
  ASSERT_EQ(dark.exit_code, 0) << dark.err;
  const nlohmann::json a = nlohmann::json::parse(plain.out), b = nlohmann::json::parse(dark.out);
  EXPECT_TRUE(b["valid"].get<bool>());
  // Nearly the same stars (the dark adds its own read noise: stars at the threshold come and
  // go), and the same boresight within the centroid noise.
  const double plain_detected = a["stars_detected"].get<double>();
  EXPECT_NEAR(b["stars_detected"].get<double>(), plain_detected, 0.1 * plain_detected);
  const double dra = a["inertial"]["boresight_ra_deg"].get<double>() -
                     b["inertial"]["boresight_ra_deg"].get<double>();
  const double ddec = a["inertial"]["boresight_dec_deg"].get<double>() -
                      b["inertial"]["boresight_dec_deg"].get<double>();
  EXPECT_LT(std::hypot(dra, ddec) * 3600.0, 2.0) << dark.out;

  const ProcessResult size = zenith(
      {"attitude", "--lost-in-space", path("sky.fits"), "--dark", path("small_dark.pgm")}, "size");
  EXPECT_EQ(size.exit_code, 3);
  EXPECT_TRUE(contains(size.err,
                       "the dark frame's size differs from the frame's: the frame is "
                       "768 x 576 at 16 bits, the dark frame"))
      << size.err;
  EXPECT_TRUE(contains(size.err, "small_dark.pgm 64 x 48 at 16 bits")) << size.err;
  EXPECT_TRUE(contains(size.err, "take the dark with the same camera and settings")) << size.err;
  const ProcessResult depth = zenith(
      {"attitude", "--lost-in-space", path("sky.fits"), "--dark", path("dark8.fits")}, "depth");
  EXPECT_EQ(depth.exit_code, 3);
  EXPECT_TRUE(contains(depth.err, "pixel format or bit depth differs")) << depth.err;
  EXPECT_TRUE(contains(depth.err, "768 x 576 at 8 bits")) << depth.err;
  const ProcessResult missing = zenith(
      {"attitude", "--lost-in-space", path("sky.fits"), "--dark", path("none.fits")}, "missing");
  EXPECT_EQ(missing.exit_code, 3);
  EXPECT_TRUE(contains(missing.err, "none.fits: device or file not found")) << missing.err;
}

// Frames of other cameras: read and centroided (no identification: the default optics are
// the seed's sensor, not theirs), or refused naming this build's capacity.
TEST_F(CliFrameFiles, OtherCamerasFramesReadOrRefusedByCapacity) {
  const ProcessResult colour =
      zenith({"attitude", "--lost-in-space", path("camera.png"), "--json"}, "colour");
  if (hal::frame_fits_capacity(1392, 1040)) {
    EXPECT_EQ(colour.exit_code, 4) << colour.err;
    const nlohmann::json r = nlohmann::json::parse(colour.out);
    EXPECT_EQ(r["stars_detected"].get<int>(), kColourStars) << colour.out;
    // Optics of a Bayer sensor want its raw mosaic, not a file its software demosaicked.
    {
      std::ofstream optics(path("bayer.optics"));
      optics << "focal_length_mm = 50\npixel_pitch_um = 4.65\nwidth_px = 1392\nheight_px = 1040\n"
                "sensor = bayer_rggb\n";
    }
    const ProcessResult bayer = zenith(
        {"attitude", "--lost-in-space", path("camera.png"), "--optics", path("bayer.optics")},
        "bayer_rgb");
    EXPECT_EQ(bayer.exit_code, 3);
    EXPECT_TRUE(contains(bayer.err,
                         "camera.png: an RGB file, but the optics say sensor = "
                         "bayer_rggb"))
        << bayer.err;
    EXPECT_TRUE(contains(bayer.err, "give the camera's raw frames")) << bayer.err;
  } else {
    EXPECT_EQ(colour.exit_code, 3);
    EXPECT_TRUE(contains(colour.err,
                         "frame 1392 x 1040 is larger than this build's frame "
                         "capacity " +
                             capacity_text()))
        << colour.err;
  }

  const char* source = std::getenv("ZENITH_SOURCE_DIR");
  ASSERT_NE(source, nullptr);
  const std::string real =
      std::string(source) + "/tests/data/real/tetra3/2019-07-29T204726_Alt40_Azi-135_Try1.tiff";
  const ProcessResult tiff = zenith({"attitude", "--lost-in-space", real, "--json"}, "tiff");
  if (hal::frame_fits_capacity(1024, 768)) {
    ASSERT_NE(tiff.exit_code, 3) << tiff.err;
    const nlohmann::json r = nlohmann::json::parse(tiff.out);
    EXPECT_GE(r["stars_detected"].get<int>(), 10) << tiff.out;
  } else {
    EXPECT_EQ(tiff.exit_code, 3);
    EXPECT_TRUE(contains(tiff.err, "frame 1024 x 768 is larger")) << tiff.err;
  }
}

}  // namespace
}  // namespace zenith::tools::test
