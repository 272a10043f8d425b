// LostInSpaceSolver: identification of a frame's stars with no attitude prior. The brightest
// detections form 4-star patterns (brightest combinations first); each pattern's quantised
// edge ratios, within their measurement tolerance, are looked up in the pattern database; a
// database pattern whose exact geometry agrees gives an attitude and a focal scale, which is
// verified against the catalog cone it points at (match every detection, refit, rematch) and
// accepted only with enough matches and an estimated false-match probability, times the
// hypotheses tried, below the configured bound (1e-6). Otherwise the solver refuses.
//
// All memory is inside the object (a few MB, dominated by the verifying StarIdentifier and the
// catalog cone): construct it once at start-up (static or long-lived), then solve frame after
// frame without allocating. The core has no clock: time is bounded by a deadline the caller
// polls for the solver (SolveDeadline) and by a hypothesis budget.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "calib/fixed_vector.h"
#include "calib/result.h"
#include "catalog/catalog.h"
#include "catalog/identification/identification_types.h"
#include "catalog/identification/star_identifier.h"
#include "catalog/lost_in_space/pattern_database.h"

namespace zenith::catalog {

// Brightest detections that form patterns (the rest only verify).
inline constexpr std::size_t kMaxLostInSpacePatternDetections = 24;
// Detections read from the input (the brightest kMaxDetections of them are used).
inline constexpr std::size_t kMaxLostInSpaceInput = 4096;

enum class LostInSpaceError {
  kBadInput,              // non-finite or non-positive optics, bad configuration
  kDatabaseMismatch,      // the database was built from another catalog, or is empty
  kTooFewDetections,      // fewer detections than the minimum match count: refused up front
  kInsufficientEvidence,  // every pattern was tried, none verified: refused, not guessed
  kDeadline,              // the deadline passed before a hypothesis verified
  kBudgetExhausted,       // the hypothesis budget ran out before a hypothesis verified
};

std::string_view to_string(LostInSpaceError error);

// Time limit of one solve, polled between hypotheses. The catalog module has no clock: the
// caller passes a function that says whether the time is up, for example comparing hal's
// monotonic clock (or std::chrono::steady_clock on the host) with a time point in `context`.
// A null `expired` means no time limit (the hypothesis budget still bounds the solve).
struct SolveDeadline {
  bool (*expired)(const void* context) = nullptr;
  const void* context = nullptr;

  bool passed() const { return expired != nullptr && expired(context); }
};

struct LostInSpaceConfig {
  double focal_tolerance = 0.01;  // |true / nominal focal length - 1| at most
  // Largest distance between a detection and its catalog star's predicted position before the
  // optics are calibrated (distortion, principal point, centroid noise).
  double match_tolerance_px = 3.0;
  // Largest error of a detected pattern's edge, for the ratio lookup and the geometry check.
  double pattern_tolerance_px = 1.5;
  // Brightest detections that form patterns (<= kMaxLostInSpacePatternDetections).
  std::size_t pattern_detections = 24;
  std::size_t min_matches = 6;  // the four pattern stars included
  double max_false_match_probability = 1e-6;
  std::size_t max_hypotheses = 100000;  // attitude hypotheses verified, at most

  bool valid() const;
};

// One identified star.
struct LostInSpaceMatch {
  std::uint16_t detection = 0;  // index into the detections given
  std::uint32_t catalog_id = 0;
  double residual_px = 0.0;  // |measured - predicted| after the final fit
};

// The outcome of a successful solve. After a failed one only the counters (patterns_tried,
// hypotheses_tested, detections_used) are meaningful: they tell how far the search went.
struct LostInSpaceResult {
  zenith::FixedVector<LostInSpaceMatch, kMaxDetections> matches;
  // Rotation cam <- ICRS (catalog places at the catalog epoch, no aberration): row 2 is the
  // boresight in ICRS.
  Eigen::Matrix3d r_cam_from_icrs = Eigen::Matrix3d::Identity();
  double focal_scale = 1.0;  // fitted focal length / nominal focal length
  double residual_rms_px = 0.0;
  double residual_rms_arcsec = 0.0;
  // Estimated probability that a wrong attitude would have verified this well: the binomial
  // tail of chance coincidences at the solution's catalog density over the detections not in
  // the pattern, times the hypotheses tried. The log keeps the magnitude when it underflows.
  double log10_false_match_probability = 0.0;
  std::size_t hypotheses_tested = 0;  // attitudes verified against the catalog
  std::size_t patterns_tried = 0;     // detected 4-star patterns looked up
  std::size_t detections_used = 0;    // detections considered (brightest kMaxDetections)

  std::size_t match_count() const { return matches.size(); }
  Eigen::Vector3d boresight_icrs() const { return r_cam_from_icrs.row(2).transpose(); }
};

class LostInSpaceSolver {
 public:
  // `catalog` and `database` must outlive the solver; the database must have been built from
  // this catalog (checked by solve()).
  LostInSpaceSolver(const CatalogView& catalog, const PatternDatabaseView& database,
                    const LostInSpaceConfig& config = {});

  const LostInSpaceConfig& config() const { return config_; }

  // Identifies `detections` (centred pixels of frames.md with a brightness, any order; of the
  // first kMaxLostInSpaceInput, the brightest kMaxDetections are used) with no prior, for the
  // nominal `camera` (true focal length within config().focal_tolerance). On success fills `out`.
  // Errors: kBadInput, kDatabaseMismatch, kTooFewDetections, kInsufficientEvidence, kDeadline,
  // kBudgetExhausted.
  Status<LostInSpaceError> solve(std::span<const Detection> detections,
                                 const IdentificationCamera& camera, const SolveDeadline& deadline,
                                 LostInSpaceResult& out);

 private:
  // The brightest detections' directions at nominal focal length, and what a pattern of four of
  // them looks like.
  struct DetectedPattern;
  struct Hypothesis;

  std::size_t rank_detections(std::span<const Detection> detections);
  // Looks up one detected pattern; returns true when a hypothesis verified (out filled) and
  // sets `stop` when the deadline or the budget ends the search.
  bool try_pattern(const DetectedPattern& pattern, const SolveDeadline& deadline,
                   LostInSpaceResult& out, Status<LostInSpaceError>& stop);
  bool verify(const Hypothesis& hypothesis, LostInSpaceResult& out);

  const CatalogView& catalog_;
  const PatternDatabaseView& database_;
  LostInSpaceConfig config_{};
  StarIdentifier verifier_;

  // Per solve.
  std::span<const Detection> detections_;
  IdentificationCamera camera_{};
  std::size_t detections_used_ = 0;
  std::size_t hypotheses_ = 0;
  std::array<std::uint16_t, kMaxLostInSpaceInput> ranked_{};
  std::array<std::uint16_t, kMaxDetections> by_flux_{};
  std::array<Eigen::Vector3d, kMaxLostInSpacePatternDetections> pattern_dirs_cam_{};
  std::array<CatalogStar, kMaxCandidates> cone_{};
  std::array<CatalogCandidate, kMaxCandidates> candidates_{};
  Identification verified_{};
};

}  // namespace zenith::catalog
