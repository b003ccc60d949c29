// Chi-square consistency tests of NEES/NIS and the window tests that survive time correlation
// (Bar-Shalom, Li, Kirubarajan 2001, sec. 5.4.2; docs/math.md, "Verification statistics").
#include <fmt/format.h>

#include <cmath>
#include <cstddef>
#include <string>
#include <string_view>
#include <utility>

#include "cmkf/verification/statistics.hpp"
#include "distributions.hpp"
#include "sample_moments.hpp"
#include "validate.hpp"

namespace cmkf::verification {
namespace {

struct Region {
  double total_dof;
  double lower;
  double upper;
};

// Region of the average of `count` independent chi2(dof) variables. `count` is a double because
// decimated tests pool runs x steps, which can exceed the range of int.
Region average_region(double count, int dof, double alpha) {
  const double total = count * static_cast<double>(dof);
  return {total, detail::chi2_lower_quantile(total, alpha) / count,
          detail::chi2_upper_quantile(total, alpha) / count};
}

TestResult average_test(std::string name, std::string_view what, double average, double count,
                        int dof, double alpha) {
  const Region region = average_region(count, dof, alpha);
  TestResult r;
  r.name = std::move(name);
  r.statistic = average;
  r.dof = region.total_dof;
  r.lower = region.lower;
  r.upper = region.upper;
  r.p_value = detail::chi2_two_sided_p(region.total_dof, count * average);
  r.passed = average >= region.lower && average <= region.upper;
  r.note = fmt::format(
      "{:g} {}: {:g} x average {:.6g} = {:.6g} ~ chi2({:g}) if consistent; two-sided {:g} region "
      "of the average [{:.6g}, {:.6g}]",
      count, what, count, average, count * average, region.total_dof, 1.0 - alpha, region.lower,
      region.upper);
  return r;
}

void check_average_args(std::string_view fn, std::string_view count_name, double average,
                        long long count, int dof, double alpha) {
  detail::require_positive(fn, count_name, count);
  detail::require_positive(fn, "dof", dof);
  detail::require_probability(fn, "alpha", alpha);
  detail::require_finite(fn, "average", average);
  if (average < 0.0) {
    detail::fail(fn, "average must be >= 0 (an average of chi-square quantities), got {}", average);
  }
}

}  // namespace

ChiSquareRegion chi2_average_region(int runs, int dof, double alpha) {
  constexpr std::string_view fn = "chi2_average_region";
  detail::require_positive(fn, "runs", runs);
  detail::require_positive(fn, "dof", dof);
  detail::require_probability(fn, "alpha", alpha);
  const Region region = average_region(static_cast<double>(runs), dof, alpha);
  return {runs, dof, alpha, region.total_dof, region.lower, region.upper};
}

TestResult mc_average_chi2_test(double average, int runs, int dof, double alpha) {
  check_average_args("mc_average_chi2_test", "runs", average, runs, dof, alpha);
  return average_test("Monte Carlo average chi-square", "runs", average, static_cast<double>(runs),
                      dof, alpha);
}

TestResult time_average_chi2_test(double average, int steps, int dof, double alpha) {
  check_average_args("time_average_chi2_test", "steps", average, steps, dof, alpha);
  return average_test("time-average chi-square", "steps", average, static_cast<double>(steps), dof,
                      alpha);
}

TestResult decimated_chi2_test(std::span<const double> decimated_values, int dof, double alpha) {
  constexpr std::string_view fn = "decimated_chi2_test";
  detail::require_nonnegative_values(fn, "decimated_values", decimated_values);
  detail::require_positive(fn, "dof", dof);
  detail::require_probability(fn, "alpha", alpha);
  const double count = static_cast<double>(decimated_values.size());
  const double average = detail::sample_mean(decimated_values);
  TestResult r = average_test("decimated chi-square", "values (runs x decimated steps)", average,
                              count, dof, alpha);
  r.note += "; valid only if the retained steps are negligibly correlated (lag_autocorrelation)";
  return r;
}

TestResult window_average_test(std::span<const double> per_run_window_averages, int dof,
                               double alpha) {
  constexpr std::string_view fn = "window_average_test";
  detail::require_nonnegative_values(fn, "per_run_window_averages", per_run_window_averages, 2);
  detail::require_positive(fn, "dof", dof);
  detail::require_probability(fn, "alpha", alpha);
  TestResult r =
      detail::one_sample_t_test(per_run_window_averages, static_cast<double>(dof), alpha);
  r.name = "window average (t across runs)";
  r.note += "; runs are independent, so the time correlation inside the window does not matter";
  return r;
}

double lag_autocorrelation(std::span<const double> series, int lag) {
  constexpr std::string_view fn = "lag_autocorrelation";
  detail::require_finite_values(fn, "series", series);
  if (lag < 0 || static_cast<std::size_t>(lag) >= series.size()) {
    detail::fail(fn, "lag must be in [0, {}) for a series of {} values, got {}", series.size(),
                 series.size(), lag);
  }
  const double mean = detail::sample_mean(series);
  double denominator = 0.0;
  for (const double x : series) {
    denominator += (x - mean) * (x - mean);
  }
  if (!(denominator > 0.0)) {
    detail::fail(fn, "series is constant (value {}): autocorrelation undefined", series[0]);
  }
  const std::size_t j = static_cast<std::size_t>(lag);
  double numerator = 0.0;
  for (std::size_t t = 0; t + j < series.size(); ++t) {
    numerator += (series[t] - mean) * (series[t + j] - mean);
  }
  return numerator / denominator;
}

}  // namespace cmkf::verification
