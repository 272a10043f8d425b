#include "firmware/sim/sky_scene_provider.h"

#include <cmath>

namespace zenith::firmware {

hal::HalError SkySceneProvider::fill_scene(std::uint64_t, std::int64_t utc_mid_unix_ns,
                                           double exposure_s, hal::sim::Scene& scene) {
  spec_.conditions.utc = catalog::utc_from_unix_ns(utc_mid_unix_ns);
  star_count_ = 0;
  const auto imaged = image_sky(catalog_, spec_, cone_, stars_);
  if (!imaged.ok()) {
    error_ = imaged.error();
    return hal::HalError::kInvalidArgument;
  }
  star_count_ = *imaged;
  for (std::size_t i = 0; i < star_count_; ++i) {
    const SkyStarImage& s = stars_[i];
    hal::sim::SceneStar star;
    star.col_px = s.pixel_px.x();
    star.row_px = s.pixel_px.y();
    star.col_rate_px_per_s = s.velocity_px_per_s.x();
    star.row_rate_px_per_s = s.velocity_px_per_s.y();
    star.flux_e = zero_point_e_per_s_ * std::pow(10.0, -0.4 * s.vmag) * exposure_s;
    if (!scene.add(star)) return hal::HalError::kInvalidArgument;
  }
  return hal::HalError::kNone;
}

}  // namespace zenith::firmware
