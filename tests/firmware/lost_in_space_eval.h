// Lost-in-space evaluation of one simulated frame and a summary over many, shared by the CTest
// (tests/firmware/lost_in_space_frames_test.cpp) and the benchmark
// (tests/bench/bench_lost_in_space.cpp): the frame of lost_in_space_sky.h through the firmware
// centroider and the lost-in-space solver (no prior), judged against the frame's truth.
//
// Verdicts. Refused: the solver returned an error. False: it returned a solution with any
// matched star that is not the rendered star at that detection (within the blend distance), or
// an attitude that maps the sky into the frame further than kFalseMappingPx from where the truth
// puts it anywhere in the frame. Identified: every other solution. The attitude of a correct
// solution maps within a few tenths of a pixel (centroid noise, up to 0.5 px of uncalibrated
// distortion, principal point within 3 px shifts the whole field consistently); a wrong one
// is off by the distance to another star (tens to hundreds of pixels).
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "catalog/lost_in_space/lost_in_space.h"
#include "tests/firmware/lost_in_space_sky.h"

namespace zenith::firmware::lis_test {

inline constexpr double kFalseMappingPx = 3.0;

enum class Verdict { kIdentified, kRefused, kFalse };

struct FrameOutcome {
  Verdict verdict = Verdict::kRefused;
  catalog::LostInSpaceError refusal = catalog::LostInSpaceError::kInsufficientEvidence;
  double galactic_latitude_deg = 0.0;
  std::size_t stars_rendered = 0;
  std::size_t detections = 0;       // given to the solver
  std::size_t real_detections = 0;  // of them, of a rendered star
  std::size_t matches = 0;
  std::size_t wrong_matches = 0;
  double mapping_error_px = 0.0;  // largest over the frame
  double boresight_error_arcsec = 0.0;
  double roll_error_arcsec = 0.0;
  double log10_false_match_probability = 0.0;
  std::size_t patterns_tried = 0;
  std::size_t hypotheses = 0;
  double centroid_ms = 0.0;
  double solve_ms = 0.0;  // the lost-in-space solve alone
};

// Largest distance (px), over a 5 x 5 grid covering the frame, between where the solution and
// the truth attitude put the same sky direction, both through the nominal camera scaled by the
// solution's focal scale (the focal scale is judged by the matches, not here).
inline double mapping_error_px(const Eigen::Matrix3d& r_cam_from_icrs, double focal_scale,
                               const FrameTruth& truth, const catalog::IdentificationCamera& cam) {
  double worst = 0.0;
  const double fx = focal_scale * cam.focal_x_px, fy = focal_scale * cam.focal_y_px;
  for (int i = -2; i <= 2; ++i) {
    for (int j = -2; j <= 2; ++j) {
      const Eigen::Vector2d px(0.25 * i * (cam.width_px - 1), 0.25 * j * (cam.height_px - 1));
      const Eigen::Vector3d dir_icrs =
          truth.r_cam_from_icrs.transpose() * Eigen::Vector3d(px.x() / fx, px.y() / fy, 1.0);
      const Eigen::Vector3d c = r_cam_from_icrs * dir_icrs;
      if (!(c.z() > 0.0)) return 1e9;
      worst =
          std::max(worst, (Eigen::Vector2d(fx * c.x() / c.z(), fy * c.y() / c.z()) - px).norm());
    }
  }
  return worst;
}

// Roll about the boresight between two attitudes, after aligning their boresights.
inline double roll_error_rad(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const Eigen::Matrix3d d = a * b.transpose();  // a = d b: small rotation in `cam`
  return std::abs(std::atan2(d(0, 1) - d(1, 0), d(0, 0) + d(1, 1)));
}

// Deadline of a solve on the host clock.
struct HostDeadline {
  std::chrono::steady_clock::time_point at;
  static bool expired(const void* self) {
    return std::chrono::steady_clock::now() >= static_cast<const HostDeadline*>(self)->at;
  }
};

// The firmware's working memory for one frame at a time: centroider and solver, once.
class FrameEvaluator {
 public:
  FrameEvaluator(const catalog::CatalogView& catalog, const catalog::PatternDatabaseView& database,
                 const catalog::LostInSpaceConfig& config = {})
      : solver_(std::make_unique<catalog::LostInSpaceSolver>(catalog, database, config)) {}

  const catalog::LostInSpaceResult& result() const { return *result_; }
  const std::vector<catalog::Detection>& detections() const { return detections_; }

  // Centroids and solves `frame`; `deadline_ms` <= 0: no deadline.
  FrameOutcome run(const Frame& frame, double deadline_ms) {
    using Clock = std::chrono::steady_clock;
    FrameOutcome o;
    const FrameTruth& t = frame.truth;
    o.galactic_latitude_deg = t.galactic_latitude_deg;
    o.stars_rendered = t.stars.size();
    const auto t0 = Clock::now();
    if (!find_centroids(frame.view, {}, *workspace_, *centroids_).ok()) return o;
    detections_of(*centroids_, detections_, centroid_index_);
    const auto t1 = Clock::now();
    HostDeadline deadline{t1 + std::chrono::microseconds(static_cast<long>(deadline_ms * 1e3))};
    catalog::SolveDeadline solve_deadline;
    if (deadline_ms > 0.0) solve_deadline = {&HostDeadline::expired, &deadline};
    const auto solved = solver_->solve(detections_, camera_, solve_deadline, *result_);
    const auto t2 = Clock::now();
    o.centroid_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
    o.solve_ms = std::chrono::duration<double, std::milli>(t2 - t1).count();
    o.detections = detections_.size();
    o.real_detections = real_detections(t, detections_);
    if (!solved.ok()) {
      o.verdict = Verdict::kRefused;
      o.refusal = solved.error();
      return o;
    }
    const catalog::LostInSpaceResult& r = *result_;
    o.matches = r.matches.size();
    for (const catalog::LostInSpaceMatch& m : r.matches) {
      if (m.detection >= detections_.size() ||
          !match_is_correct(t, detections_[m.detection], m.catalog_id)) {
        ++o.wrong_matches;
      }
    }
    o.mapping_error_px = mapping_error_px(r.r_cam_from_icrs, r.focal_scale, t, camera_);
    o.boresight_error_arcsec = boresight_error_rad(r.r_cam_from_icrs, t.r_cam_from_icrs) / kArcsec;
    o.roll_error_arcsec = roll_error_rad(r.r_cam_from_icrs, t.r_cam_from_icrs) / kArcsec;
    o.log10_false_match_probability = r.log10_false_match_probability;
    o.patterns_tried = r.patterns_tried;
    o.hypotheses = r.hypotheses_tested;
    o.verdict = o.wrong_matches > 0 || o.mapping_error_px > kFalseMappingPx ? Verdict::kFalse
                                                                            : Verdict::kIdentified;
    return o;
  }

