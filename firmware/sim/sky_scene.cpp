#include "firmware/sim/sky_scene.h"

#include <algorithm>
#include <cmath>

namespace zenith::firmware {
namespace {

// The sky's drift is taken from the positions one second apart.
constexpr double kVelocityStepS = 1.0;
constexpr double kSecondsPerDay = 86400.0;

Eigen::Vector3d unit_from_radec(const catalog::RaDec& p) {
  return {std::cos(p.dec_rad) * std::cos(p.ra_rad), std::cos(p.dec_rad) * std::sin(p.ra_rad),
          std::sin(p.dec_rad)};
}

}  // namespace

Result<std::size_t, SimError> image_sky(const catalog::CatalogView& catalog,
                                        const SkyFrameSpec& spec,
                                        std::span<catalog::CatalogStar> cone_scratch,
                                        std::span<SkyStarImage> out) {
  if (!spec.camera.valid()) return SimError::kBadCamera;
  catalog::ObservedPlaceContext now, later;
  catalog::ObservingConditions later_conditions = spec.conditions;
  later_conditions.utc.jd2 += kVelocityStepS / kSecondsPerDay;
  if (!now.init(spec.conditions).ok() || !later.init(later_conditions).ok()) {
    return SimError::kAstrometry;
  }

  const Eigen::Matrix3d r_cam_from_ned = spec.camera.r_cam_from_base * spec.r_base_from_ned;
  const Eigen::Vector3d boresight_ned = r_cam_from_ned.transpose() * Eigen::Vector3d::UnitZ();
  const auto boresight = now.icrs_from_ned(boresight_ned);
  if (!boresight.ok()) return SimError::kAstrometry;
  const double half_diagonal_px =
      0.5 * std::hypot(spec.camera.width_px, spec.camera.height_px) + spec.margin_px;
  const double focal_px = std::min(spec.camera.focal_length_x_px, spec.camera.focal_length_y_px);
  // Distortion and the principal point move stars by pixels, not degrees: a 5% margin covers
  // them at any plausible truth camera.
  const double radius_rad = 1.05 * std::atan(half_diagonal_px / focal_px);
  const auto cone = catalog.cone_search(unit_from_radec(*boresight), radius_rad, cone_scratch);
  if (!cone.ok()) return SimError::kCatalogQuery;
  if (cone->truncated()) return SimError::kBufferTooSmall;

  const double half_w = 0.5 * (spec.camera.width_px - 1) + spec.margin_px;
  const double half_h = 0.5 * (spec.camera.height_px - 1) + spec.margin_px;
  std::size_t count = 0;
  for (std::size_t i = 0; i < cone->count; ++i) {
    const catalog::CatalogStar& star = cone_scratch[i];
    if (star.vmag > spec.mag_limit) continue;
    const auto place = now.observed(star);
    const auto place_later = later.observed(star);
    if (!place.ok() || !place_later.ok()) continue;
    const auto at = spec.camera.centred_from_base(spec.r_base_from_ned * place->dir_ned);
    const auto at_later =
        spec.camera.centred_from_base(spec.r_base_from_ned * place_later->dir_ned);
    if (!at.ok() || !at_later.ok()) continue;
    if (std::abs(at->x()) > half_w || std::abs(at->y()) > half_h) continue;
    if (count == out.size()) return SimError::kBufferTooSmall;
    SkyStarImage& image = out[count++];
    image.catalog_id = star.id;
    image.vmag = star.vmag;
    image.centred_px = *at;
    image.pixel_px =
        *at + Eigen::Vector2d(0.5 * (spec.camera.width_px - 1), 0.5 * (spec.camera.height_px - 1));
    image.velocity_px_per_s = (*at_later - *at) / kVelocityStepS;
    image.dir_ned = place->dir_ned;
  }
  return count;
}

}  // namespace zenith::firmware
