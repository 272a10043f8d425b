// The zenith-observation calibration: stars of one or more frames (measured centred centroids
// and observed directions in `ned`, each frame with its own base attitude) -> one joint
// least-squares solution of the 6- or 14-parameter model, with iterative outlier rejection, a
// quality report and a validity verdict. All memory is in the caller's workspace and solution
// objects (make them static or members: they hold a few hundred kB); no heap is used.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

#include "calib/calib_error.h"
#include "calib/fixed_vector.h"
#include "calib/least_squares.h"
#include "calib/model.h"
#include "calib/optics.h"
#include "calib/result.h"

namespace zenith::calib {

// Stars of all frames together that one solution takes (multi-frame: e.g. 40 frames of 50).
inline constexpr std::size_t kMaxCalibrationStars = kMaxLeastSquaresRows;
inline constexpr std::size_t kMaxCalibrationFrames = 256;

// Fewest stars each model accepts (after rejection): twice the unknowns per axis (3 and 7),
// so that the residual scale that drives rejection and the covariance has as many degrees of
// freedom as there are unknowns, and the corner dilution of random well-spread sets stays
// small (see calib/README.md). The seed asks for 14 for the 14-parameter model.
inline constexpr std::size_t kMinStarsSixParameter = 6;
inline constexpr std::size_t kMinStarsFourteenParameter = 14;
std::size_t min_stars(CalibrationModel model);

// One identified star in one frame.
struct StarObservation {
  std::uint32_t frame_index = 0;                            // into the frames span
  std::uint32_t star_id = 0;                                // catalog id, for the report
  Eigen::Vector2d measured_px = Eigen::Vector2d::Zero();    // centred centroid (frames.md)
  Eigen::Vector3d dir_ned = Eigen::Vector3d::UnitZ() * -1;  // observed direction (any norm)
  double weight = 1.0;                                      // relative inverse variance, > 0
};

// One frame: the base attitude at its mid-exposure and, optionally, ned -> apparent
// equatorial of date (for residuals as dRA, dDec exactly).
struct FrameObservation {
  Eigen::Matrix3d r_base_from_ned = Eigen::Matrix3d::Identity();
  std::optional<Eigen::Matrix3d> r_eq_from_ned;
};

// Limits of the validity verdict.
struct ValidityLimits {
  double max_rms_px = 0.3;             // radial residual RMS of the kept stars
  double max_theta_deg = 10.0;         // |theta1|, |theta2| of eq. 9
  double max_scale_error = 0.05;       // |m - 1|, |n - 1|
  double max_corner_sigma_px = 0.3;    // predicted 1-sigma mapping error at a frame corner
  double max_rejected_fraction = 0.2;  // rejected / all stars
  // Fewest kept stars for a trustworthy solution (the solver's hard minimum is lower).
  std::size_t min_stars_six_parameter = 10;
  std::size_t min_stars_fourteen_parameter = 20;
};

struct SolveOptions {
  CalibrationModel model = CalibrationModel::kFourteenParameter;
  Optics optics;  // nominal optics of the reference coordinates
  // Reject a standardised residual beyond k * 1.4826 MAD on x or y. 4, not 3: the MAD of 20
  // residuals scatters by about 26 %, and 3 rejected about 2.5 % of good stars in 20-star
  // fits, which made the predicted sigma 1.5 times too optimistic (calib/README.md).
  double rejection_sigma = 4.0;
  double rejection_floor_px = 0.01;  // the MAD sigma is never taken below this
  int max_rejection_passes = 5;      // 0: no rejection
  // Refuse (kIllConditioned) when the predicted mapping error at a frame corner exceeds this
  // many times the centroid noise (corner dilution). Measured on random uniform star sets
  // (calib/README.md): 6-parameter, 14 stars p99 1.5; 14-parameter, 14 stars median 5.9, p99
  // 25, 20 stars median 3.6, p99 12. Stars in a 60 px corner patch give 12.5 and 4e4.
  double max_corner_dilution_six_parameter = 5.0;
  double max_corner_dilution_fourteen_parameter = 30.0;
  double max_condition_number = 1e8;  // of the equilibrated design matrix
  ValidityLimits limits;
};

// Reasons a solution is not valid (bit flags of QualityReport::invalid_reasons).
enum class InvalidReason : std::uint32_t {
  kTooFewStars = 1u << 0,       // fewer kept stars than the limit for the model
  kRmsTooHigh = 1u << 1,        // residual RMS above the limit
  kRotationTooLarge = 1u << 2,  // |theta| above the limit
  kScaleOff = 1u << 3,          // |m - 1| or |n - 1| above the limit
  kCornerUncertain = 1u << 4,   // predicted corner uncertainty above the limit
  kTooManyRejected = 1u << 5,   // rejected fraction above the limit
};
std::string_view to_string(InvalidReason reason);

// Residual of one star: calibrated minus reference (the seed's Tables 1-2 convention:
// d_alpha = alpha^B - alpha as a plain RA difference, d_delta = delta - delta^B).
struct StarResidual {
  std::uint32_t frame_index = 0;
  std::uint32_t star_id = 0;
  bool rejected = false;
  Eigen::Vector2d measured_px = Eigen::Vector2d::Zero();
  Eigen::Vector2d reference_px = Eigen::Vector2d::Zero();  // (x', y') of the observed direction
  Eigen::Vector2d residual_px = Eigen::Vector2d::Zero();   // model(measured) - reference
  // With r_eq_from_ned: apparent RA/Dec of the calibrated (B) and observed directions. Without
  // it: alpha, delta are azimuth-like east and north angles of ned about the base normal, and
  // d_alpha is then the east offset on the sky.
  double alpha_b_deg = 0.0, alpha_deg = 0.0, delta_b_deg = 0.0, delta_deg = 0.0;
  double d_alpha_arcsec = 0.0;
  double d_delta_arcsec = 0.0;
};

struct ErrorStatistics {
  double rms = 0.0;
  double max_abs = 0.0;
  double mean_abs = 0.0;
};

// Parameter order of the covariance: a, b, c, k14, k15, k16, k17, d, e, f, k24, k25, k26, k27
// (the x axis, then the y axis; the two axes are fitted independently, so their cross
// covariance is zero). Entries of the 6-parameter model's unused terms are zero.
inline constexpr int kCovarianceSize = 14;
using ParameterCovariance = Eigen::Matrix<double, kCovarianceSize, kCovarianceSize>;
inline constexpr std::array<std::string_view, kCovarianceSize> kParameterNames = {
    "a", "b", "c", "k14", "k15", "k16", "k17", "d", "e", "f", "k24", "k25", "k26", "k27"};

struct QualityReport {
  std::size_t stars_total = 0;
  std::size_t stars_used = 0;
  std::size_t stars_rejected = 0;
  std::size_t frames = 0;
  int rejection_passes = 0;                        // passes that rejected at least one star
  bool equatorial = false;                         // every frame had r_eq_from_ned
  ErrorStatistics x_px, y_px;                      // kept stars
  double rms_px = 0.0;                             // radial RMS of the kept stars
  ErrorStatistics d_alpha_arcsec, d_delta_arcsec;  // kept stars
  double sigma_x_px = 0.0, sigma_y_px = 0.0;       // unit-weight noise estimate, sqrt(RSS / dof)
  double condition_number = 0.0;                   // worse of the two axes
  double corner_dilution = 0.0;                    // corner sigma / noise sigma, worst corner
  ParameterCovariance covariance = ParameterCovariance::Zero();  // seed units
  std::array<Eigen::Vector2d, 4> corner_sigma_px{};  // 1-sigma of (x', y') at the 4 corners
  double max_corner_sigma_px = 0.0;                  // worst corner, radial
  std::uint32_t invalid_reasons = 0;                 // InvalidReason bits

