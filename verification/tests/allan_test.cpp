// The overlapping Allan deviation (allan.hpp) against a direct computation from the averaged
// accelerations, on simulated white noise (sigma^2(tau) = S_v / tau, N^2 = S_v), and its
// equivalent degrees of freedom against the spread measured over many records.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "cmkf/error.hpp"
#include "cmkf/random.hpp"
#include "cmkf/verification/allan.hpp"

namespace {

using cmkf::verification::allan_factors;
using cmkf::verification::allan_fit_problem;
using cmkf::verification::allan_resolution;
using cmkf::verification::overlapping_allan;

std::vector<double> white_dv(std::size_t n, double S_v, double dt, std::uint64_t run) {
  cmkf::RandomStream rng({20261218, run, 0});
  std::vector<double> dv(n);
  const double sd = std::sqrt(S_v * dt);
  for (auto& v : dv) v = sd * rng.normal();
  return dv;
}

// sigma^2(m dt) = sum_i (abar_{i+m} - abar_i)^2 / (2 (n - 2m + 1)), abar_i the mean acceleration
// over samples i .. i+m-1.
double direct_avar(const std::vector<double>& dv, double dt, std::size_t m) {
  const std::size_t n = dv.size();
  std::vector<double> abar(n - m + 1);
  for (std::size_t i = 0; i + m <= n; ++i) {
    double s = 0.0;
    for (std::size_t j = i; j < i + m; ++j) s += dv[j] / dt;
    abar[i] = s / static_cast<double>(m);
  }
  double sum = 0.0;
  for (std::size_t i = 0; i + 2 * m <= n; ++i)
    sum += (abar[i + m] - abar[i]) * (abar[i + m] - abar[i]);
  return sum / (2.0 * static_cast<double>(n - 2 * m + 1));
}

TEST(Allan, MatchesTheDirectComputation) {
  const double dt = 0.01;
  const auto dv = white_dv(1000, 1e-6, dt, 1);
  const std::vector<std::int64_t> m{1, 3, 7, 50, 499};
  const auto c = overlapping_allan(dv, dt, m);
  ASSERT_EQ(c.points.size(), m.size());
  for (std::size_t k = 0; k < m.size(); ++k) {
    const double direct = direct_avar(dv, dt, static_cast<std::size_t>(m[k]));
    EXPECT_NEAR(c.points[k].adev * c.points[k].adev, direct, 1e-9 * direct) << m[k];
    EXPECT_DOUBLE_EQ(c.points[k].tau, static_cast<double>(m[k]) * dt);
    EXPECT_LT(c.points[k].low, c.points[k].adev);
    EXPECT_GT(c.points[k].high, c.points[k].adev);
  }
}

TEST(Allan, WhiteNoiseGivesTheVrwCoefficientWithinItsInterval) {
  // One hour at 100 Hz of white acceleration noise of PSD S_v: adev(tau) = sqrt(S_v / tau).
  const double dt = 0.01, S_v = 1e-6;
  const auto dv = white_dv(360000, S_v, dt, 2);
  const auto c = overlapping_allan(dv, dt, allan_factors(dv.size()));
  ASSERT_GE(c.points.size(), 17U);
  int inside = 0;
  for (const auto& p : c.points)
    inside += p.low <= std::sqrt(S_v / p.tau) && std::sqrt(S_v / p.tau) <= p.high;
  EXPECT_GE(inside, static_cast<int>(c.points.size()) - 2);  // 95% intervals
  EXPECT_GE(c.white_points, c.points.size() / 2);
  EXPECT_LE(c.N_low * c.N_low, S_v);
  EXPECT_GE(c.N_high * c.N_high, S_v);
  EXPECT_NEAR(c.N * c.N / S_v, 1.0, 0.01);
}

TEST(Allan, EquivalentDegreesOfFreedomMatchTheMeasuredSpread) {
  // Var(sigma_hat^2) = 2 sigma^4 / edf over independent records.
  const double dt = 0.1, S_v = 2e-6;
  const std::vector<std::int64_t> m{1, 8, 64};
  constexpr int records = 600;
  std::vector<double> sum(m.size(), 0.0), sum_sq(m.size(), 0.0), edf(m.size(), 0.0);
  for (int r = 0; r < records; ++r) {
    const auto c =
        overlapping_allan(white_dv(2000, S_v, dt, 100 + static_cast<std::uint64_t>(r)), dt, m);
    for (std::size_t k = 0; k < m.size(); ++k) {
      const double v = c.points[k].adev * c.points[k].adev;
      sum[k] += v;
      sum_sq[k] += v * v;
      edf[k] = c.points[k].edf;
    }
  }
  for (std::size_t k = 0; k < m.size(); ++k) {
    const double mean = sum[k] / records;
    const double var = sum_sq[k] / records - mean * mean;
    const double truth = S_v / (static_cast<double>(m[k]) * dt);
    EXPECT_NEAR(mean / truth, 1.0, 0.03) << m[k];
    // The measured edf 2 mean^2 / var against the formula, within the sampling error of a
    // variance from 600 records (~6%).
    EXPECT_NEAR(2.0 * mean * mean / var / edf[k], 1.0, 0.2) << "m = " << m[k] << ", edf " << edf[k];
  }
}

TEST(Allan, FactorsAndBadInput) {
  EXPECT_EQ(allan_factors(20), (std::vector<std::int64_t>{1, 2, 4, 8}));
  const std::vector<std::int64_t> extra{3, 8};
  EXPECT_EQ(allan_factors(20, extra), (std::vector<std::int64_t>{1, 2, 3, 4, 8}));
  const std::vector<std::int64_t> beyond{10};
  EXPECT_THROW((void)allan_factors(20, beyond), cmkf::Error);
  EXPECT_THROW((void)allan_factors(2), cmkf::Error);
  const std::vector<double> dv{1.0, 2.0, std::nan(""), 4.0};
  const std::vector<std::int64_t> one{1};
  EXPECT_THROW((void)overlapping_allan(dv, 0.1, one), cmkf::Error);
  const std::vector<double> ok{1.0, 2.0, 3.0, 4.0, 5.0};
  EXPECT_THROW((void)overlapping_allan(ok, 0.0, one), cmkf::Error);
  EXPECT_THROW((void)overlapping_allan(ok, 0.1, beyond), cmkf::Error);
}

// What `cmkf allan` refuses to fit (docs/math.md, "Allan deviation"): samples constant or a
// ramp up to rounding, a white region of fewer than 3 cluster times, an N below the
// quantisation noise of the data's own step. White noise is accepted.
std::string problem(const std::vector<double>& dv, double dt) {
  return allan_fit_problem(dv, dt, overlapping_allan(dv, dt, allan_factors(dv.size())));
}

TEST(Allan, WhiteNoiseIsFitted) {
  const double dt = 0.01;
  EXPECT_EQ(problem(white_dv(20000, 1e-6, dt, 3), dt), "");
  // A constant offset (gravity on a static axis) does not change it.
  auto dv = white_dv(20000, 1e-6, dt, 4);
  for (auto& v : dv) v += 9.81 * dt;
  EXPECT_EQ(problem(dv, dt), "");
}

TEST(Allan, ConstantDataUpToRoundingIsRefused) {
  // 0.001 as decimal output gives one double; each sample is then that value or its
  // neighbour: only rounding varies, and the accumulated velocity's rounding alone used to
  // give N near 1e-17 with a white region.
  const double dt = 0.01, v = 0.001;
  std::vector<double> dv(20000, v);
  for (std::size_t i = 0; i < dv.size(); i += 3) dv[i] = std::nextafter(v, 1.0);
  for (std::size_t i = 1; i < dv.size(); i += 7) dv[i] = std::nextafter(v, 0.0);
  const auto c = overlapping_allan(dv, dt, allan_factors(dv.size()));
  EXPECT_GT(c.N, 0.0);
  const std::string why = allan_fit_problem(dv, dt, c);
  EXPECT_NE(why.find("constant or a linear ramp up to rounding"), std::string::npos) << why;
  // Exactly constant: refused the same way.
  const std::vector<double> flat(1000, v);
  EXPECT_NE(problem(flat, dt).find("constant or a linear ramp"), std::string::npos);
}

TEST(Allan, APureRampIsRefused) {
  const double dt = 0.1;
  std::vector<double> dv(5000);
  for (std::size_t i = 0; i < dv.size(); ++i) dv[i] = 1e-3 + 2e-7 * static_cast<double>(i);
  const auto c = overlapping_allan(dv, dt, allan_factors(dv.size()));
  EXPECT_EQ(c.white_points, 1U);  // the ramp's curve rises with slope +1 from the first tau
  EXPECT_NE(allan_fit_problem(dv, dt, c).find("constant or a linear ramp"), std::string::npos);
  EXPECT_LE(allan_resolution(dv, dt).residual_sd, 1e-12 * allan_resolution(dv, dt).magnitude);
}

TEST(Allan, AWhiteRegionOfFewerThanThreeClusterTimesIsRefused) {
  // White noise (sigma^2 = S_v / tau) plus a ramp of the acceleration (sigma^2 = b^2 m^2 /
  // (2 dt^2) for a slope b per sample): the curve turns up after its second point.
  const double dt = 0.1, b = 8e-5;
  auto dv = white_dv(20000, 1e-6, dt, 5);
  for (std::size_t i = 0; i < dv.size(); ++i) dv[i] += b * static_cast<double>(i);
  const auto c = overlapping_allan(dv, dt, allan_factors(dv.size()));
  ASSERT_LT(c.white_points, cmkf::verification::kMinWhitePoints);
  const std::string why = allan_fit_problem(dv, dt, c);
  EXPECT_NE(why.find("N needs at least 3"), std::string::npos) << why;
}

TEST(Allan, NBelowTheQuantisationOfTheDataIsRefused) {
  // A sensor quantised at q = 1e-3 m/s whose noise is far below q: the output sits at one
  // level with a rare step to the next, and N falls below q / sqrt(12 dt), the level of
  // quantisation noise itself.
  const double dt = 0.01, q = 1e-3;
  std::vector<double> dv(20000, 5.0 * q);
  for (std::size_t i = 0; i < dv.size(); i += 500) dv[i] = 6.0 * q;
  const auto c = overlapping_allan(dv, dt, allan_factors(dv.size()));
  const auto r = allan_resolution(dv, dt);
  EXPECT_NEAR(r.step, q, 1e-15);
  EXPECT_NEAR(r.quantisation_N, q / std::sqrt(12.0 * dt), 1e-12);
  ASSERT_GE(c.white_points, cmkf::verification::kMinWhitePoints);
  ASSERT_LT(c.N, r.quantisation_N);
  const std::string why = allan_fit_problem(dv, dt, c);
  EXPECT_NE(why.find("is not above the quantisation noise"), std::string::npos) << why;
  // The same sensor with noise of a few steps, quantised: accepted.
  // (white noise of sd 1e-4 per sample, times 30: 3 steps)
  auto noisy = white_dv(20000, 1e-6, dt, 7);
  for (auto& v : noisy) v = q * std::round((5.0 * q + 30.0 * v) / q);
  EXPECT_EQ(problem(noisy, dt), "");
}

}  // namespace
