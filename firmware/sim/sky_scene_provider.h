// SkySceneProvider: the catalog side of the `sim:` camera — for each simulated frame it images
// the catalog through the truth camera (image_sky) and hands hal/camera/sim the star scene
// (positions, drift, electrons from V magnitudes). Buffers live in the object; no heap.
#pragma once

#include <array>
#include <cstdint>

#include "catalog/astrometry.h"
#include "catalog/catalog.h"
#include "catalog/identification/identification_types.h"
#include "firmware/sim/sky_scene.h"
#include "hal/camera/sim/sim_camera.h"

namespace zenith::firmware {

// Electrons per second from a V = 0 star through the lens (aperture, throughput and quantum
// efficiency folded together); about 1.5e3 e-/s at V = 10, an SNR near 20 in one second.
inline constexpr double kDefaultZeroPointEPerS = 1.5e7;

inline constexpr std::size_t kMaxSkyStars = hal::sim::kMaxSceneStars;

class SkySceneProvider final : public hal::sim::SceneProvider {
 public:
  // `catalog` must outlive the provider. `spec.conditions.utc` is replaced per frame.
  SkySceneProvider(const catalog::CatalogView& catalog, const SkyFrameSpec& spec,
                   double zero_point_e_per_s = kDefaultZeroPointEPerS)
      : catalog_(catalog), spec_(spec), zero_point_e_per_s_(zero_point_e_per_s) {}

  // The base attitude of later frames (a carrier that moves).
  void set_base_attitude(const Eigen::Matrix3d& r_base_from_ned) {
    spec_.r_base_from_ned = r_base_from_ned;
  }

  hal::HalError fill_scene(std::uint64_t frame_index, std::int64_t utc_mid_unix_ns,
                           double exposure_s, hal::sim::Scene& scene) override;

  // The stars of the last filled frame, the truth a test or the simulator's JSON reports.
  std::span<const SkyStarImage> last_stars() const { return {stars_.data(), star_count_}; }
  SimError last_error() const { return error_; }

 private:
  const catalog::CatalogView& catalog_;
  SkyFrameSpec spec_;
  double zero_point_e_per_s_;
  std::array<catalog::CatalogStar, catalog::kMaxCandidates> cone_{};
  std::array<SkyStarImage, kMaxSkyStars> stars_{};
  std::size_t star_count_ = 0;
  SimError error_{};
};

}  // namespace zenith::firmware
