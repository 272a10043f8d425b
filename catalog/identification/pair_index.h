// PairIndex: the sorted-distance index of the pattern stars' pairs of one cone, rebuilt per
// solve in fixed memory. Pairs are bucketed by chord length into equal-width bins (the
// k-vector idea: the bin of a length is computed, not searched), so all pairs with a chord in
// [lo, hi] are one contiguous run.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "catalog/identification/identification_types.h"

namespace zenith::catalog {

struct PatternPair {
  std::uint16_t a = 0;  // candidate indices
  std::uint16_t b = 0;
  float chord = 0.0f;  // |dir_a - dir_b| = 2 sin(separation / 2)
};

class PairIndex {
 public:
  static constexpr std::size_t kBins = 4096;

  // Indexes all pairs of `stars` (indices into `candidates`, brightest first) whose chord is
  // at most `max_chord`. Stars are added in order with all their pairs to brighter stars; when
  // the next star could overflow kMaxPatternPairs (one pair per brighter star), it and the
  // fainter ones are left out. Returns the number of stars indexed.
  std::size_t build(std::span<const CatalogCandidate> candidates,
                    std::span<const std::uint16_t> stars, double max_chord);

  // The run of pairs whose bins cover [lo, hi]; pairs at its ends may lie slightly outside
  // [lo, hi], so callers check `chord`.
  std::span<const PatternPair> range(double lo, double hi) const;

  std::size_t size() const { return size_; }

 private:
  std::size_t bin_of(double chord) const;

  double max_chord_ = 0.0;
  double inv_bin_ = 0.0;
  std::size_t size_ = 0;
  std::array<std::uint32_t, kBins + 1> bin_start_{};
  // The pattern stars' directions, contiguous, for the all-pairs pass.
  std::array<float, kMaxPatternStars> x_{}, y_{}, z_{};
  std::array<PatternPair, kMaxPatternPairs> unsorted_{};
  std::array<PatternPair, kMaxPatternPairs> pairs_{};
};

}  // namespace zenith::catalog
