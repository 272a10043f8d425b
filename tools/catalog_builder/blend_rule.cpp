#include "tools/catalog_builder/blend_rule.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>

namespace zenith::tools {

// The windowed centroid of a star (flux 1 at 0) and a neighbour (flux f at d) along the line
// through both settles where the window-weighted offsets cancel: a Gaussian star of sigma s
// seen through a Gaussian window of sigma w centred at x weighs exp(-(d - x)^2 / 2S^2) with
// S^2 = s^2 + w^2, and its weighted offset is proportional to (d - x). So the centroid is at the
// smallest root x > 0 of h(x) = x e(x) - f (d - x) e(d - x), e(u) = exp(-u^2 / 2S^2); h(0) < 0,
// and the shift exceeds t exactly when h is still negative at t (h rises monotonically over
// [0, t] for t << S).
bool neighbour_pulls_centroid(double separation_px, double flux_ratio, const BlendRule& rule) {
  const double t = rule.max_shift_px;
  const double d = separation_px;
  if (d <= t) return false;  // a neighbour this close cannot move the centroid by more than d
  const double two_s2 =
      2.0 * (rule.psf_sigma_px * rule.psf_sigma_px + rule.window_sigma_px * rule.window_sigma_px);
  const double own = t * std::exp(-t * t / two_s2);
  const double pull = flux_ratio * (d - t) * std::exp(-(d - t) * (d - t) / two_s2);
  return pull > own;
}

std::vector<bool> mark_blends(const std::vector<BlendCandidate>& stars, const BlendRule& rule) {
  std::vector<bool> blend(stars.size(), false);
  const double rad_per_px = rule.pixel_scale_arcsec / 3600.0 * std::numbers::pi / 180.0;
  const double radius_rad = rule.search_radius_px * rad_per_px;
  const double min_cos = std::cos(radius_rad);
  // Sorted by z (sine of Dec): a neighbour within radius_rad has |dz| < radius_rad.
  std::vector<std::size_t> order(stars.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return stars[a].z < stars[b].z; });
  for (std::size_t oi = 0; oi < order.size(); ++oi) {
    const BlendCandidate& a = stars[order[oi]];
    for (std::size_t oj = oi + 1; oj < order.size(); ++oj) {
      const BlendCandidate& b = stars[order[oj]];
      if (b.z - a.z > radius_rad) break;
      const double c = a.x * b.x + a.y * b.y + a.z * b.z;
      if (c < min_cos) continue;
      // The chord is accurate where acos(c) is not, at arcsecond separations.
      const double chord = std::sqrt((a.x - b.x) * (a.x - b.x) + (a.y - b.y) * (a.y - b.y) +
                                     (a.z - b.z) * (a.z - b.z));
      const double separation_px = 2.0 * std::asin(0.5 * chord) / rad_per_px;
      const double b_over_a = std::pow(10.0, -0.4 * (b.vmag - a.vmag));
      if (neighbour_pulls_centroid(separation_px, b_over_a, rule)) blend[order[oi]] = true;
      if (neighbour_pulls_centroid(separation_px, 1.0 / b_over_a, rule)) blend[order[oj]] = true;
    }
  }
  return blend;
}

}  // namespace zenith::tools
