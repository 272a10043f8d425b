// Input and output vocabulary of star identification: the catalog candidates of a cone, the
// detected stars of a frame, the nominal camera, the prior, the fixed capacities and the
// IdentificationError codes. Kept apart from the solver so that the solver's helpers (sky
// grid, pair index, attitude fit) and a later lost-in-space solver share one vocabulary.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <numbers>
#include <string_view>

#include "calib/fixed_vector.h"

namespace zenith::catalog {

// Capacities of one solve. A cone of 4.5 deg radius holds about 1,000 stars to V 10.5 on
// average and a few thousand in the Milky Way; centroiding reports up to 256 stars.
inline constexpr std::size_t kMaxCandidates = 8192;
inline constexpr std::size_t kMaxDetections = 256;
// Brightest detections used to form pair hypotheses (the rest only verify).
inline constexpr std::size_t kMaxPatternDetections = 16;
// Brightest catalog candidates whose pairs enter the pair index.
inline constexpr std::size_t kMaxPatternStars = 1024;
inline constexpr std::size_t kMaxPatternPairs = 65536;

enum class IdentificationError {
  kBadInput,              // non-finite or non-positive optics, non-unit prior, bad config
  kTooManyCandidates,     // more than kMaxCandidates candidates
  kTooFewDetections,      // fewer detections than the minimum match count: refused up front
  kTooFewCandidates,      // fewer catalog candidates than the minimum match count
  kInsufficientEvidence,  // no hypothesis verified with enough matches: refused, not guessed
  kSearchExhausted,       // the hypothesis budget ran out before a hypothesis verified
  kTrackingLost,          // the predicted attitude did not verify (and no fallback was asked)
};

std::string_view to_string(IdentificationError error);

// One catalog star of the cone searched around the prior. `dir` is a unit vector in the frame
// the prior is given in (called `cat` below: ICRS for catalog places, or `ned` when the caller
// passes observed places).
struct CatalogCandidate {
  std::uint32_t catalog_id = 0;
  Eigen::Vector3d dir_cat = Eigen::Vector3d::UnitZ();
  float vmag = 0.0f;
};

// One detected star: centred image coordinates of frames.md (x = i - (W-1)/2, y = j - (H-1)/2)
// and a brightness used only to rank detections (flux or SNR, any positive unit).
struct Detection {
  double x_px = 0.0;
  double y_px = 0.0;
  double flux = 0.0;
};

// The nominal camera: focal length in pixels per axis (F_x, F_y of frames.md) and the frame
// size. The true focal length may differ by IdentifierConfig::focal_tolerance. Defaults: the
// seed's 160 mm lens on a 768 x 576 CCD of 6.4672 x 4.8306 mm.
struct IdentificationCamera {
  double focal_x_px = 19000.495;
  double focal_y_px = 19078.375;
  int width_px = 768;
  int height_px = 576;
};

// Prior for identification: the expected boresight (base normal turned into the `cat` frame
// by the caller from time, site and base attitude) and how far the true boresight may be from
// it (mounting error). Roll about the boresight is unknown.
struct IdentificationPrior {
  Eigen::Vector3d boresight_cat = Eigen::Vector3d::UnitZ();
  double radius_rad = 3.0 * std::numbers::pi / 180.0;
};

// A predicted attitude for tracking: the previous frame's fit, propagated by the caller.
struct TrackingPrediction {
  Eigen::Matrix3d r_cam_from_cat = Eigen::Matrix3d::Identity();
  double focal_scale = 1.0;  // true focal length / nominal, as fitted before
};

enum class IdentificationMode { kPrior, kTracking };

// One identified star.
struct StarMatch {
  std::uint16_t detection = 0;  // index into the detections given
  std::uint16_t candidate = 0;  // index into the candidates given
  std::uint32_t catalog_id = 0;
  double residual_px = 0.0;  // |measured - predicted| after the final fit
};

// The outcome of a successful solve.
struct Identification {
  IdentificationMode mode = IdentificationMode::kPrior;
  zenith::FixedVector<StarMatch, kMaxDetections> matches;
  Eigen::Matrix3d r_cam_from_cat = Eigen::Matrix3d::Identity();
  double focal_scale = 1.0;  // fitted focal length / nominal focal length
  double residual_rms_px = 0.0;
  double residual_rms_arcsec = 0.0;
  // Estimated probability that a wrong attitude would have produced this many matches: the
  // binomial tail of chance coincidences (local catalog density times the match disc) over
  // the unseeded detections, times the number of hypotheses tried. Underflows to 0; the log
  // keeps the magnitude.
  double false_match_probability = 1.0;
  double log10_false_match_probability = 0.0;
  std::size_t hypotheses_tested = 0;
  std::size_t detections_used = 0;  // detections considered (brightest kMaxDetections)

  std::size_t match_count() const { return matches.size(); }
  // Boresight (z_cam) in the `cat` frame.
  Eigen::Vector3d boresight_cat() const { return r_cam_from_cat.row(2).transpose(); }
};

}  // namespace zenith::catalog
