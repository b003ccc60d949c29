// Log-log least-squares slope with a Student-t interval: the convergence-rate check (e.g. a
// spread that should fall like k^(-1/2), the note, section 3).
#include <fmt/format.h>

#include <cmath>
#include <cstddef>
#include <limits>
#include <string_view>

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

}  // namespace cmkf::verification
