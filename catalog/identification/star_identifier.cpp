#include "catalog/identification/star_identifier.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace zenith::catalog {

namespace {

constexpr double kArcsecPerRad = 180.0 * 3600.0 / std::numbers::pi;
// Bright detections tried per hypothesis before it is verified, and hits it needs among them.
constexpr std::size_t kQuickTries = 6;
constexpr std::size_t kQuickHits = 2;
// A two-star attitude errs in roll and scale by about (pair error) / (pair length); its
// prediction of a third star is given this many match tolerances at most.
constexpr double kQuickToleranceCap = 5.0;
// The final rematch uses this many residual RMS, within [kMinFinalTolerancePx, tolerance].
constexpr double kFinalToleranceRms = 4.0;
constexpr double kMinFinalTolerancePx = 1.0;
// The two stars a hypothesis starts from, and the four fitted parameters (three rotation
// angles and the focal scale) that can make two stars fit by construction, are not evidence.
constexpr std::size_t kFittedStars = 2;

bool finite_unit(const Eigen::Vector3d& v) {
  return v.allFinite() && std::abs(v.norm() - 1.0) < 1e-6;
}

bool valid_camera(const IdentificationCamera& camera) {
  return std::isfinite(camera.focal_x_px) && std::isfinite(camera.focal_y_px) &&
         camera.focal_x_px > 0.0 && camera.focal_y_px > 0.0 && camera.width_px > 0 &&
         camera.height_px > 0;
}

// Half the field diagonal, in radians, at nominal focal length.
double half_diagonal_rad(const IdentificationCamera& camera) {
  return std::atan(
      0.5 * std::hypot(camera.width_px / camera.focal_x_px, camera.height_px / camera.focal_y_px));
}

}  // namespace

std::string_view to_string(IdentificationError error) {
  switch (error) {
    case IdentificationError::kBadInput:
      return "bad identification input (optics, prior, candidates or configuration)";
    case IdentificationError::kTooManyCandidates:
      return "more catalog candidates than the identifier holds";
    case IdentificationError::kTooFewDetections:
      return "too few detected stars to identify";
    case IdentificationError::kTooFewCandidates:
      return "too few catalog candidates to identify";
    case IdentificationError::kInsufficientEvidence:
      return "no attitude hypothesis verified with enough matched stars";
    case IdentificationError::kSearchExhausted:
      return "hypothesis budget exhausted before a hypothesis verified";
    case IdentificationError::kTrackingLost:
      return "the predicted attitude did not verify";
  }
  return "unknown identification error";
}

bool IdentifierConfig::valid() const {
  return focal_tolerance >= 0.0 && focal_tolerance < 0.2 && match_tolerance_px > 0.0 &&
         tracking_tolerance_px >= match_tolerance_px && pattern_detections + 2 >= kQuickTries &&
         pattern_detections <= kMaxPatternDetections && pattern_margin >= 1.0 &&
         min_pair_separation_px >= 0.0 && min_matches >= kFittedStars + kQuickHits &&
         max_false_match_probability > 0.0 && max_false_match_probability < 1.0 &&
         max_hypotheses > 0;
}

double StarIdentifier::candidate_cone_radius_rad(const IdentificationCamera& camera,
                                                 const IdentificationPrior& prior,
                                                 const IdentifierConfig& config) {
  const double f = std::min(camera.focal_x_px, camera.focal_y_px);
  return prior.radius_rad + half_diagonal_rad(camera) / (1.0 - config.focal_tolerance) +
         config.match_tolerance_px / f;
}

double StarIdentifier::tolerance_rad(double tolerance_px, double focal_scale) const {
  return tolerance_px / (focal_scale * std::min(camera_.focal_x_px, camera_.focal_y_px));
}

