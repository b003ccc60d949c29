// Log-log least-squares slope with a Student-t interval: the convergence-rate check (e.g. a
// spread that should fall like k^(-1/2), docs/math.md, "Convergence rate").
#include <fmt/format.h>

#include <cmath>
#include <cstddef>
#include <limits>
#include <string_view>

#include "cmkf/random.hpp"
#include "cmkf/verification/statistics.hpp"
#include "distributions.hpp"
#include "validate.hpp"

namespace cmkf::verification {
namespace {

SlopeResult fit(std::string_view fn, std::span<const double> x, std::span<const double> y,
                double confidence) {
  if (x.size() != y.size()) {
    detail::fail(fn, "x and y must have the same size, got {} and {}", x.size(), y.size());
  }
  detail::require_finite_values(fn, "x", x, 3);
  detail::require_finite_values(fn, "y", y, 3);
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!(x[i] > 0.0)) {
      detail::fail(fn, "x[{}] must be > 0 for a log-log fit, got {}", i, x[i]);
    }
    if (!(y[i] > 0.0)) {
      detail::fail(fn, "y[{}] must be > 0 for a log-log fit, got {}", i, y[i]);
    }
  }
  bool all_equal = true;
  for (const double v : x) {
    all_equal = all_equal && v == x[0];
  }
  if (all_equal) {
    detail::fail(fn, "x must not be all equal (all {}): the slope is undefined", x[0]);
  }
  detail::require_probability(fn, "confidence", confidence);

  const std::size_t n = x.size();
  const double nd = static_cast<double>(n);
  double mx = 0.0;
  double my = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    mx += std::log(x[i]);
    my += std::log(y[i]);
  }
  mx /= nd;
  my /= nd;
  double sxx = 0.0;
  double sxy = 0.0;
  double syy = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double dx = std::log(x[i]) - mx;
    const double dy = std::log(y[i]) - my;
    sxx += dx * dx;
    sxy += dx * dy;
    syy += dy * dy;
  }
  SlopeResult r;
  r.points = n;
  r.slope = sxy / sxx;
  r.intercept = my - r.slope * mx;
  double sse = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double e = std::log(y[i]) - (r.intercept + r.slope * std::log(x[i]));
    sse += e * e;
  }
  r.dof = nd - 2.0;
  r.residual_sd = std::sqrt(sse / r.dof);
  r.standard_error = r.residual_sd / std::sqrt(sxx);
  r.r_squared = syy > 0.0 ? 1.0 - sse / syy : 1.0;
  r.confidence = confidence;
  const double half_width = detail::t_critical(r.dof, 1.0 - confidence) * r.standard_error;
  r.lower = r.slope - half_width;
  r.upper = r.slope + half_width;
  r.message = fmt::format(
      "log y = {:.6g} + {:.6g} log x over {} points; slope s.e. {:.3g}, {:g} t interval "
      "(df {:g}) [{:.6g}, {:.6g}], R^2 {:.4f}",
      r.intercept, r.slope, n, r.standard_error, confidence, r.dof, r.lower, r.upper, r.r_squared);
  return r;
}

}  // namespace

SlopeResult loglog_slope(std::span<const double> x, std::span<const double> y, double confidence) {
  return fit("loglog_slope", x, y, confidence);
}

TestResult loglog_slope_test(std::span<const double> x, std::span<const double> y,
                             double expected_slope, double alpha) {
  constexpr std::string_view fn = "loglog_slope_test";
  detail::require_probability(fn, "alpha", alpha);
  detail::require_finite(fn, "expected_slope", expected_slope);
  const SlopeResult s = fit(fn, x, y, 1.0 - alpha);
  TestResult r;
  r.name = "log-log slope";
  r.statistic = s.slope;
  r.dof = s.dof;
  const double half_width = s.upper - s.slope;
  r.lower = expected_slope - half_width;
  r.upper = expected_slope + half_width;
  if (s.standard_error > 0.0) {
    r.p_value = detail::t_two_sided_p(s.dof, (s.slope - expected_slope) / s.standard_error);
  } else {
    r.p_value = s.slope == expected_slope ? 1.0 : 0.0;
  }
  r.passed = s.slope >= r.lower && s.slope <= r.upper;
  r.note = fmt::format("expected slope {:.6g}; {}", expected_slope, s.message);
  return r;
}

