// Overlapping Allan deviation (allan.hpp; docs/math.md, "Allan deviation").
#include "cmkf/verification/allan.hpp"

#include <fmt/format.h>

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

AllanResolution allan_resolution(std::span<const double> dv, double dt) {
  constexpr std::string_view fn = "allan_resolution";
  if (!(std::isfinite(dt) && dt > 0.0)) detail::fail(fn, "dt must be finite and > 0, got {}", dt);
  detail::require_finite_values(fn, "dv", dv, 3);
  const std::size_t n = dv.size();
  AllanResolution r;
  // The least-squares line a + b (i - c), c the middle index: centred, so that the residuals of
  // an exact ramp are at the rounding of the samples, not of i b.
  const double c = 0.5 * static_cast<double>(n - 1);
  double mean = 0.0;
  for (const double v : dv) {
    mean += v;
    r.magnitude = std::max(r.magnitude, std::abs(v));
  }
  mean /= static_cast<double>(n);
  double sxy = 0.0, sxx = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double di = static_cast<double>(i) - c;
    sxy += di * (dv[i] - mean);
    sxx += di * di;
  }
  const double slope = sxy / sxx;
  double ss = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double e = dv[i] - mean - slope * (static_cast<double>(i) - c);
    ss += e * e;
  }
  r.residual_sd = std::sqrt(ss / static_cast<double>(n - 2));
  std::vector<double> sorted(dv.begin(), dv.end());
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t i = 1; i < n; ++i) {
    const double gap = sorted[i] - sorted[i - 1];
    if (gap > 0.0 && (r.step == 0.0 || gap < r.step)) r.step = gap;
  }
  r.quantisation_N = r.step / std::sqrt(12.0 * dt);
  return r;
}

std::string allan_fit_problem(std::span<const double> dv, double dt, const AllanCurve& curve) {
  const AllanResolution r = allan_resolution(dv, dt);
  if (!(r.residual_sd > kRoundingLevel * r.magnitude))
    return fmt::format(
        "the samples are constant or a linear ramp up to rounding (standard deviation about "
        "their least-squares line {:.3g} m/s, at most {:g} of their magnitude {:.3g} m/s): no "
        "sensor noise to characterise",
        r.residual_sd, kRoundingLevel, r.magnitude);
  if (curve.white_points < kMinWhitePoints)
    return fmt::format(
        "the white-noise region (log-log slope at most {} between neighbours) holds {} cluster "
        "time(s), tau = {:g} s to {:g} s; N needs at least {}",
        kWhiteSlopeEnd, curve.white_points, curve.points.front().tau,
        curve.points[curve.white_points - 1].tau, kMinWhitePoints);
  if (!(curve.N > r.quantisation_N))
    return fmt::format(
        "N = {:.3g} m/s/sqrt(s) is not above the quantisation noise of the data's own step "
        "q = {:.3g} m/s (q / sqrt(12 dt) = {:.3g} m/s/sqrt(s)): the fitted region is "
        "rounding, not the sensor's noise",
        curve.N, r.step, r.quantisation_N);
  return {};
}

}  // namespace cmkf::verification
