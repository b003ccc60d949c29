// Log-log slope fits: the convergence-rate check.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

#include "cmkf/random.hpp"
#include "cmkf/verification/statistics.hpp"
#include "test_support.hpp"

namespace cmkf::verification {
namespace {

using testing::RateConsistent;
using testing::ThrowsInvalid;

// Log-spaced abscissae 10 .. 10^4 (like step counts of a convergence study).
std::vector<double> log_spaced(int points) {
  std::vector<double> x(static_cast<std::size_t>(points));
  for (int i = 0; i < points; ++i) {
    x[static_cast<std::size_t>(i)] = std::pow(10.0, 1.0 + 3.0 * i / (points - 1.0));
  }
  return x;
}

// y = c x^slope exp(sigma eps): log-normal noise, so the log-log model holds exactly.
std::vector<double> power_law(std::mt19937_64& rng, const std::vector<double>& x, double c,
                              double slope, double sigma) {
  std::normal_distribution<double> normal(0.0, sigma);
  std::vector<double> y(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    y[i] = c * std::pow(x[i], slope) * std::exp(normal(rng));
  }
  return y;
}

TEST(LoglogSlope, NoiselessPowerLawIsExact) {
  // Exact data: the fit reproduces slope and intercept to rounding of the logarithms (a few
  // ulp of log x ~ 10, amplified by the lever arm: 1e-13 is generous).
  const std::vector<double> x = log_spaced(12);
  std::vector<double> y;
  for (const double v : x) {
    y.push_back(3.0 / std::sqrt(v));
  }
  const SlopeResult s = loglog_slope(x, y, 0.95);
  EXPECT_NEAR(s.slope, -0.5, 1e-13);
  EXPECT_NEAR(s.intercept, std::log(3.0), 1e-12);
  EXPECT_NEAR(s.r_squared, 1.0, 1e-12);
  EXPECT_EQ(s.points, 12U);
  EXPECT_EQ(s.dof, 10.0);
}

TEST(LoglogSlope, HalfPowerContainedInverseNot) {
  std::mt19937_64 rng(123);
  const std::vector<double> x = log_spaced(25);
  const SlopeResult sqrt_rate = loglog_slope(x, power_law(rng, x, 2.0, -0.5, 0.05), 0.99);
  EXPECT_TRUE(sqrt_rate.contains(-0.5)) << sqrt_rate.message;
  const SlopeResult inverse_rate = loglog_slope(x, power_law(rng, x, 2.0, -1.0, 0.05), 0.99);
  EXPECT_FALSE(inverse_rate.contains(-0.5)) << inverse_rate.message;
  EXPECT_TRUE(inverse_rate.contains(-1.0)) << inverse_rate.message;
  // The test form agrees with the interval.
  EXPECT_TRUE(loglog_slope_test(x, power_law(rng, x, 2.0, -0.5, 0.05), -0.5, 0.01).passed);
  const TestResult wrong = loglog_slope_test(x, power_law(rng, x, 2.0, -1.0, 0.05), -0.5, 0.01);
  EXPECT_FALSE(wrong.passed) << wrong.note;
  EXPECT_LT(wrong.p_value, 0.01);
}

TEST(LoglogSlope, IntervalCoverageMatchesConfidence) {
  // With Gaussian noise in log space the t interval is exact: over many data sets it contains
  // the true slope with probability equal to its confidence.
  std::mt19937_64 rng(321);
  const std::vector<double> x = log_spaced(8);
  constexpr int kTrials = 2000;
  constexpr double kConfidence = 0.9;
  std::int64_t covered = 0;
  for (int t = 0; t < kTrials; ++t) {
    covered +=
        loglog_slope(x, power_law(rng, x, 5.0, -0.5, 0.3), kConfidence).contains(-0.5) ? 1 : 0;
  }
  EXPECT_TRUE(RateConsistent(covered, kTrials, kConfidence));
}

TEST(LoglogSlope, BadArgumentsThrowWithMessage) {
  const std::vector<double> x{1.0, 2.0, 4.0};
  const std::vector<double> y{1.0, 0.7, 0.5};
  const std::vector<double> short_y{1.0, 0.7};
  const std::vector<double> negative{1.0, -0.7, 0.5};
  const std::vector<double> equal_x{2.0, 2.0, 2.0};
  const std::vector<double> with_nan{1.0, std::numeric_limits<double>::quiet_NaN(), 0.5};
  EXPECT_TRUE(ThrowsInvalid([&] { (void)loglog_slope(x, short_y, 0.95); },
                            {"loglog_slope", "same size", "3", "2"}));
  EXPECT_TRUE(ThrowsInvalid([&] { (void)loglog_slope(short_y, short_y, 0.95); }, {"at least 3"}));
  EXPECT_TRUE(ThrowsInvalid([&] { (void)loglog_slope(x, negative, 0.95); }, {"y[1]", "-0.7"}));
  EXPECT_TRUE(ThrowsInvalid([&] { (void)loglog_slope(equal_x, y, 0.95); }, {"all equal"}));
  EXPECT_TRUE(ThrowsInvalid([&] { (void)loglog_slope(x, with_nan, 0.95); }, {"y[1]", "nan"}));
  EXPECT_TRUE(ThrowsInvalid([&] { (void)loglog_slope(x, y, 0.0); }, {"confidence"}));
  EXPECT_TRUE(ThrowsInvalid([&] { (void)loglog_slope_test(x, y, -0.5, 2.0); }, {"alpha"}));
}

// Errors of a running-mean estimator at checkpoints t (in samples): e(t) = S(t) / t with S a
// sum of t unit normals, so the RMS across runs falls exactly as t^(-1/2) (times `inflate(t)`
// for a departure), and the errors of one run at different times are strongly correlated.
std::vector<std::vector<double>> running_mean_errors(cmkf::RandomStream& rng, int runs,
                                                     const std::vector<double>& t,
                                                     double extra_slope = 0.0) {
  std::vector<std::vector<double>> e(static_cast<std::size_t>(runs), std::vector<double>(t.size()));
  for (auto& run : e) {
    double S = 0.0, prev = 0.0;
    for (std::size_t c = 0; c < t.size(); ++c) {
      S += std::sqrt(t[c] - prev) * rng.normal();
      prev = t[c];
      run[c] = S / t[c] * std::pow(t[c], extra_slope);
    }
  }
  return e;
}

const std::vector<double> kCheckpoints{600, 3000, 6000, 12000, 18000, 24000, 30000, 36000};

TEST(LoglogSlopeBootstrap, FalseAlarmRateIsTheDesignedOneWhereOlsIsNot) {
  // 1000 campaigns of 200 runs under the null: the run bootstrap keeps its level (measured 59,
  // 5.9 %), while the OLS t-test over the same correlated checkpoints rejects 246 (24.6 %). This is
  // why sv_rate uses the bootstrap.
  constexpr int kCampaigns = 1000;  // ~1 s
  constexpr double kAlpha = 0.05;
  cmkf::RandomStream rng({99, 0, 0});
  int boot_rejections = 0, ols_rejections = 0;
  for (int m = 0; m < kCampaigns; ++m) {
    const auto e = running_mean_errors(rng, 200, kCheckpoints);
    const auto r = loglog_slope_bootstrap_test(kCheckpoints, e, -0.5, kAlpha,
                                               {7, static_cast<std::uint64_t>(m), 1}, 300);
    boot_rejections += r.passed ? 0 : 1;
    std::vector<double> rms(kCheckpoints.size(), 0.0);
    for (const auto& run : e)
      for (std::size_t c = 0; c < rms.size(); ++c) rms[c] += run[c] * run[c] / 200.0;
    for (double& v : rms) v = std::sqrt(v);
    ols_rejections += loglog_slope_test(kCheckpoints, rms, -0.5, kAlpha).passed ? 0 : 1;
  }
  std::printf("  alpha %.2f: run bootstrap rejects %d of %d null campaigns, OLS t-test %d\n",
              kAlpha, boot_rejections, kCampaigns, ols_rejections);
  EXPECT_TRUE(RateConsistent(boot_rejections, kCampaigns, kAlpha))
      << boot_rejections << " of " << kCampaigns;
  EXPECT_GT(ols_rejections, 2 * kCampaigns * kAlpha) << "OLS: " << ols_rejections;
}

TEST(LoglogSlopeBootstrap, DetectsASlowerDecayAndIsDeterministic) {
  cmkf::RandomStream rng({5, 0, 0});
  const auto slow = running_mean_errors(rng, 200, kCheckpoints, 0.2);  // t^-0.3
  const auto r = loglog_slope_bootstrap_test(kCheckpoints, slow, -0.5, 0.01, {1, 2, 3});
  EXPECT_FALSE(r.passed) << r.note;
  EXPECT_NEAR(r.statistic, -0.3, 0.05);
  const auto again = loglog_slope_bootstrap_test(kCheckpoints, slow, -0.5, 0.01, {1, 2, 3});
  EXPECT_EQ(r.p_value, again.p_value);
  EXPECT_EQ(r.lower, again.lower);
  EXPECT_TRUE(ThrowsInvalid(
      [&] {
        (void)loglog_slope_bootstrap_test(kCheckpoints, {{1.0, 2.0}, {1.0, 2.0}}, -0.5, 0.01,
                                          {1, 2, 3});
      },
      {"run 0 has 2 errors"}));
}

}  // namespace
}  // namespace cmkf::verification