  bool valid() const { return invalid_reasons == 0; }
  bool has(InvalidReason reason) const {
    return (invalid_reasons & static_cast<std::uint32_t>(reason)) != 0;
  }
};

struct CalibrationSolution {
  ModelParams params;
  AxisDecomposition axes;
  QualityReport quality;
  FixedVector<StarResidual, kMaxCalibrationStars> residuals;  // every input star, in order

  // Predicted 1-sigma error of the mapping (x', y') at the centred point `measured_px`.
  Eigen::Vector2d predicted_sigma_px(const Eigen::Vector2d& measured_px) const;

  // Covariance factors in the solver's scaled coordinates u = x / scale_px, v = y / scale_px:
  // the parameter covariance of an axis is sigma^2 R^-1 R^-T (used by predicted_sigma_px).
  double scale_px = 1.0;
  AxisMatrix r_inverse_x, r_inverse_y;
};

// Scratch memory of the solver (302 kB on 64-bit); reuse one object for every solve.
struct CalibrationWorkspace {
  SystemStorage system;
  std::array<Eigen::Vector2d, kMaxCalibrationStars> reference_px;
  std::array<std::uint32_t, kMaxCalibrationStars> order;
  std::array<double, 2 * kMaxCalibrationStars> scratch_x;
  std::array<double, 2 * kMaxCalibrationStars> scratch_y;
  std::array<bool, kMaxCalibrationStars> active;
  std::array<Eigen::Matrix3d, kMaxCalibrationFrames> r_report_from_ned;
  std::array<Eigen::Matrix3d, kMaxCalibrationFrames> r_report_from_base;
};

// Solves the calibration of `stars` observed in `frames`. On success fills `solution` (its
// verdict may still be "not valid", with reasons). Errors: kTooFewStars, kTooManyStars,
// kNonFiniteInput, kInvalidInput, kDuplicateStar, kBelowHorizon, kRankDeficient,
// kIllConditioned.
Status<CalibError> solve_calibration(std::span<const StarObservation> stars,
                                     std::span<const FrameObservation> frames,
                                     const SolveOptions& options, CalibrationWorkspace& workspace,
                                     CalibrationSolution& solution);

}  // namespace zenith::calib
