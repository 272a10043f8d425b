#include "catalog/identification/pair_index.h"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace zenith::catalog {

std::size_t PairIndex::bin_of(double chord) const {
  if (chord <= 0.0) return 0;
  return std::min(static_cast<std::size_t>(chord * inv_bin_), kBins - 1);
}

std::size_t PairIndex::build(std::span<const CatalogCandidate> candidates,
                             std::span<const std::uint16_t> stars, double max_chord) {
  assert(max_chord > 0.0);
  max_chord_ = max_chord;
  inv_bin_ = static_cast<double>(kBins) / max_chord;
  const double max_chord2 = max_chord * max_chord;
  std::array<std::uint32_t, kBins + 1> counts{};
  const std::size_t count = std::min(stars.size(), kMaxPatternStars);
  for (std::size_t m = 0; m < count; ++m) {
    const Eigen::Vector3d& d = candidates[stars[m]].dir_cat;
    x_[m] = static_cast<float>(d.x());
    y_[m] = static_cast<float>(d.y());
    z_[m] = static_cast<float>(d.z());
  }
  const auto max_chord2_f = static_cast<float>(max_chord2);
  std::size_t n = 0;
  std::size_t stars_indexed = 0;
  for (std::size_t m = 0; m < count; ++m) {
    // Star m adds at most m pairs; stop before a star that might not fit whole.
    if (n + m > kMaxPatternPairs) break;
    // Branch-free: every pair is written, the count advances only for close pairs (the
    // squared chord is kept here and turned into the chord below).
    for (std::size_t l = 0; l < m; ++l) {
      const float dx = x_[l] - x_[m], dy = y_[l] - y_[m], dz = z_[l] - z_[m];
      const float chord2 = dx * dx + dy * dy + dz * dz;
      unsorted_[n] = {stars[l], stars[m], chord2};
      n += chord2 <= max_chord2_f ? 1 : 0;
    }
    stars_indexed = m + 1;
  }
  for (std::size_t k = 0; k < n; ++k) unsorted_[k].chord = std::sqrt(unsorted_[k].chord);
  for (std::size_t k = 0; k < n; ++k) {
    ++counts[bin_of(static_cast<double>(unsorted_[k].chord)) + 1];
  }
  bin_start_[0] = 0;
  for (std::size_t b = 0; b < kBins; ++b) bin_start_[b + 1] = bin_start_[b] + counts[b + 1];
  std::array<std::uint32_t, kBins> fill{};
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t b = bin_of(static_cast<double>(unsorted_[k].chord));
    pairs_[bin_start_[b] + fill[b]++] = unsorted_[k];
  }
  size_ = n;
  return stars_indexed;
}

std::span<const PatternPair> PairIndex::range(double lo, double hi) const {
  if (size_ == 0 || hi < lo || lo > max_chord_) return {};
  const std::size_t b0 = bin_of(lo);
  const std::size_t b1 = bin_of(hi);
  return {pairs_.data() + bin_start_[b0], pairs_.data() + bin_start_[b1 + 1]};
}

}  // namespace zenith::catalog
