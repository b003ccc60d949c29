#pragma once
// Private helpers shared by the tests on samples across runs.
#include <span>

#include "cmkf/verification/statistics.hpp"

namespace cmkf::verification::detail {

/// Arithmetic mean. @pre non-empty (checked by the callers).
double sample_mean(std::span<const double> values);
/// Unbiased variance about `mean`, two-pass (no cancellation). @pre size >= 2.
double sample_variance(std::span<const double> values, double mean);

/// Two-sided one-sample t-test of mean(samples) == expected, df = N - 1; the region is for the
/// sample mean. @pre arguments validated by the caller (N >= 2, finite, alpha in (0, 1)).
TestResult one_sample_t_test(std::span<const double> samples, double expected, double alpha);

}  // namespace cmkf::verification::detail