TestResult loglog_slope_bootstrap_test(std::span<const double> t,
                                       const std::vector<std::vector<double>>& errors,
                                       double expected_slope, double alpha, const StreamKey& key,
                                       int resamples) {
  constexpr std::string_view fn = "loglog_slope_bootstrap_test";
  detail::require_probability(fn, "alpha", alpha);
  detail::require_finite(fn, "expected_slope", expected_slope);
  if (resamples < 100) detail::fail(fn, "resamples must be >= 100, got {}", resamples);
  const std::size_t C = t.size();
  const std::size_t N = errors.size();
  if (N < 2) detail::fail(fn, "need at least 2 runs, got {}", N);
  for (std::size_t r = 0; r < N; ++r) {
    if (errors[r].size() != C)
      detail::fail(fn, "run {} has {} errors, expected one per time ({})", r, errors[r].size(), C);
    detail::require_finite_values(fn, "errors", errors[r], 1);
  }
  // The squared errors, so that a resample's RMS at every time is one pass over its runs.
  std::vector<double> sq(N * C);
  for (std::size_t r = 0; r < N; ++r)
    for (std::size_t c = 0; c < C; ++c) sq[r * C + c] = errors[r][c] * errors[r][c];
  std::vector<double> rms(C, 0.0);
  const auto rms_of = [&](auto&& run_at) {
    std::fill(rms.begin(), rms.end(), 0.0);
    for (std::size_t i = 0; i < N; ++i) {
      const double* row = &sq[run_at(i) * C];
      for (std::size_t c = 0; c < C; ++c) rms[c] += row[c];
    }
    for (double& v : rms) v = std::sqrt(v / static_cast<double>(N));
  };
  rms_of([](std::size_t i) { return i; });
  const SlopeResult point = fit(fn, t, rms, 1.0 - alpha);
  // Resample whole runs (independent), which keeps the correlation between times inside a run.
  // The abscissae are the same in every resample (and validated by the fit above): the slope
  // of a resample is sum (log t - mean) log rms / sxx.
  std::vector<double> dx(C);
  double mx = 0.0, sxx = 0.0;
  for (std::size_t c = 0; c < C; ++c) mx += std::log(t[c]) / static_cast<double>(C);
  for (std::size_t c = 0; c < C; ++c) {
    dx[c] = std::log(t[c]) - mx;
    sxx += dx[c] * dx[c];
  }
  RandomStream rng(key);
  double sum = 0.0, sum2 = 0.0;
  for (int b = 0; b < resamples; ++b) {
    rms_of([&](std::size_t) {
      return std::min(N - 1, static_cast<std::size_t>(rng.uniform() * static_cast<double>(N)));
    });
    double sxy = 0.0;
    for (std::size_t c = 0; c < C; ++c) sxy += dx[c] * std::log(rms[c]);
    const double s = sxy / sxx;
    sum += s;
    sum2 += s * s;
  }
  const double B = resamples;
  const double sd = std::sqrt(std::max(0.0, (sum2 - sum * sum / B) / (B - 1.0)));
  TestResult r;
  r.name = "log-log slope (run bootstrap)";
  r.statistic = point.slope;
  const double z = detail::z_critical(alpha);
  r.lower = expected_slope - z * sd;
  r.upper = expected_slope + z * sd;
  r.p_value = sd > 0.0 ? detail::normal_two_sided_p((point.slope - expected_slope) / sd)
                       : (point.slope == expected_slope ? 1.0 : 0.0);
  r.passed = r.p_value > alpha;
  r.note = fmt::format(
      "expected slope {:.6g}; log RMS = {:.6g} + {:.6g} log t over {} times and {} runs; slope "
      "sd {:.3g} from {} bootstrap resamples of the runs (normal approximation; the OLS "
      "t-interval would ignore that the times share the runs)",
      expected_slope, point.intercept, point.slope, C, N, sd, resamples);
  return r;
}

}  // namespace cmkf::verification