Status<IdentificationError> StarIdentifier::prepare(std::span<const CatalogCandidate> candidates,
                                                    std::span<const Detection> detections,
                                                    const IdentificationCamera& camera) {
  if (!config_.valid() || !valid_camera(camera)) return IdentificationError::kBadInput;
  if (candidates.size() > kMaxCandidates) return IdentificationError::kTooManyCandidates;
  for (const CatalogCandidate& c : candidates) {
    if (!finite_unit(c.dir_cat)) return IdentificationError::kBadInput;
  }
  candidates_ = candidates;
  camera_ = camera;

  // Brightest detections first; detections with non-finite fields are left out.
  std::size_t n = 0;
  std::array<std::uint16_t, kMaxDetections> kept{};
  for (std::size_t i = 0; i < detections.size() && i <= 0xffff; ++i) {
    const Detection& d = detections[i];
    if (!std::isfinite(d.x_px) || !std::isfinite(d.y_px) || !std::isfinite(d.flux)) continue;
    const auto brighter = [&](std::uint16_t a, std::uint16_t b) {
      return detections[a].flux > detections[b].flux ||
             (detections[a].flux == detections[b].flux && a < b);
    };
    // Insertion into the sorted list of the brightest kMaxDetections.
    if (n == kMaxDetections && !brighter(static_cast<std::uint16_t>(i), kept[n - 1])) continue;
    std::size_t pos = n == kMaxDetections ? n - 1 : n++;
    while (pos > 0 && brighter(static_cast<std::uint16_t>(i), kept[pos - 1])) {
      kept[pos] = kept[pos - 1];
      --pos;
    }
    kept[pos] = static_cast<std::uint16_t>(i);
  }
  by_flux_ = kept;
  detections_ = detections;
  detections_used_ = n;
  if (n < config_.min_matches) return IdentificationError::kTooFewDetections;
  if (candidates.size() < config_.min_matches) return IdentificationError::kTooFewCandidates;
  return Status<IdentificationError>::success();
}

std::size_t StarIdentifier::select_pattern_stars(const IdentificationPrior& prior) {
  const std::size_t nc = candidates_.size();
  double min_cos = 1.0;
  for (std::size_t i = 0; i < nc; ++i) {
    by_vmag_[i] = static_cast<std::uint16_t>(i);
    min_cos = std::min(min_cos, candidates_[i].dir_cat.dot(prior.boresight_cat));
  }
  // As many pattern stars as the cone holds fields, times the bright detections and margin.
  const double cone_sr = 2.0 * std::numbers::pi * (1.0 - min_cos);
  const double field_sr =
      (camera_.width_px / camera_.focal_x_px) * (camera_.height_px / camera_.focal_y_px);
  const double wanted =
      std::ceil(config_.pattern_margin * static_cast<double>(config_.pattern_detections) * cone_sr /
                field_sr);
  const std::size_t m =
      std::min({nc, kMaxPatternStars,
                std::max(config_.pattern_detections, static_cast<std::size_t>(wanted))});
  const auto brighter = [&](std::uint16_t a, std::uint16_t b) {
    return candidates_[a].vmag < candidates_[b].vmag ||
           (candidates_[a].vmag == candidates_[b].vmag && a < b);
  };
  const auto first = by_vmag_.begin();
  const auto mid = first + static_cast<std::ptrdiff_t>(m);
  std::nth_element(first, mid, first + static_cast<std::ptrdiff_t>(nc), brighter);
  std::sort(first, mid, brighter);
  return m;
}

void StarIdentifier::match_all(const Eigen::Matrix3d& r_cam_from_cat, double focal_scale,
                               double tolerance_px, Matches& matches) {
  matches.clear();
  if (++stamp_ == 0) {
    claim_stamp_.fill(0);
    stamp_ = 1;
  }
  const double tol_rad = tolerance_rad(tolerance_px, focal_scale);
  const double px_per_rad = focal_scale * std::min(camera_.focal_x_px, camera_.focal_y_px);
  const Eigen::Matrix3d r_cat_from_cam = r_cam_from_cat.transpose();
  for (std::size_t rank = 0; rank < detections_used_; ++rank) {
    const std::uint16_t d = by_flux_[rank];
    const Eigen::Vector3d dir_cat =
        r_cat_from_cam * dir_cam_of(detections_[d], camera_, focal_scale);
    const int c = grid_.nearest(dir_cat, tol_rad);
    if (c < 0) continue;
    const double residual_px = (candidates_[c].dir_cat - dir_cat).norm() * px_per_rad;
    const StarMatch match{d, static_cast<std::uint16_t>(c), candidates_[c].catalog_id, residual_px};
    // One detection per catalog star: the closer one keeps it.
    if (claim_stamp_[c] == stamp_) {
      StarMatch& held = matches[claim_slot_[c]];
      if (residual_px < held.residual_px) held = match;
      continue;
    }
    claim_stamp_[c] = stamp_;
    claim_slot_[c] = static_cast<std::uint16_t>(matches.size());
    (void)matches.push_back(match);  // at most one match per detection: never full
  }
}

