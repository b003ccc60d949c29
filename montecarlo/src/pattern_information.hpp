#pragma once
// The standard error of "ml" on a recording with partial or missing epochs (docs/math.md,
// "Partial measurements"): the Fisher information of the record's own measurement pattern at
// the estimate. "ml" frozen at theta_hat (MlEstimatorOptions::adapt = false) over the same
// epochs accumulates exactly sum_j J_j(theta_hat), the expected information of those
// measurements given which components each epoch had; its sd of log theta times theta_hat is
// the sd. The Cramer-Rao bound of complete data would be too narrow for such a record, and the
// information the adaptive run accumulated at its running estimates is biased by its start.
#include <cstdint>
#include <optional>
#include <set>
#include <vector>

#include "cmkf/lti_model.hpp"
#include "cmkf/montecarlo/model_recording.hpp"
#include "cmkf/multirate_filter.hpp"

namespace cmkf::mc::detail {

/// One stretch of the record: a filter frozen at `theta`, started from the prior (x0, P0) at
/// epoch `first` (whose row is complete) and updated through epoch `last`.
struct PatternStretch {
  VectorX theta;
  VectorX x0;
  MatrixX P0;
  std::int64_t first = 0, last = 0;
};

/// The sd of each stretch's estimate (none where theta is not positive and finite), from one
/// more pass over the recording. `skipped`: the epochs the gate edited (skipped, as they were).
std::vector<std::optional<VectorX>> pattern_sd(const ModelRecording& rec, const DynamicModel& model,
                                               int measure_every,
                                               const MultirateFilterOptions& options,
                                               const std::vector<PatternStretch>& stretches,
                                               const std::set<std::int64_t>& skipped);

}  // namespace cmkf::mc::detail
