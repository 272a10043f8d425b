#include "catalog/lost_in_space/lost_in_space.h"

namespace zenith::catalog {

std::string_view to_string(LostInSpaceError error) {
  switch (error) {
    case LostInSpaceError::kBadInput:
      return "bad lost-in-space input (optics or configuration)";
    case LostInSpaceError::kDatabaseMismatch:
      return "the pattern database is empty or was built from another catalog";
    case LostInSpaceError::kTooFewDetections:
      return "too few detected stars to identify";
    case LostInSpaceError::kInsufficientEvidence:
      return "no pattern hypothesis verified with enough matched stars";
    case LostInSpaceError::kDeadline:
      return "the deadline passed before a hypothesis verified";
    case LostInSpaceError::kBudgetExhausted:
      return "hypothesis budget exhausted before a hypothesis verified";
  }
  return "unknown lost-in-space error";
}

bool LostInSpaceConfig::valid() const {
  return focal_tolerance >= 0.0 && focal_tolerance < 0.1 && match_tolerance_px > 0.0 &&
         pattern_tolerance_px > 0.0 && pattern_detections >= 4 &&
         pattern_detections <= kMaxLostInSpacePatternDetections && min_matches >= 6 &&
         max_false_match_probability > 0.0 && max_false_match_probability < 1.0 &&
         max_hypotheses > 0;
}

LostInSpaceSolver::LostInSpaceSolver(const CatalogView& catalog,
                                     const PatternDatabaseView& database,
                                     const LostInSpaceConfig& config)
    : catalog_(catalog), database_(database), config_(config) {}

Status<LostInSpaceError> LostInSpaceSolver::solve(std::span<const Detection> detections,
                                                  const IdentificationCamera& camera,
                                                  const SolveDeadline& deadline,
                                                  LostInSpaceResult& out) {
  (void)detections;
  (void)camera;
  (void)deadline;
  (void)out;
  return LostInSpaceError::kDatabaseMismatch;
}

}  // namespace zenith::catalog
