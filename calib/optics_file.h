// The optics file: the camera as configuration. A text file of `key = value` lines ('#' starts
// a comment, blank lines ignored) read by the CLI (--optics FILE) and zenithd (--optics FILE);
// the keys, their units and ranges are in calib/README.md ("The optics file"). Parsed here from
// a caller's buffer: no heap, no exceptions, no file I/O (the caller reads the file).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "calib/optics.h"
#include "calib/result.h"

namespace zenith::calib {

// How the sensor's pixels sample colour. A Bayer mosaic's four colour sub-lattices are equalised
// before centroiding (firmware/image/bayer_luminance.h; host tools and zenithd), colour files are
// reduced to luminance by the reader.
enum class SensorLayout : std::uint8_t { kMono, kBayerRggb, kBayerBggr, kBayerGrbg, kBayerGbrg };

std::string_view to_string(SensorLayout layout);

// A camera described by an optics file.
struct CameraOptics {
  Optics optics;
  SensorLayout sensor = SensorLayout::kMono;
  int bit_depth = 16;  // significant bits of a pixel, 8..16
  // How far the true focal length may be from focal_length_mm (fraction): identification
  // searches this range. The seed's sensor (no file) is known to 1 %.
  double focal_length_tolerance = 0.05;
  // Faintest catalog star (V) that patterns and verification use; 0: derived from the field
  // (`zenith patterns build` records it in the pattern database).
  double mag_limit = 0.0;

  // Full angular size of the field along x and y, rad.
  double field_x_rad() const;
  double field_y_rad() const;
};

// Field sizes an optics file may describe: the larger side between these, degrees.
inline constexpr double kMinFieldDeg = 1.0;
inline constexpr double kMaxFieldDeg = 20.0;
inline constexpr double kMaxFocalLengthTolerance = 0.08;

enum class OpticsFileError : std::uint8_t {
  kSyntax,        // a line that is not `key = value`
  kUnknownKey,    // a key this reader does not know
  kDuplicateKey,  // a key given twice (or pixel_pitch_um with pixel_pitch_x_um/_y_um)
  kBadValue,      // a value that is not a number (or not a known word) or out of its range
  kMissingKey,    // focal_length_mm, a pixel pitch, width_px or height_px not given
  kBadField,      // the field these optics give is outside kMinFieldDeg..kMaxFieldDeg
};

std::string_view to_string(OpticsFileError error);

// Where a parse failed: the line (1-based, 0 for the whole file) and the key concerned.
struct OpticsFileDiagnostic {
  std::size_t line = 0;
  std::array<char, 48> key{};  // NUL-terminated, possibly cut short
};

[[nodiscard]] Result<CameraOptics, OpticsFileError> parse_optics_file(
    std::string_view text, OpticsFileDiagnostic& diagnostic);

}  // namespace zenith::calib
