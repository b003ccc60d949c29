// Overlapping Allan deviation (allan.hpp; docs/math.md, "Allan deviation").
#include "cmkf/verification/allan.hpp"

#include <algorithm>
#include <cmath>
#include <string_view>

#include "distributions.hpp"
#include "validate.hpp"

namespace cmkf::verification {

namespace {

// The slope above which the white-noise region ends (its own slope is -1/2; flicker noise has
// 0, random walk +1/2).
constexpr double kWhiteSlopeEnd = -0.25;
// adev at the flicker floor = 0.664 B (IEEE Std 952-1997, C.1).
constexpr double kFlickerFactor = 0.664;

std::int64_t max_factor(std::size_t n) { return (static_cast<std::int64_t>(n) - 1) / 2; }

}  // namespace

std::vector<std::int64_t> allan_factors(std::size_t n, std::span<const std::int64_t> extra) {
  constexpr std::string_view fn = "allan_factors";
  if (n < 3) detail::fail(fn, "need at least 3 samples, got {}", n);
  const std::int64_t top = max_factor(n);
  std::vector<std::int64_t> m;
  for (std::int64_t f = 1; f <= top; f *= 2) m.push_back(f);
  for (const std::int64_t f : extra) {
    if (f < 1 || f > top) detail::fail(fn, "averaging factor {} is not in [1, {}]", f, top);
    m.push_back(f);
  }
  std::sort(m.begin(), m.end());
  m.erase(std::unique(m.begin(), m.end()), m.end());
  return m;
}

AllanCurve overlapping_allan(std::span<const double> dv, double dt,
                             std::span<const std::int64_t> factors, double confidence) {
  constexpr std::string_view fn = "overlapping_allan";
  if (!(std::isfinite(dt) && dt > 0.0)) detail::fail(fn, "dt must be finite and > 0, got {}", dt);
  detail::require_finite_values(fn, "dv", dv, 3);
  detail::require_probability(fn, "confidence", confidence);
  const std::size_t n = dv.size();
  const std::int64_t top = max_factor(n);
  // The velocity x_i = sum_{j<i} dv_j, i = 0..n.
  std::vector<double> x(n + 1, 0.0);
  for (std::size_t i = 0; i < n; ++i) x[i + 1] = x[i] + dv[i];
  const double N = static_cast<double>(n + 1);
  const double tail = (1.0 - confidence) / 2.0;
  AllanCurve c;
  for (const std::int64_t m : factors) {
    if (m < 1 || m > top) detail::fail(fn, "averaging factor {} is not in [1, {}]", m, top);
    const auto mm = static_cast<std::size_t>(m);
    const std::size_t terms = n + 1 - 2 * mm;
    double sum = 0.0;
    for (std::size_t i = 0; i < terms; ++i) {
      const double d = x[i + 2 * mm] - 2.0 * x[i + mm] + x[i];
      sum += d * d;
    }
    AllanPoint p;
    p.m = m;
    p.tau = static_cast<double>(m) * dt;
    const double avar = sum / (2.0 * p.tau * p.tau * static_cast<double>(terms));
    p.adev = std::sqrt(avar);
    const double md = static_cast<double>(m);
    p.edf = std::max(1.0, (3.0 * (N - 1.0) / (2.0 * md) - 2.0 * (N - 2.0) / N) *
                              (4.0 * md * md / (4.0 * md * md + 5.0)));
    const detail::ChiSquared chi(p.edf);
    p.low = std::sqrt(avar * p.edf / boost::math::quantile(boost::math::complement(chi, tail)));
    p.high = std::sqrt(avar * p.edf / boost::math::quantile(chi, tail));
    c.points.push_back(p);
  }
  if (c.points.empty()) detail::fail(fn, "no averaging factor given");

  // The white region, its -1/2 line and the flicker floor.
  c.white_points = 1;
  while (c.white_points < c.points.size()) {
    const AllanPoint& a = c.points[c.white_points - 1];
    const AllanPoint& b = c.points[c.white_points];
    const double slope = std::log(b.adev / a.adev) / std::log(b.tau / a.tau);
    if (!(slope <= kWhiteSlopeEnd)) break;
    ++c.white_points;
  }
  double wsum = 0.0, lsum = 0.0;
  const AllanPoint* best = &c.points.front();
  for (std::size_t i = 0; i < c.white_points; ++i) {
    const AllanPoint& p = c.points[i];
    wsum += p.edf;
    lsum += p.edf * (std::log(p.adev) + 0.5 * std::log(p.tau));
    if (p.edf > best->edf) best = &p;
  }
  c.N = std::exp(lsum / wsum);
  c.N_low = c.N * best->low / best->adev;
  c.N_high = c.N * best->high / best->adev;
  const auto lowest =
      std::min_element(c.points.begin(), c.points.end(),
                       [](const auto& a, const auto& b) { return a.adev < b.adev; });
  if (lowest + 1 != c.points.end()) {
    c.bias_instability = lowest->adev / kFlickerFactor;
    c.bias_instability_tau = lowest->tau;
  }
  return c;
}

}  // namespace cmkf::verification
