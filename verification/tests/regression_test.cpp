// Log-log slope fits: the convergence-rate check.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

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

}  // namespace
}  // namespace cmkf::verification
