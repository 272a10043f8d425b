// StarIdentifier: identification of the detected stars of a frame in the catalog cone around a
// prior (boresight known to a few degrees, roll unknown, focal length known to +-2%), and
// tracking from a predicted attitude with the prior search as fallback.
//
// Prior search: the brightest detections form pairs; the catalog pairs of the brightest cone
// stars with a matching separation (over the whole focal-length tolerance) come from a
// sorted-distance index built per solve; each pair, in both orders, gives an attitude and a
// focal scale, which must put the boresight within the prior's radius and predict two more of
// the bright detections onto catalog stars. Surviving hypotheses are verified by fitting the
// attitude and scale to every detection whose predicted position lies within the match
// tolerance of a catalog star. A solution is accepted only with at least `min_matches`
// matches and an estimated false-match probability below the configured bound; otherwise the
// solver refuses.
//
// All memory is inside the object (about 1.3 MB): construct it once at start-up (static or
// long-lived), then solve frame after frame without allocating.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "calib/fixed_vector.h"
#include "calib/result.h"
#include "catalog/identification/attitude_fit.h"
#include "catalog/identification/identification_types.h"
#include "catalog/identification/pair_index.h"
#include "catalog/identification/sky_grid.h"

namespace zenith::catalog {

struct IdentifierConfig {
  double focal_tolerance = 0.02;  // |true / nominal focal length - 1| at most
  // Largest distance between a detection and its catalog star's predicted position before the
  // optics are calibrated (distortion, principal point, centroid noise).
  double match_tolerance_px = 3.0;
  // Largest error of a tracking prediction (motion between frames not propagated by the caller).
  double tracking_tolerance_px = 15.0;
  std::size_t pattern_detections = 8;  // brightest detections that form hypotheses (<= 16)
  // Pattern stars per field area, as a multiple of pattern_detections: margin for magnitude
  // scatter between catalog V and detected flux, and for density changes across the cone.
  double pattern_margin = 2.5;
  double min_pair_separation_px = 100.0;  // shorter pairs constrain the roll too weakly
  std::size_t min_matches = 6;
  double max_false_match_probability = 1e-6;
  std::size_t max_hypotheses = 200000;  // bounds the time of one prior search

  bool valid() const;
};

class StarIdentifier {
 public:
  StarIdentifier() = default;
  explicit StarIdentifier(const IdentifierConfig& config) : config_(config) {}

  const IdentifierConfig& config() const { return config_; }
  // A new configuration for the next solves (e.g. the match tolerance of a calibrated camera).
  void set_config(const IdentifierConfig& config) { config_ = config; }

  // Radius of the cone the caller should search around the prior for candidates: the prior's
  // radius plus the field's half diagonal at the shortest focal length, plus the tolerance.
  static double candidate_cone_radius_rad(const IdentificationCamera& camera,
                                          const IdentificationPrior& prior,
                                          const IdentifierConfig& config);

  // Identifies `detections` (centred pixels, any order; the brightest kMaxDetections are used)
  // among `candidates` (the cone of candidate_cone_radius_rad around the prior, unit vectors
  // in the prior's frame). On success fills `out` (mode kPrior). Errors: kBadInput,
  // kTooManyCandidates, kTooFewDetections, kTooFewCandidates, kInsufficientEvidence,
  // kSearchExhausted.
  Status<IdentificationError> identify(std::span<const CatalogCandidate> candidates,
                                       std::span<const Detection> detections,
                                       const IdentificationCamera& camera,
                                       const IdentificationPrior& prior, Identification& out);

  // Tracking: predicts every detection's catalog direction from `prediction`, matches it to
  // the nearest candidate within tracking_tolerance_px, then refits and rematches within
  // match_tolerance_px. `candidates` must cover the predicted field. On success fills `out`
  // (mode kTracking); kTrackingLost when the prediction does not verify.
  Status<IdentificationError> track(std::span<const CatalogCandidate> candidates,
                                    std::span<const Detection> detections,
                                    const IdentificationCamera& camera,
                                    const TrackingPrediction& prediction, Identification& out);

  // track(), and identify() with `prior` when tracking fails; `candidates` must cover the
  // prior's cone. `out.mode` tells which one succeeded; errors are those of identify().
  Status<IdentificationError> track_or_identify(std::span<const CatalogCandidate> candidates,
                                                std::span<const Detection> detections,
                                                const IdentificationCamera& camera,
                                                const TrackingPrediction& prediction,
                                                const IdentificationPrior& prior,
                                                Identification& out);

 private:
  using Matches = zenith::FixedVector<StarMatch, kMaxDetections>;

  Status<IdentificationError> prepare(std::span<const CatalogCandidate> candidates,
                                      std::span<const Detection> detections,
                                      const IdentificationCamera& camera);
  std::size_t select_pattern_stars(const IdentificationPrior& prior);
  void match_all(const Eigen::Matrix3d& r_cam_from_cat, double focal_scale, double tolerance_px,
                 Matches& matches);
  AttitudeFit refine(Matches& matches, double focal_scale, double tolerance_px);
  // Final rematch with a tolerance adapted to the residuals, the false-match estimate, and the
  // acceptance test; fills `out` and returns true when the solution is accepted.
  bool finish(const AttitudeFit& fit, std::size_t hypotheses, IdentificationMode mode,
              Identification& out);
  double tolerance_rad(double tolerance_px, double focal_scale) const;

  IdentifierConfig config_{};
  SkyGrid grid_;
  PairIndex pairs_;
  std::span<const CatalogCandidate> candidates_;
  std::span<const Detection> detections_;
  IdentificationCamera camera_{};
  std::size_t detections_used_ = 0;
  std::array<std::uint16_t, kMaxDetections> by_flux_{};
  std::array<std::uint16_t, kMaxCandidates> by_vmag_{};
  std::array<std::uint32_t, kMaxCandidates> claim_stamp_{};
  std::array<std::uint16_t, kMaxCandidates> claim_slot_{};
  std::uint32_t stamp_ = 0;
  Matches work_;
};

}  // namespace zenith::catalog
