// Single-run (no truth) tests on a filter's innovations: Ljung & Box (1978), the per-lag
// autocorrelations, Jarque & Bera (1980), the time-averaged NIS and the two-halves stability
// test (single_run.hpp).
#include "cmkf/verification/single_run.hpp"

#include <Eigen/Core>
#include <cmath>
#include <cstddef>
#include <vector>

#include "cmkf/error.hpp"
#include "cmkf/verification/whiteness.hpp"
#include "distributions.hpp"
#include "sample_moments.hpp"

namespace cmkf::verification {
namespace {

void ensure_finite(std::span<const double> values, const char* what) {
  for (std::size_t i = 0; i < values.size(); ++i) {
    CMKF_ENSURE(std::isfinite(values[i]), "{}[{}] must be finite, got {}", what, i, values[i]);
  }
}

void ensure_autocorrelation_args(std::span<const double> w, int max_lag) {
  CMKF_ENSURE(max_lag >= 1, "max_lag must be >= 1, got {}", max_lag);
  CMKF_ENSURE(w.size() > static_cast<std::size_t>(max_lag),
              "the sequence needs more than max_lag = {} values, got {}", max_lag, w.size());
  ensure_finite(w, "w");
  double sum_sq = 0.0;
  for (const double x : w) {
    sum_sq += x * x;
  }
  CMKF_ENSURE(sum_sq > 0.0, "the sequence of {} values is identically zero", w.size());
  CMKF_ENSURE(std::isfinite(sum_sq), "the sum of squares of the sequence overflows");
}

double chi2_upper_tail(double dof, double x) {
  return boost::math::cdf(boost::math::complement(detail::ChiSquared(dof), x));
}

}  // namespace

AutocorrelationResult innovation_autocorrelation(std::span<const double> w, int max_lag) {
  ensure_autocorrelation_args(w, max_lag);
  // The time-averaged statistic of the whiteness module is this r_L (about zero, over one run's
  // steps); one run of one component reads it back without a second implementation. Its own
  // bound sqrt(n - L)/n is not used: the per-lag bound here is Bartlett's 1/sqrt(n).
  WhitenessOptions options;
  options.max_lag = max_lag;
  const Eigen::MatrixXd run =
      Eigen::Map<const Eigen::VectorXd>(w.data(), static_cast<Eigen::Index>(w.size()));
  const WhitenessResult whiteness = innovation_whiteness(std::span(&run, 1), options);

  AutocorrelationResult result;
  result.count = static_cast<std::int64_t>(w.size());
  result.null_sd = 1.0 / std::sqrt(static_cast<double>(w.size()));
  result.lags.reserve(static_cast<std::size_t>(max_lag));
  for (const WhitenessEntry& entry : whiteness.time_average) {
    result.lags.push_back(
        {entry.lag, entry.value, detail::normal_two_sided_p(entry.value / result.null_sd)});
  }
  return result;
}

LjungBoxResult ljung_box_test(std::span<const double> w, int max_lag) {
  const AutocorrelationResult r = innovation_autocorrelation(w, max_lag);
  const double n = static_cast<double>(r.count);
  double weighted = 0.0;
  for (const LagAutocorrelation& lag : r.lags) {
    weighted += lag.value * lag.value / (n - static_cast<double>(lag.lag));
  }
  LjungBoxResult result;
  result.statistic = n * (n + 2.0) * weighted;
  result.dof = max_lag;
  result.count = r.count;
  result.p_value = chi2_upper_tail(static_cast<double>(max_lag), result.statistic);
  return result;
}

JarqueBeraResult jarque_bera_test(std::span<const double> w) {
  constexpr std::size_t kMinCount = 8;
  CMKF_ENSURE(w.size() >= kMinCount, "Jarque-Bera needs at least {} values, got {}", kMinCount,
              w.size());
  ensure_finite(w, "w");
  const double mean = detail::sample_mean(w);
  double m2 = 0.0, m3 = 0.0, m4 = 0.0;
  for (const double x : w) {
    const double d = x - mean;
    const double d2 = d * d;
    m2 += d2;
    m3 += d2 * d;
    m4 += d2 * d2;
  }
  const double n = static_cast<double>(w.size());
  m2 /= n;
  m3 /= n;
  m4 /= n;
  CMKF_ENSURE(m2 > 0.0, "the sequence of {} values is constant ({}): no shape to test", w.size(),
              w[0]);
  JarqueBeraResult result;
  result.skewness = m3 / (m2 * std::sqrt(m2));
  result.kurtosis = m4 / (m2 * m2);
  const double excess = result.kurtosis - 3.0;
  result.statistic = n / 6.0 * (result.skewness * result.skewness + excess * excess / 4.0);
  result.count = static_cast<std::int64_t>(w.size());
  result.p_value = chi2_upper_tail(2.0, result.statistic);
  return result;
}

NisWindowResult nis_window_test(std::span<const double> nis_values, int measurement_dim) {
  CMKF_ENSURE(measurement_dim >= 1, "measurement_dim must be >= 1, got {}", measurement_dim);
  const std::vector<int> dims(nis_values.size(), measurement_dim);
  return nis_window_test(nis_values, dims);
}

NisWindowResult nis_window_test(std::span<const double> nis_values, std::span<const int> dims) {
  CMKF_ENSURE(dims.size() == nis_values.size(), "{} dimensions for {} NIS values", dims.size(),
              nis_values.size());
  CMKF_ENSURE(!nis_values.empty(), "the window holds no NIS value");
  ensure_finite(nis_values, "nis_values");
  double sum = 0.0;
  for (std::size_t i = 0; i < nis_values.size(); ++i) {
    CMKF_ENSURE(nis_values[i] >= 0.0, "nis_values[{}] must be >= 0 (a chi-square quantity), got {}",
                i, nis_values[i]);
    sum += nis_values[i];
  }
  NisWindowResult result;
  result.statistic = sum;
  result.count = static_cast<std::int64_t>(nis_values.size());
  result.dof = 0.0;
  for (std::size_t i = 0; i < dims.size(); ++i) {
    CMKF_ENSURE(dims[i] >= 1, "dims[{}] must be >= 1, got {}", i, dims[i]);
    result.dof += static_cast<double>(dims[i]);
  }
  result.p_value = detail::chi2_two_sided_p(result.dof, sum);
  return result;
}

StabilityResult stability_test(double first_half, double first_half_se, double second_half,
                               double second_half_se) {
  CMKF_ENSURE(std::isfinite(first_half) && std::isfinite(second_half),
              "the estimates must be finite, got {} and {}", first_half, second_half);
  CMKF_ENSURE(std::isfinite(first_half_se) && first_half_se > 0.0,
              "first_half_se must be finite and > 0, got {}", first_half_se);
  CMKF_ENSURE(std::isfinite(second_half_se) && second_half_se > 0.0,
              "second_half_se must be finite and > 0, got {}", second_half_se);
  StabilityResult result;
  result.difference = first_half - second_half;
  result.standard_error = std::hypot(first_half_se, second_half_se);
  result.statistic = result.difference / result.standard_error;
  result.p_value = detail::normal_two_sided_p(result.statistic);
  return result;
}

std::vector<StabilityResult> stability_test(const VectorX& first_half, const VectorX& first_half_se,
                                            const VectorX& second_half,
                                            const VectorX& second_half_se) {
  const Eigen::Index size = first_half.size();
  CMKF_ENSURE(size >= 1, "the estimates must have at least one component");
  CMKF_ENSURE(
      first_half_se.size() == size && second_half.size() == size && second_half_se.size() == size,
      "sizes differ: first half {} (se {}), second half {} (se {})", size, first_half_se.size(),
      second_half.size(), second_half_se.size());
  std::vector<StabilityResult> results;
  results.reserve(static_cast<std::size_t>(size));
  for (Eigen::Index i = 0; i < size; ++i) {
    results.push_back(
        stability_test(first_half(i), first_half_se(i), second_half(i), second_half_se(i)));
  }
  return results;
}

}  // namespace cmkf::verification