 private:
  const catalog::IdentificationCamera camera_ = nominal_camera();
  std::unique_ptr<catalog::LostInSpaceSolver> solver_;
  std::unique_ptr<catalog::LostInSpaceResult> result_ =
      std::make_unique<catalog::LostInSpaceResult>();
  std::unique_ptr<CentroidWorkspace> workspace_ = std::make_unique<CentroidWorkspace>();
  std::unique_ptr<CentroidResult> centroids_ = std::make_unique<CentroidResult>();
  std::vector<catalog::Detection> detections_;
  std::vector<std::size_t> centroid_index_;
};

inline double percentile(std::vector<double> values, double fraction) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  // Nearest rank: the smallest value with at least `fraction` of the values at or below it.
  const auto rank =
      static_cast<std::size_t>(std::ceil(fraction * static_cast<double>(values.size())));
  return values[std::clamp<std::size_t>(rank, 1, values.size()) - 1];
}

struct Summary {
  std::size_t frames = 0, identified = 0, refused = 0, false_ids = 0;
  double median_solve_ms = 0.0, p99_solve_ms = 0.0, max_solve_ms = 0.0;
  double median_centroid_ms = 0.0;
  double worst_mapping_px = 0.0;            // over identified frames
  double p99_boresight_error_arcsec = 0.0;  // over identified frames
  double p99_roll_error_arcsec = 0.0;
  double median_matches = 0.0;
  double identified_fraction() const {
    return frames == 0 ? 0.0 : static_cast<double>(identified) / static_cast<double>(frames);
  }
};

inline Summary summarise(const std::vector<FrameOutcome>& outcomes) {
  Summary s;
  std::vector<double> solve, centroid, boresight, roll, matches;
  for (const FrameOutcome& o : outcomes) {
    ++s.frames;
    solve.push_back(o.solve_ms);
    centroid.push_back(o.centroid_ms);
    switch (o.verdict) {
      case Verdict::kIdentified:
        ++s.identified;
        s.worst_mapping_px = std::max(s.worst_mapping_px, o.mapping_error_px);
        boresight.push_back(o.boresight_error_arcsec);
        roll.push_back(o.roll_error_arcsec);
        matches.push_back(static_cast<double>(o.matches));
        break;
      case Verdict::kRefused:
        ++s.refused;
        break;
      case Verdict::kFalse:
        ++s.false_ids;
        break;
    }
  }
  s.median_solve_ms = percentile(solve, 0.5);
  s.p99_solve_ms = percentile(solve, 0.99);
  s.max_solve_ms = percentile(solve, 1.0);
  s.median_centroid_ms = percentile(centroid, 0.5);
  s.p99_boresight_error_arcsec = percentile(boresight, 0.99);
  s.p99_roll_error_arcsec = percentile(roll, 0.99);
  s.median_matches = percentile(matches, 0.5);
  return s;
}

inline std::string describe(const char* label, const Summary& s) {
  char text[512];
  std::snprintf(text, sizeof text,
                "%s: %zu frames, identified %zu (%.1f%%), refused %zu, false %zu; solve median "
                "%.1f ms, p99 %.1f ms, max %.1f ms (centroids median %.1f ms); identified: "
                "median %.0f matches, p99 boresight error %.1f\", p99 roll error %.1f\", worst "
                "mapping %.2f px",
                label, s.frames, s.identified, 100.0 * s.identified_fraction(), s.refused,
                s.false_ids, s.median_solve_ms, s.p99_solve_ms, s.max_solve_ms,
                s.median_centroid_ms, s.median_matches, s.p99_boresight_error_arcsec,
                s.p99_roll_error_arcsec, s.worst_mapping_px);
  return text;
}

// One line about a frame that was not identified, for the logs.
inline std::string describe_failure(std::uint64_t index, const FrameOutcome& o) {
  char text[320];
  std::snprintf(
      text, sizeof text,
      "frame %llu %s: b %+.1f deg, %zu stars rendered, %zu detections (%zu real), "
      "%zu matches (%zu wrong), mapping error %.1f px, %.1f ms%s%s",
      static_cast<unsigned long long>(index), o.verdict == Verdict::kFalse ? "FALSE" : "refused",
      o.galactic_latitude_deg, o.stars_rendered, o.detections, o.real_detections, o.matches,
      o.wrong_matches, o.mapping_error_px, o.solve_ms, o.verdict == Verdict::kRefused ? ": " : "",
      o.verdict == Verdict::kRefused ? std::string(catalog::to_string(o.refusal)).c_str() : "");
  return text;
}

}  // namespace zenith::firmware::lis_test
