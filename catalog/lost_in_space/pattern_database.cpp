#include "catalog/lost_in_space/pattern_database.h"

#include <cassert>

namespace zenith::catalog {

std::string_view to_string(PatternDatabaseError error) {
  switch (error) {
    case PatternDatabaseError::kTooSmall:
      return "pattern database shorter than its header";
    case PatternDatabaseError::kBadMagic:
      return "not a Zenith pattern database (bad magic)";
    case PatternDatabaseError::kBadVersion:
      return "unknown pattern database format version";
    case PatternDatabaseError::kHeaderChecksum:
      return "pattern database header checksum mismatch";
    case PatternDatabaseError::kBadHeader:
      return "pattern database header fields inconsistent";
    case PatternDatabaseError::kSizeMismatch:
      return "pattern database size differs from its header";
    case PatternDatabaseError::kPayloadChecksum:
      return "pattern database payload checksum mismatch";
    case PatternDatabaseError::kBadIndex:
      return "pattern database bucket index inconsistent";
    case PatternDatabaseError::kBadRecord:
      return "pattern database record out of range";
  }
  return "unknown pattern database error";
}

Result<PatternDatabaseView, PatternDatabaseError> PatternDatabaseView::open(
    std::span<const std::byte> image) {
  (void)image;
  return PatternDatabaseError::kTooSmall;
}

PatternStar PatternDatabaseView::star(std::uint32_t index) const {
  assert(index < info_.star_count);
  (void)index;
  return {};
}

std::array<std::uint32_t, 4> PatternDatabaseView::pattern(std::uint32_t index) const {
  assert(index < info_.pattern_count);
  (void)index;
  return {};
}

std::uint8_t PatternDatabaseView::fingerprint(std::uint32_t index) const {
  assert(index < info_.pattern_count);
  (void)index;
  return 0;
}

PatternDatabaseView::PatternRange PatternDatabaseView::bucket(std::uint32_t bucket) const {
  assert(bucket < info_.bucket_count);
  (void)bucket;
  return {};
}

}  // namespace zenith::catalog