AttitudeFit StarIdentifier::refine(Matches& matches, double focal_scale, double tolerance_px) {
  AttitudeFit fit =
      fit_attitude_and_scale(matches.span(), detections_, candidates_, camera_, focal_scale);
  // A fit to a few clustered stars extrapolates poorly to the frame's far side: rematch and
  // refit until the match set stops growing, so that the fit spans the whole frame. The first
  // rounds use a wider disc to reach stars the early fit misplaces.
  constexpr int kMaxRounds = 8;
  constexpr int kWideRounds = 2;
  constexpr double kWideFactor = 2.0;
  std::size_t previous = 0;
  for (int round = 0; round < kMaxRounds; ++round) {
    const bool wide = round < kWideRounds;
    match_all(fit.r_cam_from_cat, fit.focal_scale, wide ? kWideFactor * tolerance_px : tolerance_px,
              matches);
    // A true hypothesis keeps the stars it was seeded with; a false one loses them.
    if (matches.size() < kFittedStars + kQuickHits) break;
    fit =
        fit_attitude_and_scale(matches.span(), detections_, candidates_, camera_, fit.focal_scale);
    if (!wide && matches.size() == previous) break;
    previous = matches.size();
  }
  return fit;
}

bool StarIdentifier::finish(const AttitudeFit& coarse, std::size_t hypotheses,
                            IdentificationMode mode, Identification& out) {
  if (work_.size() < config_.min_matches) return false;
  // A calibrated camera's tolerance may be below the minimum: it then bounds the minimum too.
  const double tolerance_px = std::clamp(kFinalToleranceRms * coarse.residual_rms_px,
                                         std::min(kMinFinalTolerancePx, config_.match_tolerance_px),
                                         config_.match_tolerance_px);
  match_all(coarse.r_cam_from_cat, coarse.focal_scale, tolerance_px, work_);
  if (work_.size() < config_.min_matches) return false;
  const AttitudeFit fit =
      fit_attitude_and_scale(work_.span(), detections_, candidates_, camera_, coarse.focal_scale);
  if (std::abs(fit.focal_scale - 1.0) > config_.focal_tolerance * 1.5) return false;

  // Chance coincidences: catalog stars per steradian around the solution's field times the
  // match disc, over the detections that were not fitted by construction.
  const Eigen::Vector3d boresight_cat = fit.r_cam_from_cat.row(2).transpose();
  const double field_radius_rad = half_diagonal_rad(camera_) / fit.focal_scale;
  const double field_sr = 2.0 * std::numbers::pi * (1.0 - std::cos(field_radius_rad));
  const double density_per_sr = static_cast<double>(std::max<std::size_t>(
                                    grid_.count_within(boresight_cat, field_radius_rad), 1)) /
                                field_sr;
  const double tol_rad = tolerance_rad(tolerance_px, fit.focal_scale);
  const double p = std::clamp(density_per_sr * std::numbers::pi * tol_rad * tol_rad, 1e-12, 0.5);
  const double log10_tail =
      log10_binomial_tail(work_.size() - kFittedStars, detections_used_ - kFittedStars, p);
  const double log10_pfalse = std::min(
      0.0, std::log10(static_cast<double>(std::max<std::size_t>(hypotheses, 1))) + log10_tail);
  if (log10_pfalse > std::log10(config_.max_false_match_probability)) return false;

  out.mode = mode;
  out.matches.clear();
  double sum2 = 0.0;
  for (StarMatch m : work_) {
    Eigen::Vector2d xy;
    if (!project_px(fit.r_cam_from_cat, fit.focal_scale, camera_, candidates_[m.candidate].dir_cat,
                    xy)) {
      return false;
    }
    m.residual_px =
        (Eigen::Vector2d(detections_[m.detection].x_px, detections_[m.detection].y_px) - xy).norm();
    sum2 += m.residual_px * m.residual_px;
    (void)out.matches.push_back(m);  // same capacity as work_
  }
  out.r_cam_from_cat = fit.r_cam_from_cat;
  out.focal_scale = fit.focal_scale;
  out.residual_rms_px = std::sqrt(sum2 / static_cast<double>(out.matches.size()));
  out.residual_rms_arcsec = out.residual_rms_px /
                            (fit.focal_scale * std::sqrt(camera_.focal_x_px * camera_.focal_y_px)) *
                            kArcsecPerRad;
  out.log10_false_match_probability = log10_pfalse;
  out.false_match_probability = std::pow(10.0, log10_pfalse);
  out.hypotheses_tested = hypotheses;
  out.detections_used = detections_used_;
  return true;
}

