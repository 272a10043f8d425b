// PNG frame reader through libpng. libpng reports errors by longjmp: each setjmp is in a
// function that owns nothing with a destructor, so the jump skips no clean-up.
#include <png.h>

#include <cerrno>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <vector>

#include "hal/frame_file/frame_file_error.h"
#include "hal/frame_file/image_frame_file.h"
#include "hal/frame_file/image_rows.h"

namespace zenith::hal {
namespace {

struct PngErrorText {
  char text[kFrameErrorDetailCapacity] = {};
};

[[noreturn]] void on_png_error(png_structp png, png_const_charp message) {
  auto* error = static_cast<PngErrorText*>(png_get_error_ptr(png));
  format_error_detail(error->text, sizeof error->text, "%s", message);
  png_longjmp(png, 1);
}

void on_png_warning(png_structp /*png*/, png_const_charp /*message*/) {}

struct PngHeader {
  png_uint_32 width = 0, height = 0;
  int bit_depth = 0, color_type = 0, interlace = 0;
};

// png_read_info and the IHDR; false when libpng failed (the message is in the error pointer).
bool read_png_header(png_structp png, png_infop info, std::FILE* file, PngHeader& header) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_init_io(png, file);
  png_set_sig_bytes(png, 8);
  png_read_info(png, info);
  png_get_IHDR(png, info, &header.width, &header.height, &header.bit_depth, &header.color_type,
               &header.interlace, nullptr, nullptr);
  return true;
}

// The transformations (16-bit samples to native order, de-interlacing) and the image into
// `rows`; false when libpng failed.
bool read_png_image(png_structp png, png_infop info, int bit_depth, png_bytepp rows) {
  if (setjmp(png_jmpbuf(png))) return false;
  if (bit_depth == 16) png_set_swap(png);  // PNG is big-endian; x86-64 and ARM are not
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  png_read_image(png, rows);
  png_read_end(png, nullptr);
  return true;
}

HalError refuse_png(FrameFileInfo& info, const char* what) {
  format_error_detail(info.error_detail, sizeof info.error_detail,
                      "PNG %s; this build takes %s, or FITS/PGM", what, kImageFormatsTaken);
  return HalError::kUnsupported;
}

// Owns the libpng structures and the file.
class PngReader {
 public:
  explicit PngReader(std::FILE* file) : file_(file) {
    png_ = png_create_read_struct(PNG_LIBPNG_VER_STRING, &error_, on_png_error, on_png_warning);
    if (png_ != nullptr) info_ = png_create_info_struct(png_);
  }
  PngReader(const PngReader&) = delete;
  PngReader& operator=(const PngReader&) = delete;
  ~PngReader() {
    if (png_ != nullptr) png_destroy_read_struct(&png_, &info_, nullptr);
    std::fclose(file_);
  }
  bool ok() const { return png_ != nullptr && info_ != nullptr; }
  png_structp png() const { return png_; }
  png_infop info() const { return info_; }
  const char* error() const { return error_.text; }

 private:
  std::FILE* file_;
  png_structp png_ = nullptr;
  png_infop info_ = nullptr;
  PngErrorText error_;
};

}  // namespace

HalError read_png(const char* path, std::span<std::byte> pixels, FrameFileInfo& info) {
  info = FrameFileInfo{};
  std::FILE* file = std::fopen(path, "rb");
  if (file == nullptr)
    return frame_file_fail(info, hal_error_from_errno(errno), "cannot open the PNG file");
  PngReader reader(file);
  png_byte signature[8] = {};
  if (std::fread(signature, 1, sizeof signature, file) != sizeof signature ||
      png_sig_cmp(signature, 0, sizeof signature) != 0) {
    return frame_file_fail(info, HalError::kCorrupt, "not a PNG file (no PNG signature)");
  }
  if (!reader.ok()) return frame_file_fail(info, HalError::kNoMemory, "libpng could not start");
  PngHeader header;
  if (!read_png_header(reader.png(), reader.info(), file, header)) {
    format_error_detail(info.error_detail, sizeof info.error_detail, "bad PNG header: %s",
                        reader.error());
    return HalError::kCorrupt;
  }
  if (header.color_type == PNG_COLOR_TYPE_PALETTE) {
    return refuse_png(info, "with a palette (indexed colour)");
  }
  if ((header.color_type & PNG_COLOR_MASK_ALPHA) != 0) {
    return refuse_png(info, header.color_type == PNG_COLOR_TYPE_GRAY_ALPHA
                                ? "grey with an alpha channel"
                                : "RGB with an alpha channel (RGBA)");
  }
  if (header.bit_depth != 8 && header.bit_depth != 16) {
    char what[64] = {};
    format_error_detail(what, sizeof what, "of %d bits a sample", header.bit_depth);
    return refuse_png(info, what);
  }
  const bool rgb = header.color_type == PNG_COLOR_TYPE_RGB;
  const std::size_t sample_bytes = header.bit_depth == 16 ? 2 : 1;
  const std::size_t frame_bytes = std::size_t{header.width} * header.height * sample_bytes;
  if (!frame_fits_capacity(header.width, header.height) || frame_bytes > pixels.size()) {
    return frame_file_fail_too_large(info, rgb ? "PNG (RGB)" : "PNG", header.width, header.height,
                                     static_cast<unsigned>(header.bit_depth), pixels.size());
  }

  // Grey frames are read in place; RGB ones through a host buffer of whole rows (an interlaced
  // PNG needs every row at once).
  const std::size_t row_bytes = std::size_t{header.width} * sample_bytes * (rgb ? 3 : 1);
  std::vector<std::byte> rgb_samples(rgb ? row_bytes * header.height : 0);
  std::byte* const target = rgb ? rgb_samples.data() : pixels.data();
  std::vector<png_bytep> rows(header.height);
  for (std::size_t r = 0; r < rows.size(); ++r) {
    rows[r] = reinterpret_cast<png_bytep>(target + r * row_bytes);
  }
  if (!read_png_image(reader.png(), reader.info(), header.bit_depth, rows.data())) {
    format_error_detail(info.error_detail, sizeof info.error_detail,
                        "PNG pixel data truncated or unreadable: %s", reader.error());
    return HalError::kCorrupt;
  }
  if (rgb) {
    rgb_rows_to_luminance(rgb_samples, header.width, header.height, sample_bytes == 2, pixels);
  }
  set_image_frame_info(info, header.width, header.height, sample_bytes == 2, rgb);
  return HalError::kNone;
}

}  // namespace zenith::hal
