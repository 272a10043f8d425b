// Reference ("topocentric image-plane") coordinates (x', y') of frames.md: the gnomonic
// projection of an observed direction about the base normal, in pixels of the nominal optics,
// and the seed's own zenith form (its eq. 3) for a level base.
#pragma once

#include <Eigen/Core>

#include "calib/calib_error.h"
#include "calib/optics.h"
#include "calib/result.h"

namespace zenith::calib {

// (x', y') in px of the unit or non-unit direction `dir_ned` seen from a base with attitude
// `r_base_from_ned`: x' = F_x s.x_cam0 / s.z_cam0, y' = F_y s.y_cam0 / s.z_cam0 with the
// nominally mounted camera cam0. kBelowHorizon when s.z_cam0 <= 0, kNonFiniteInput on NaN/inf.
Result<Eigen::Vector2d, CalibError> reference_from_ned(const Eigen::Vector3d& dir_ned,
                                                       const Eigen::Matrix3d& r_base_from_ned,
                                                       const Optics& optics);

// The same projection for a direction already in `base`.
Result<Eigen::Vector2d, CalibError> reference_from_base(const Eigen::Vector3d& dir_base,
                                                        const Optics& optics);

// Unit direction in `base` of the reference point (x', y') in px (inverse of the above).
Eigen::Vector3d base_from_reference(const Eigen::Vector2d& reference_px, const Optics& optics);

// Standard coordinates of the seed's eq. 3 about the zenith (alpha0, delta0), radians:
// mu toward increasing right ascension (east), nu toward the north celestial pole.
struct StandardCoordinates {
  double mu = 0.0;
  double nu = 0.0;
};
Result<StandardCoordinates, CalibError> zenith_standard_coordinates(double alpha_rad,
                                                                    double delta_rad,
                                                                    double alpha0_rad,
                                                                    double delta0_rad);

// The seed's (x', y') of a star at (alpha, delta) for a level base with its fiducial to true
// north, zenith (alpha0, delta0) = (local sidereal angle, latitude). In frames.md's axes x_cam0
// is north and y_cam0 west, so x' = F_x nu and y' = -F_y mu (the seed labels its axes along
// mu, nu; the mapping is the same projection). Agrees with reference_from_ned for that base.
Result<Eigen::Vector2d, CalibError> zenith_reference(double alpha_rad, double delta_rad,
                                                     double alpha0_rad, double delta0_rad,
                                                     const Optics& optics);

}  // namespace zenith::calib
