// FramePipeline: one camera frame to identified stars with their observed places — centroids
// (firmware/image), observed places of the catalog cone around the prior (catalog/astrometry),
// and identification among them around the prior or by tracking the previous frame
// (catalog/identification). Identification works directly in `ned`, so its attitude is
// r_cam_from_ned and, for a base at rest, the previous frame's fit is the next prediction. Its
// output feeds a calibration (StarObservation) or an attitude (StarPair). All working memory (a few
// MB) is inside the object: create it once at start-up.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <numbers>

#include "calib/calibration_params.h"
#include "calib/fixed_vector.h"
#include "calib/optics.h"
#include "calib/result.h"
#include "catalog/astrometry.h"
#include "catalog/catalog.h"
#include "catalog/identification/star_identifier.h"
#include "firmware/attitude/attitude_estimate.h"
#include "firmware/image/centroid.h"
#include "hal/camera.h"

namespace zenith::firmware {

enum class PipelineError : std::uint8_t {
  kCentroiding,     // the frame could not be read (size, format)
  kAstrometry,      // the frame's time, site or weather were rejected
  kCatalogQuery,    // the cone search around the prior failed
  kIdentification,  // the stars could not be identified (too few, or not unambiguously)
  kAttitude,        // the matched stars do not determine an attitude
};

const char* to_string(PipelineError error);

struct PipelineConfig {
  calib::Optics optics;  // nominal optics: identification and uncalibrated attitude
  CentroidConfig centroid;
  catalog::IdentifierConfig identifier;
  double prior_radius_rad = 3.0 * std::numbers::pi / 180.0;  // mounting error covered
  // Centroid error model for attitude weights: sigma = psf_sigma / SNR, never below the floor.
  double psf_sigma_px = 1.0;
  double centroid_floor_px = 0.02;
};

// What is known of a frame besides its pixels.
struct FrameContext {
  catalog::ObservingConditions conditions;  // utc = middle of the exposure
  // The base attitude: known (factory calibration on a level base, INS on a ship) or a prior.
  Eigen::Matrix3d r_base_from_ned = Eigen::Matrix3d::Identity();
};

struct MatchedStar {
  std::uint32_t catalog_id = 0;
  float vmag = 0.0f;
  float snr = 0.0f;
  Eigen::Vector2d measured_px = Eigen::Vector2d::Zero();  // centred centroid (frames.md)
  Eigen::Vector3d dir_ned = Eigen::Vector3d::Zero();      // observed place at the frame's time
};

struct FrameStars {
  FixedVector<MatchedStar, kMaxStars> stars;
  std::size_t detected = 0;  // centroids found (after hot-pixel rejection)
  catalog::IdentificationMode mode = catalog::IdentificationMode::kPrior;
  double log10_false_match_probability = 0.0;
  double identification_rms_px = 0.0;
  Eigen::Matrix3d r_eq_from_ned = Eigen::Matrix3d::Identity();  // apparent equatorial of date
};

class FramePipeline {
 public:
  FramePipeline(const catalog::CatalogView& catalog, const PipelineConfig& config);

  // Centroids and identifies the stars of `frame` and attaches their observed places. Tracks
  // from the previous successful frame when there is one, else searches around the prior (the
  // base normal of context.r_base_from_ned).
  Status<PipelineError> process(const hal::FrameView& frame, const FrameContext& context,
                                FrameStars& out);

  // Attitude of the base from matched stars, applying `calibration` to the centroids.
  Result<AttitudeEstimate, PipelineError> attitude(const FrameStars& stars,
                                                   const calib::CalibrationParams& calibration);

  // Forget the previous frame: the next one is identified from the prior.
  void reset_tracking() { tracking_ = false; }

  // Details of the last failure, for messages.
  CentroidError last_centroid_error() const { return centroid_error_; }
  catalog::IdentificationError last_identification_error() const { return ident_error_; }
  catalog::AstrometryError last_astrometry_error() const { return astrometry_error_; }
  const CentroidResult& centroids() const { return centroids_; }

 private:
  const catalog::CatalogView& catalog_;
  PipelineConfig config_;
  catalog::IdentificationCamera camera_;
  CentroidWorkspace centroid_workspace_;
  CentroidResult centroids_;
  catalog::StarIdentifier identifier_;
  catalog::ObservedPlaceContext places_;
  catalog::Identification identification_;
  Status<PipelineError> load_candidates(const Eigen::Vector3d& boresight_ned, double radius_rad);

  std::array<catalog::CatalogStar, catalog::kMaxCandidates> cone_{};
  std::array<catalog::CatalogCandidate, catalog::kMaxCandidates> candidates_{};
  std::array<catalog::Detection, kMaxStars> detections_{};
  std::array<std::uint16_t, kMaxStars> detection_centroid_{};  // centroid index of a detection
  std::array<StarPair, kMaxStars> pairs_{};
  bool tracking_ = false;
  catalog::TrackingPrediction tracked_;
  std::size_t candidate_count_ = 0;
  CentroidError centroid_error_{};
  catalog::IdentificationError ident_error_{};
  catalog::AstrometryError astrometry_error_{};
};

}  // namespace zenith::firmware