Status<IdentificationError> StarIdentifier::identify(std::span<const CatalogCandidate> candidates,
                                                     std::span<const Detection> detections,
                                                     const IdentificationCamera& camera,
                                                     const IdentificationPrior& prior,
                                                     Identification& out) {
  if (!finite_unit(prior.boresight_cat) || !(prior.radius_rad > 0.0) || !(prior.radius_rad < 0.3)) {
    return IdentificationError::kBadInput;
  }
  if (const auto status = prepare(candidates, detections, camera); !status) return status;
  grid_.build(prior.boresight_cat, candidates_);

  const double ft = config_.focal_tolerance;
  const double f_min = std::min(camera_.focal_x_px, camera_.focal_y_px);
  const double diagonal_rad = 2.0 * half_diagonal_rad(camera_) / (1.0 - ft);
  const double max_chord =
      2.0 * std::sin(0.5 * diagonal_rad) + 2.0 * config_.match_tolerance_px / f_min;
  const std::size_t pattern_stars = select_pattern_stars(prior);
  const std::size_t indexed =
      pairs_.build(candidates_, std::span(by_vmag_.data(), pattern_stars), max_chord);
  if (indexed < 2) return IdentificationError::kTooFewCandidates;

  // Pattern detections at nominal focal length, as (x / F_x, y / F_y): a focal scale s gives
  // the direction normalize(x / F_x, y / F_y, s).
  // The pair's two stars plus kQuickTries checks: two detections beyond the pattern ones.
  const std::size_t np = std::min(config_.pattern_detections, detections_used_);
  const std::size_t nq = std::min(np + 2, detections_used_);
  std::array<Eigen::Vector2d, kMaxPatternDetections + 2> plane{};
  std::array<Eigen::Vector2d, kMaxPatternDetections + 2> pixel{};
  for (std::size_t r = 0; r < nq; ++r) {
    const Detection& d = detections_[by_flux_[r]];
    plane[r] = {d.x_px / camera_.focal_x_px, d.y_px / camera_.focal_y_px};
    pixel[r] = {d.x_px, d.y_px};
  }
  const auto dir = [&](std::size_t r, double s) {
    return Eigen::Vector3d(plane[r].x(), plane[r].y(), s).normalized();
  };

  const double max_boresight_cos = std::cos(prior.radius_rad * 1.05);
  const double pair_tolerance_chord = 2.0 * config_.match_tolerance_px / f_min;
  std::size_t hypotheses = 0;
  for (std::size_t n = 1; n < np; ++n) {
    for (std::size_t m = 0; m < n; ++m) {
      const double separation_px = (pixel[m] - pixel[n]).norm();
      if (separation_px < config_.min_pair_separation_px) continue;
      const Eigen::Vector3d um = dir(m, 1.0);
      const Eigen::Vector3d un = dir(n, 1.0);
      const double chord = (um - un).norm();
      const double lo = chord / (1.0 + ft) - pair_tolerance_chord;
      const double hi = chord / (1.0 - ft) + pair_tolerance_chord;
      const Eigen::Vector2d mid_px = 0.5 * (pixel[m] + pixel[n]);

      // The bright detections that check a hypothesis, with their prediction tolerances.
      std::array<std::size_t, kQuickTries> checks{};
      std::array<double, kQuickTries> check_tol_px{};
      std::size_t check_count = 0;
      for (std::size_t r = 0; r < nq && check_count < kQuickTries; ++r) {
        if (r == m || r == n) continue;
        const double lever = (pixel[r] - mid_px).norm() / separation_px;
        checks[check_count] = r;
        check_tol_px[check_count] =
            config_.match_tolerance_px * std::min(1.0 + 2.0 * lever, kQuickToleranceCap);
        ++check_count;
      }

      for (const PatternPair& pair : pairs_.range(lo, hi)) {
        const auto pair_chord = static_cast<double>(pair.chord);
        if (pair_chord < lo || pair_chord > hi) continue;
        const double scale = chord / pair_chord;
        const Eigen::Vector3d um_s = dir(m, scale);
        const Eigen::Vector3d un_s = dir(n, scale);
        for (int order = 0; order < 2; ++order) {
          const std::uint16_t a = order == 0 ? pair.a : pair.b;
          const std::uint16_t b = order == 0 ? pair.b : pair.a;
          if (++hypotheses > config_.max_hypotheses) return IdentificationError::kSearchExhausted;
          const Eigen::Matrix3d r_cam_from_cat =
              r_cam_from_cat_two_stars(um_s, un_s, candidates_[a].dir_cat, candidates_[b].dir_cat);
          if (r_cam_from_cat.row(2).dot(prior.boresight_cat.transpose()) < max_boresight_cos) {
            continue;
          }
          work_.clear();
          (void)work_.push_back({by_flux_[m], a, candidates_[a].catalog_id, 0.0});
          (void)work_.push_back({by_flux_[n], b, candidates_[b].catalog_id, 0.0});
          std::size_t hits = 0;
          for (std::size_t k = 0; k < check_count; ++k) {
            if (hits + (check_count - k) < kQuickHits) break;
            const Eigen::Vector3d predicted_cat =
                r_cam_from_cat.transpose() * dir(checks[k], scale);
            const int c = grid_.nearest(predicted_cat, tolerance_rad(check_tol_px[k], scale));
            if (c < 0 || c == a || c == b) continue;
            (void)work_.push_back({by_flux_[checks[k]], static_cast<std::uint16_t>(c),
                                   candidates_[c].catalog_id, 0.0});
            if (++hits == kQuickHits) break;
          }
          if (hits < kQuickHits) continue;

          const AttitudeFit fit = refine(work_, scale, config_.match_tolerance_px);
          if (work_.size() < config_.min_matches) continue;
          if (fit.r_cam_from_cat.row(2).dot(prior.boresight_cat.transpose()) < max_boresight_cos) {
            continue;
          }
          if (finish(fit, hypotheses, IdentificationMode::kPrior, out)) {
            return Status<IdentificationError>::success();
          }
        }
      }
    }
  }
  return IdentificationError::kInsufficientEvidence;
}

