// The catalog's blend rule (catalog/FORMAT.md, "Blend flag"): which stars have a neighbour close
// and bright enough to pull their centroid on this sensor by more than a set shift. Host code for
// the catalog builder; the core only reads the flag.
#pragma once

#include <cstddef>
#include <vector>

namespace zenith::tools {

// The sensor and centroider the rule models: a Gaussian PSF and the Gaussian window of the
// windowed centroid (firmware/image/centroid.h, CentroidConfig::window_sigma_px).
struct BlendRule {
  double pixel_scale_arcsec = 10.9;  // 160 mm lens, CCD pixels of 8.45 um
  double psf_sigma_px = 1.1;         // defocused PSF (FWHM 2.6 px, 28")
  double window_sigma_px = 1.5;
  double max_shift_px = 0.05;  // pulls larger than this flag the star
  // Neighbours farther than this cannot shift a centroid by max_shift_px even from 13 mag
  // brighter (the whole V range of the format): 12 px, 131".
  double search_radius_px = 12.0;
};

// Whether a neighbour `separation_px` away with `flux_ratio` times the star's flux pulls the
// star's windowed centroid by more than rule.max_shift_px.
bool neighbour_pulls_centroid(double separation_px, double flux_ratio, const BlendRule& rule);

// A star for marking blends: ICRS unit vector and V magnitude.
struct BlendCandidate {
  double x = 0.0, y = 0.0, z = 0.0;
  double vmag = 0.0;
};

// For each star, whether any other star of `stars` pulls its centroid (neighbour_pulls_centroid).
std::vector<bool> mark_blends(const std::vector<BlendCandidate>& stars, const BlendRule& rule);

}  // namespace zenith::tools
