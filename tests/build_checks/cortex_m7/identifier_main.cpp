// The second Cortex-M7 image: star identification (prior search and tracking) linked without a
// heap, its 1.3 MB of state in external SDRAM (stm32h7.ld), the candidates from a cone search of
// the in-flash catalog. Only the link is the check (no target to run it on here): with no
// detections both calls must refuse, which zenith_m7_exit_code reports as 0.
#include <array>
#include <cmath>
#include <cstddef>
#include <span>

#include "catalog/catalog.h"
#include "catalog/identification/star_identifier.h"

extern "C" const std::byte zenith_m7_catalog_image[];
extern "C" const std::byte zenith_m7_catalog_image_end[];

namespace {

using namespace zenith::catalog;

__attribute__((section(".sdram"))) StarIdentifier g_identifier;
__attribute__((section(".sdram"))) Identification g_identification;
std::array<CatalogStar, 64> g_cone_stars;
std::array<CatalogCandidate, 64> g_candidates;

}  // namespace

int main() {
  const auto view = CatalogView::open(std::span<const std::byte>(
      zenith_m7_catalog_image,
      static_cast<std::size_t>(zenith_m7_catalog_image_end - zenith_m7_catalog_image)));
  if (!view) return 1;
  const IdentificationCamera camera;
  IdentificationPrior prior;
  prior.boresight_cat = Eigen::Vector3d(0.1, 0.99, -0.02).normalized();
  const double radius_rad =
      StarIdentifier::candidate_cone_radius_rad(camera, prior, g_identifier.config());
  const auto found = view->cone_search(prior.boresight_cat, radius_rad, g_cone_stars);
  if (!found) return 2;
  for (std::size_t i = 0; i < found->count; ++i) {
    g_candidates[i].catalog_id = g_cone_stars[i].id;
    g_candidates[i].dir_cat = dir_icrs(g_cone_stars[i]);
    g_candidates[i].vmag = static_cast<float>(g_cone_stars[i].vmag);
  }
  const std::span<const CatalogCandidate> candidates(g_candidates.data(), found->count);
  const std::span<const Detection> none;
  const auto identified = g_identifier.identify(candidates, none, camera, prior, g_identification);
  if (identified.ok() || identified.error() != IdentificationError::kTooFewDetections) return 3;
  const auto tracked =
      g_identifier.track(candidates, none, camera, TrackingPrediction{}, g_identification);
  if (tracked.ok()) return 4;
  return 0;
}
