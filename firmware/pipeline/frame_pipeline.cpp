#include "firmware/pipeline/frame_pipeline.h"

#include <algorithm>
#include <cmath>

namespace zenith::firmware {

const char* to_string(PipelineError error) {
  switch (error) {
    case PipelineError::kCentroiding:
      return "the frame could not be read for centroiding";
    case PipelineError::kAstrometry:
      return "the frame's time, site or weather were rejected";
    case PipelineError::kCatalogQuery:
      return "the catalog cone search around the prior failed";
    case PipelineError::kIdentification:
      return "the stars could not be identified";
    case PipelineError::kAttitude:
      return "the matched stars do not determine an attitude";
  }
  return "unknown pipeline error";
}

namespace {

Eigen::Vector3d unit_from_radec(const catalog::RaDec& p) {
  return {std::cos(p.dec_rad) * std::cos(p.ra_rad), std::cos(p.dec_rad) * std::sin(p.ra_rad),
          std::sin(p.dec_rad)};
}

}  // namespace

FramePipeline::FramePipeline(const catalog::CatalogView& catalog, const PipelineConfig& config)
    : catalog_(catalog), config_(config), identifier_(config.identifier) {
  camera_.focal_x_px = config.optics.focal_length_x_px();
  camera_.focal_y_px = config.optics.focal_length_y_px();
  camera_.width_px = config.optics.width_px;
  camera_.height_px = config.optics.height_px;
}

Status<PipelineError> FramePipeline::load_candidates(const Eigen::Vector3d& boresight_ned,
                                                     double radius_rad) {
  const auto boresight = places_.icrs_from_ned(boresight_ned);
  if (!boresight.ok()) {
    astrometry_error_ = boresight.error();
    return PipelineError::kAstrometry;
  }
  const auto cone = catalog_.cone_search(unit_from_radec(*boresight), radius_rad, cone_);
  if (!cone.ok()) return PipelineError::kCatalogQuery;
  // A truncated cone keeps its brightest stars, which are the ones identification uses.
  candidate_count_ = 0;
  for (std::size_t i = 0; i < cone->count; ++i) {
    const auto place = places_.observed(cone_[i]);
    if (!place.ok()) continue;
    candidates_[candidate_count_++] = {cone_[i].id, place->dir_ned,
                                       static_cast<float>(cone_[i].vmag)};
  }
  return Status<PipelineError>::success();
}

Status<PipelineError> FramePipeline::process(const hal::FrameView& frame,
                                             const FrameContext& context, FrameStars& out) {
  out.stars.clear();
  out.detected = 0;
  const auto centroided = find_centroids(frame, config_.centroid, centroid_workspace_, centroids_);
  if (!centroided.ok()) {
    centroid_error_ = centroided.error();
    return PipelineError::kCentroiding;
  }
  out.detected = centroids_.stars.size();
  const auto initialised = places_.init(context.conditions);
  if (!initialised.ok()) {
    astrometry_error_ = initialised.error();
    return PipelineError::kAstrometry;
  }
  out.r_eq_from_ned = places_.r_ned_from_apparent().transpose();

  std::size_t detection_count = 0;
  for (std::size_t i = 0; i < centroids_.stars.size(); ++i) {
    const Centroid& c = centroids_.stars[i];
    if (c.flags & (kFlagSaturated | kFlagBorder | kFlagElongated)) continue;
    detection_centroid_[detection_count] = static_cast<std::uint16_t>(i);
    detections_[detection_count++] = {c.x_px, c.y_px, c.flux_adu};
  }
  const std::span<const catalog::Detection> detections(detections_.data(), detection_count);

  bool identified = false;
  if (tracking_) {
    // The predicted field plus the tracking tolerance: a small cone, fast.
    const double radius_rad = std::atan(0.5 * std::hypot(camera_.width_px, camera_.height_px) /
                                        std::min(camera_.focal_x_px, camera_.focal_y_px)) *
                                  1.05 +
                              config_.identifier.tracking_tolerance_px / camera_.focal_x_px;
    const Eigen::Vector3d boresight_ned = tracked_.r_cam_from_cat.row(2).transpose();
    const auto loaded = load_candidates(boresight_ned, radius_rad);
    if (!loaded.ok()) return loaded.error();
    const auto tracked = identifier_.track({candidates_.data(), candidate_count_}, detections,
                                           camera_, tracked_, identification_);
    identified = tracked.ok();
  }
  if (!identified) {
    catalog::IdentificationPrior prior;
    prior.boresight_cat = context.r_base_from_ned.transpose() * Eigen::Vector3d(0.0, 0.0, -1.0);
    prior.radius_rad = config_.prior_radius_rad;
    const auto loaded = load_candidates(
        prior.boresight_cat,
        catalog::StarIdentifier::candidate_cone_radius_rad(camera_, prior, config_.identifier));
    if (!loaded.ok()) return loaded.error();
    const auto found = identifier_.identify({candidates_.data(), candidate_count_}, detections,
                                            camera_, prior, identification_);
    if (!found.ok()) {
      tracking_ = false;
      ident_error_ = found.error();
      return PipelineError::kIdentification;
    }
  }
  tracking_ = true;
  tracked_.r_cam_from_cat = identification_.r_cam_from_cat;
  tracked_.focal_scale = identification_.focal_scale;
  out.mode = identification_.mode;
  out.log10_false_match_probability = identification_.log10_false_match_probability;
  out.identification_rms_px = identification_.residual_rms_px;

  for (const catalog::StarMatch& match : identification_.matches) {
    const catalog::Detection& d = detections_[match.detection];
    const catalog::CatalogCandidate& candidate = candidates_[match.candidate];
    MatchedStar star;
    star.catalog_id = candidate.catalog_id;
    star.vmag = candidate.vmag;
    star.snr = centroids_.stars[detection_centroid_[match.detection]].snr;
    star.measured_px = Eigen::Vector2d(d.x_px, d.y_px);
    star.dir_ned = candidate.dir_cat;
    if (!out.stars.push_back(star)) break;
  }
  return Status<PipelineError>::success();
}

Result<AttitudeEstimate, PipelineError> FramePipeline::attitude(
    const FrameStars& stars, const calib::CalibrationParams& calibration) {
  const double focal_px =
      0.5 * (config_.optics.focal_length_x_px() + config_.optics.focal_length_y_px());
  std::size_t n = 0;
  for (const MatchedStar& s : stars.stars) {
    const double sigma_px =
        std::max(config_.centroid_floor_px, config_.psf_sigma_px / std::max(1.0, double{s.snr}));
    pairs_[n++] = {calibration.base_from_measured(s.measured_px), s.dir_ned, sigma_px / focal_px};
  }
  const auto estimate = estimate_attitude({pairs_.data(), n});
  if (!estimate.ok()) return PipelineError::kAttitude;
  return *estimate;
}

}  // namespace zenith::firmware