Status<IdentificationError> StarIdentifier::track(std::span<const CatalogCandidate> candidates,
                                                  std::span<const Detection> detections,
                                                  const IdentificationCamera& camera,
                                                  const TrackingPrediction& prediction,
                                                  Identification& out) {
  const Eigen::Matrix3d& r = prediction.r_cam_from_cat;
  if (!r.allFinite() || !(r * r.transpose()).isApprox(Eigen::Matrix3d::Identity(), 1e-6) ||
      r.determinant() < 0.0 || !std::isfinite(prediction.focal_scale) ||
      std::abs(prediction.focal_scale - 1.0) > 0.2) {
    return IdentificationError::kBadInput;
  }
  if (const auto status = prepare(candidates, detections, camera); !status) return status;
  grid_.build(r.row(2).transpose(), candidates_);
  match_all(r, prediction.focal_scale, config_.tracking_tolerance_px, work_);
  if (work_.size() < config_.min_matches) return IdentificationError::kTrackingLost;
  const AttitudeFit fit = refine(work_, prediction.focal_scale, config_.match_tolerance_px);
  if (!finish(fit, 1, IdentificationMode::kTracking, out))
    return IdentificationError::kTrackingLost;
  return Status<IdentificationError>::success();
}

Status<IdentificationError> StarIdentifier::track_or_identify(
    std::span<const CatalogCandidate> candidates, std::span<const Detection> detections,
    const IdentificationCamera& camera, const TrackingPrediction& prediction,
    const IdentificationPrior& prior, Identification& out) {
  if (track(candidates, detections, camera, prediction, out)) {
    return Status<IdentificationError>::success();
  }
  return identify(candidates, detections, camera, prior, out);
}

}  // namespace zenith::catalog
