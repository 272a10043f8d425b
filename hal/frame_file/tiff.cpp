// TIFF frame reader through libtiff: one page, in strips, 8- or 16-bit unsigned grey or
// interleaved RGB (any compression libtiff decodes).
#include <tiffio.h>

#include <cstdarg>
#include <cstdio>
#include <vector>

#include "hal/frame_file/frame_file_error.h"
#include "hal/frame_file/image_frame_file.h"
#include "hal/frame_file/image_rows.h"
#include "hal/posix_file.h"

namespace zenith::hal {
namespace {

struct TiffErrorText {
  char text[kFrameErrorDetailCapacity] = {};
};

// libtiff's messages go to the reader's error text (the first one kept), not to stderr.
int on_tiff_error(TIFF* /*tiff*/, void* user_data, const char* module, const char* format,
                  va_list args) {
  auto* error = static_cast<TiffErrorText*>(user_data);
  if (error->text[0] != '\0') return 1;
  char message[kFrameErrorDetailCapacity] = {};
  std::vsnprintf(message, sizeof message, format, args);
  format_error_detail(error->text, sizeof error->text, "%s: %s", module != nullptr ? module : "",
                      message);
  return 1;
}

int on_tiff_warning(TIFF* /*tiff*/, void* /*user_data*/, const char* /*module*/,
                    const char* /*format*/, va_list /*args*/) {
  return 1;
}

// Owns the open TIFF.
class TiffFile {
 public:
  explicit TiffFile(const char* path) {
    TIFFOpenOptions* options = TIFFOpenOptionsAlloc();
    if (options == nullptr) return;
    TIFFOpenOptionsSetErrorHandlerExtR(options, on_tiff_error, &error_);
    TIFFOpenOptionsSetWarningHandlerExtR(options, on_tiff_warning, nullptr);
    tiff_ = TIFFOpenExt(path, "r", options);
    TIFFOpenOptionsFree(options);
  }
  TiffFile(const TiffFile&) = delete;
  TiffFile& operator=(const TiffFile&) = delete;
  ~TiffFile() {
    if (tiff_ != nullptr) TIFFClose(tiff_);
  }
  TIFF* get() const { return tiff_; }
  const char* error() const { return error_.text; }

