// Tests on scalar samples across runs (bias, spread, exceedance) and the exact binomial interval.
#include <fmt/format.h>

#include <algorithm>
#include <boost/math/distributions/normal.hpp>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string_view>

#include "cmkf/verification/statistics.hpp"
#include "distributions.hpp"
#include "sample_moments.hpp"
#include "validate.hpp"

namespace cmkf::verification {

namespace detail {

double sample_mean(std::span<const double> values) {
  double sum = 0.0;
  for (const double x : values) {
    sum += x;
  }
  return sum / static_cast<double>(values.size());
}

double sample_variance(std::span<const double> values, double mean) {
  double sum = 0.0;
  for (const double x : values) {
    sum += (x - mean) * (x - mean);
  }
  return sum / static_cast<double>(values.size() - 1);
}

TestResult one_sample_t_test(std::span<const double> samples, double expected, double alpha) {
  const double n = static_cast<double>(samples.size());
  const double mean = sample_mean(samples);
  const double sd = std::sqrt(sample_variance(samples, mean));
  const double se = sd / std::sqrt(n);
  const double df = n - 1.0;
  const double half_width = t_critical(df, alpha) * se;
  TestResult r;
  r.statistic = mean;
  r.dof = df;
  r.lower = expected - half_width;
  r.upper = expected + half_width;
  double t = 0.0;
  if (se > 0.0) {
    t = (mean - expected) / se;
    r.p_value = t_two_sided_p(df, t);
  } else {
    // No spread at all: the t statistic is 0/0 or +-inf; decide by exact equality.
    t = mean == expected ? 0.0
                         : std::copysign(std::numeric_limits<double>::infinity(), mean - expected);
    r.p_value = mean == expected ? 1.0 : 0.0;
  }
  r.passed = mean >= r.lower && mean <= r.upper;
  r.note = fmt::format(
      "N = {:g}, mean {:.6g}, sd {:.6g}, expected {:.6g}: t = {:.4g} ~ Student t({:g}); "
      "two-sided {:g} region of the mean [{:.6g}, {:.6g}]",
      n, mean, sd, expected, t, df, 1.0 - alpha, r.lower, r.upper);
  return r;
}

}  // namespace detail

TestResult mean_test(std::span<const double> samples, double expected, double alpha) {
  constexpr std::string_view fn = "mean_test";
  detail::require_finite_values(fn, "samples", samples, 2);
  detail::require_finite(fn, "expected", expected);
  detail::require_probability(fn, "alpha", alpha);
  TestResult r = detail::one_sample_t_test(samples, expected, alpha);
  r.name = "mean (t across runs)";
  return r;
}

TestResult mean_known_variance_test(std::span<const double> samples, double expected,
                                    double variance, double alpha) {
  constexpr std::string_view fn = "mean_known_variance_test";
  detail::require_finite_values(fn, "samples", samples, 2);
  detail::require_finite(fn, "expected", expected);
  if (!(std::isfinite(variance) && variance > 0.0)) {
    detail::fail(fn, "variance must be finite and > 0, got {}", variance);
  }
  detail::require_probability(fn, "alpha", alpha);
  const double n = static_cast<double>(samples.size());
  const double mean = detail::sample_mean(samples);
  const double se = std::sqrt(variance / n);
  const double z = (mean - expected) / se;
  const boost::math::normal_distribution<> nd;
  const double zc = boost::math::quantile(boost::math::complement(nd, alpha / 2.0));
  TestResult r;
  r.name = "mean (z across runs, known null variance)";
  r.statistic = mean;
  r.lower = expected - zc * se;
  r.upper = expected + zc * se;
  r.p_value = std::min(1.0, 2.0 * boost::math::cdf(boost::math::complement(nd, std::abs(z))));
  r.passed = mean >= r.lower && mean <= r.upper;
  r.note = fmt::format(
      "N = {:g}, mean {:.6g}, expected {:.6g}, null sd of one sample {:.6g}: z = {:.6g}; "
      "two-sided {:g} region of the mean [{:.6g}, {:.6g}]",
      n, mean, expected, std::sqrt(variance), z, 1.0 - alpha, r.lower, r.upper);
  return r;
}

TestResult variance_ratio_test(std::span<const double> samples, double predicted_variance,
                               double alpha) {
  constexpr std::string_view fn = "variance_ratio_test";
  detail::require_finite_values(fn, "samples", samples, 2);
  if (!(std::isfinite(predicted_variance) && predicted_variance > 0.0)) {
    detail::fail(fn, "predicted_variance must be finite and > 0, got {}", predicted_variance);
  }
  detail::require_probability(fn, "alpha", alpha);
  const double n = static_cast<double>(samples.size());
  const double df = n - 1.0;
  const double variance = detail::sample_variance(samples, detail::sample_mean(samples));
  const double ratio = variance / predicted_variance;
  TestResult r;
  r.name = "variance ratio (chi-square across runs)";
  r.statistic = ratio;
  r.dof = df;
  r.lower = detail::chi2_lower_quantile(df, alpha) / df;
  r.upper = detail::chi2_upper_quantile(df, alpha) / df;
  r.p_value = detail::chi2_two_sided_p(df, df * ratio);
  r.passed = ratio >= r.lower && ratio <= r.upper;
  r.note = fmt::format(
      "N = {:g}, sample variance {:.6g}, predicted {:.6g}: (N-1) s^2/sigma^2 = {:.6g} ~ "
      "chi2({:g}) under normality; two-sided {:g} region of the ratio [{:.6g}, {:.6g}]",
      n, variance, predicted_variance, df * ratio, df, 1.0 - alpha, r.lower, r.upper);
  return r;
}

Interval clopper_pearson(std::int64_t successes, std::int64_t trials, double confidence) {
  constexpr std::string_view fn = "clopper_pearson";
  detail::require_positive(fn, "trials", trials);
  if (successes < 0 || successes > trials) {
    detail::fail(fn, "successes must be in [0, trials = {}], got {}", trials, successes);
  }
  detail::require_probability(fn, "confidence", confidence);
  const double x = static_cast<double>(successes);
  const double n = static_cast<double>(trials);
  const double tail = (1.0 - confidence) / 2.0;
  Interval interval;
  interval.estimate = x / n;
  interval.confidence = confidence;
  // The beta quantile is undefined at a zero shape parameter; the limits are exact 0 and 1.
  interval.lower = successes == 0 ? 0.0 : boost::math::quantile(detail::Beta(x, n - x + 1.0), tail);
  interval.upper =
      successes == trials
          ? 1.0
          : boost::math::quantile(boost::math::complement(detail::Beta(x + 1.0, n - x), tail));
  return interval;
}

TestResult exceedance_probability(std::span<const double> samples, double truth, double epsilon,
                                  double confidence, double max_probability) {
  constexpr std::string_view fn = "exceedance_probability";
  detail::require_finite_values(fn, "samples", samples);
  detail::require_finite(fn, "truth", truth);
  if (!(std::isfinite(epsilon) && epsilon >= 0.0)) {
    detail::fail(fn, "epsilon must be finite and >= 0, got {}", epsilon);
  }
  detail::require_probability(fn, "confidence", confidence);
  if (!(max_probability > 0.0 && max_probability <= 1.0)) {
    detail::fail(fn, "max_probability must be in (0, 1], got {}", max_probability);
  }
  std::int64_t exceed = 0;
  for (const double x : samples) {
    if (std::abs(x - truth) > epsilon) {
      ++exceed;
    }
  }
  const auto n = static_cast<std::int64_t>(samples.size());
  const Interval interval = clopper_pearson(exceed, n, confidence);
  TestResult r;
  r.name = "exceedance probability";
  r.statistic = interval.estimate;
  r.lower = interval.lower;
  r.upper = interval.upper;
  if (max_probability < 1.0) {
    // Exact binomial P(X <= x | p0): small when the data show P(exceed) < p0.
    r.p_value = boost::math::cdf(detail::Binomial(static_cast<double>(n), max_probability),
                                 static_cast<double>(exceed));
    r.passed = interval.upper <= max_probability;
    r.note = fmt::format(
        "{} of {} samples with |x - {:.6g}| > {:.6g}; {:g} Clopper-Pearson interval [{:.6g}, "
        "{:.6g}]; passes if its upper end <= {:.6g} (binomial P(X <= {} | p0) = {:.4g})",
        exceed, n, truth, epsilon, confidence, interval.lower, interval.upper, max_probability,
        exceed, r.p_value);
  } else {
    r.p_value = 1.0;
    r.passed = true;
    r.note = fmt::format(
        "{} of {} samples with |x - {:.6g}| > {:.6g}; {:g} Clopper-Pearson interval [{:.6g}, "
        "{:.6g}] (informational: no max_probability)",
        exceed, n, truth, epsilon, confidence, interval.lower, interval.upper);
  }
  return r;
}

}  // namespace cmkf::verification
