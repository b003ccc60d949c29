// Family-wise error control by Holm's step-down procedure (Holm 1979). Many steps, lags and
// components are tested at once and nearby steps are strongly correlated (docs/math.md, "Holm's
// family and the designed false-alarm rate"), so the procedure must be valid under arbitrary
// dependence, which Holm's is.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numeric>
#include <string>
#include <string_view>
#include <vector>

#include "cmkf/verification/statistics.hpp"
#include "validate.hpp"

namespace cmkf::verification {
namespace {

void check_p_values(std::string_view fn, std::span<const double> p_values, double alpha_family) {
  if (p_values.empty()) {
    detail::fail(fn, "p_values must not be empty");
  }
  for (std::size_t i = 0; i < p_values.size(); ++i) {
    if (!(p_values[i] >= 0.0 && p_values[i] <= 1.0)) {
      detail::fail(fn, "p_values[{}] must be in [0, 1], got {}", i, p_values[i]);
    }
  }
  detail::require_probability(fn, "alpha_family", alpha_family);
}

// Holm-adjusted p-values in the original order: with p_(0) <= ... <= p_(m-1),
// adj_(r) = max_{s <= r} min(1, (m - s) p_(s)). Hypothesis i is rejected iff adj_i <= alpha,
// which is the step-down rule "reject while p_(r) <= alpha / (m - r)", written so that one
// comparison decides both the rejection and the reported adjusted p-value.
std::vector<double> holm_adjusted(std::span<const double> p_values) {
  const std::size_t m = p_values.size();
  std::vector<std::size_t> order(m);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return p_values[a] < p_values[b]; });
  std::vector<double> adjusted(m);
  double running_max = 0.0;
  for (std::size_t r = 0; r < m; ++r) {
    const double scaled = std::min(1.0, static_cast<double>(m - r) * p_values[order[r]]);
    running_max = std::max(running_max, scaled);
    adjusted[order[r]] = running_max;
  }
  return adjusted;
}

FamilyResult family_from(std::span<const double> p_values, double alpha_family) {
  FamilyResult f;
  f.adjusted_p = holm_adjusted(p_values);
  f.tests = p_values.size();
  f.rejected.resize(f.tests);
  for (std::size_t i = 0; i < f.tests; ++i) {
    f.rejected[i] = f.adjusted_p[i] <= alpha_family;
    f.rejections += f.rejected[i] ? 1U : 0U;
  }
  const double m = static_cast<double>(f.tests);
  f.alpha_family = alpha_family;
  f.fwer_bound = alpha_family;
  f.unadjusted_fwer_union_bound = std::min(1.0, m * alpha_family);
  f.unadjusted_fwer_independent = -std::expm1(m * std::log1p(-alpha_family));
  f.passed = f.rejections == 0;
  return f;
}

// Holm's family with its message: the rejected members, each as `label(i)` with its p-value,
// and the designed family-wise bound next to the unadjusted one.
template <typename Label>
FamilyResult holm_with_message(std::span<const double> p_values, double alpha_family,
                               std::string_view members, Label label) {
  check_p_values("holm_family", p_values, alpha_family);
  FamilyResult f = family_from(p_values, alpha_family);
  std::string rejected;
  for (std::size_t i = 0; i < f.tests; ++i) {
    if (f.rejected[i]) {
      rejected +=
          fmt::format("{}{} (p {:.3g})", rejected.empty() ? "" : ", ", label(i), p_values[i]);
    }
  }
  f.message = fmt::format(
      "Holm at family-wise alpha {:g}: {} of {} {} rejected{}{}; designed family-wise "
      "false-alarm bound {:g} (unadjusted tests at the same level: up to {:.3g})",
      alpha_family, f.rejections, f.tests, members, rejected.empty() ? "" : ": ", rejected,
      f.fwer_bound, f.unadjusted_fwer_union_bound);
  return f;
}

}  // namespace

std::vector<bool> holm_reject(std::span<const double> p_values, double alpha_family) {
  check_p_values("holm_reject", p_values, alpha_family);
  return family_from(p_values, alpha_family).rejected;
}

FamilyResult holm_family(std::span<const double> p_values, double alpha_family) {
  return holm_with_message(p_values, alpha_family, "hypotheses",
                           [](std::size_t i) { return fmt::format("{}", i); });
}

FamilyResult holm_family(std::span<const TestResult> tests, double alpha_family) {
  std::vector<double> p_values(tests.size());
  for (std::size_t i = 0; i < tests.size(); ++i) {
    p_values[i] = tests[i].p_value;
  }
  return holm_with_message(p_values, alpha_family, "tests",
                           [&](std::size_t i) { return fmt::format("'{}'", tests[i].name); });
}

}  // namespace cmkf::verification