 private:
  TiffErrorText error_;
  TIFF* tiff_ = nullptr;
};

HalError refuse_tiff(FrameFileInfo& info, const char* what) {
  format_error_detail(info.error_detail, sizeof info.error_detail,
                      "TIFF %s; this build takes %s, or FITS/PGM", what, kImageFormatsTaken);
  return HalError::kUnsupported;
}

// The page's layout, with libtiff's defaults for absent tags.
struct TiffLayout {
  std::uint32_t width = 0, height = 0;
  std::uint16_t bits = 1, samples = 1, photometric = 0xFFFF, sample_format = SAMPLEFORMAT_UINT;
  std::uint16_t planar = PLANARCONFIG_CONTIG, extra_samples = 0;
  bool tiled = false;
};

TiffLayout read_layout(TIFF* tiff) {
  TiffLayout layout;
  TIFFGetField(tiff, TIFFTAG_IMAGEWIDTH, &layout.width);
  TIFFGetField(tiff, TIFFTAG_IMAGELENGTH, &layout.height);
  TIFFGetFieldDefaulted(tiff, TIFFTAG_BITSPERSAMPLE, &layout.bits);
  TIFFGetFieldDefaulted(tiff, TIFFTAG_SAMPLESPERPIXEL, &layout.samples);
  // A grey file without the tag is taken as BlackIsZero, as libtiff's readers do.
  if (TIFFGetField(tiff, TIFFTAG_PHOTOMETRIC, &layout.photometric) == 0 && layout.samples == 1) {
    layout.photometric = PHOTOMETRIC_MINISBLACK;
  }
  TIFFGetFieldDefaulted(tiff, TIFFTAG_SAMPLEFORMAT, &layout.sample_format);
  TIFFGetFieldDefaulted(tiff, TIFFTAG_PLANARCONFIG, &layout.planar);
  std::uint16_t* extra_types = nullptr;
  TIFFGetField(tiff, TIFFTAG_EXTRASAMPLES, &layout.extra_samples, &extra_types);
  layout.tiled = TIFFIsTiled(tiff) != 0;
  return layout;
}

// The refusal of a layout that is not taken, or nullptr.
const char* unsupported_layout(const TiffLayout& l, char* text, std::size_t capacity) {
  if (l.photometric == PHOTOMETRIC_PALETTE) return "with a palette (indexed colour)";
  if (l.sample_format == SAMPLEFORMAT_IEEEFP) {
    format_error_detail(text, capacity, "of %u-bit floating-point samples", l.bits);
    return text;
  }
  if (l.sample_format != SAMPLEFORMAT_UINT) {
    return "of signed or complex samples (SampleFormat not unsigned integer)";
  }
  if (l.extra_samples != 0) return "with an alpha or extra channel (ExtraSamples)";
  if (l.bits != 8 && l.bits != 16) {
    format_error_detail(text, capacity, "of %u bits a sample", l.bits);
    return text;
  }
  if (l.photometric == PHOTOMETRIC_MINISWHITE) return "of inverted grey (WhiteIsZero)";
  const bool grey = l.photometric == PHOTOMETRIC_MINISBLACK && l.samples == 1;
  const bool rgb = l.photometric == PHOTOMETRIC_RGB && l.samples == 3;
  if (!grey && !rgb) {
    format_error_detail(text, capacity,
                        "of photometric interpretation %u with %u samples a pixel (not grey or "
                        "RGB)",
                        l.photometric, l.samples);
    return text;
  }
  if (rgb && l.planar != PLANARCONFIG_CONTIG) return "with separate colour planes";
  if (l.tiled) return "in tiles";
  return nullptr;
}

}  // namespace

HalError read_tiff(const char* path, std::span<std::byte> pixels, FrameFileInfo& info) {
  info = FrameFileInfo{};
  {
    // libtiff reports only "cannot open": find out why from the system first.
    PosixFile probe;
    if (const HalError error = probe.open_read(path); error != HalError::kNone) {
      return frame_file_fail(info, error, "cannot open the TIFF file");
    }
  }
  TiffFile file(path);
  if (file.get() == nullptr) {
    format_error_detail(info.error_detail, sizeof info.error_detail, "not a readable TIFF: %s",
                        file.error());
    return HalError::kCorrupt;
  }
  TIFF* tiff = file.get();
  const tdir_t pages = TIFFNumberOfDirectories(tiff);
  if (pages != 1) {
    char what[96] = {};
    format_error_detail(what, sizeof what, "of %u pages (give one frame a file)",
                        static_cast<unsigned>(pages));
    return refuse_tiff(info, what);
  }
  const TiffLayout layout = read_layout(tiff);
  if (layout.width == 0 || layout.height == 0) {
    return frame_file_fail(info, HalError::kCorrupt, "TIFF width or height missing or zero");
  }
  char text[kFrameErrorDetailCapacity] = {};
  if (const char* what = unsupported_layout(layout, text, sizeof text)) {
    return refuse_tiff(info, what);
  }
  const bool rgb = layout.samples == 3;
  const bool sixteen_bit = layout.bits == 16;
  const std::size_t sample_bytes = sixteen_bit ? 2 : 1;
  const std::size_t frame_bytes = std::size_t{layout.width} * layout.height * sample_bytes;
  if (!frame_fits_capacity(layout.width, layout.height) || frame_bytes > pixels.size()) {
    return frame_file_fail_too_large(info, rgb ? "TIFF (RGB)" : "TIFF", layout.width, layout.height,
                                     layout.bits, pixels.size());
  }
  const std::size_t row_bytes = std::size_t{layout.width} * sample_bytes * layout.samples;
  if (static_cast<std::size_t>(TIFFScanlineSize(tiff)) != row_bytes) {
    return frame_file_fail(info, HalError::kCorrupt, "TIFF scanline size does not match its tags");
  }
  // Grey rows are read in place, RGB ones through one host row.
  std::vector<std::byte> rgb_row(rgb ? row_bytes : 0);
  const std::size_t out_row_bytes = std::size_t{layout.width} * sample_bytes;
  for (std::uint32_t row = 0; row < layout.height; ++row) {
    std::byte* const out = pixels.data() + row * out_row_bytes;
    if (TIFFReadScanline(tiff, rgb ? rgb_row.data() : out, row, 0) < 0) {
      format_error_detail(info.error_detail, sizeof info.error_detail,
                          "TIFF pixel data truncated or unreadable at row %u: %s", row,
                          file.error());
      return HalError::kCorrupt;
    }
    if (rgb) {
      rgb_rows_to_luminance(rgb_row, layout.width, 1, sixteen_bit, std::span(out, out_row_bytes));
    }
  }
  set_image_frame_info(info, layout.width, layout.height, sixteen_bit, rgb);
  return HalError::kNone;
}

}  // namespace zenith::hal
