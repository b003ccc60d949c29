// Chi-square consistency tests, window tests under time correlation, and the sample tests.
#include <gtest/gtest.h>

#include <boost/math/distributions/chi_squared.hpp>

#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include "cmkf/constants.hpp"
#include "cmkf/verification/statistics.hpp"
#include "test_support.hpp"

namespace cmkf::verification {
namespace {

using testing::count_rejected;
using testing::draw_into;
using testing::mean_of_draws;
using testing::RateAbove;
using testing::RateConsistent;
using testing::ThrowsInvalid;

// Boost's chi-square quantiles are accurate to a few ulp; 1e-12 relative leaves a wide margin
// yet would catch any formula slip.
constexpr double kQuantileRelTol = 1e-12;

double mean_of(const std::vector<double>& v) {
  double s = 0.0;
  for (const double x : v) {
    s += x;
  }
  return s / static_cast<double>(v.size());
}

// --- regions -----------------------------------------------------------------------------------

TEST(Chi2AverageRegion, BarShalomFiftyRunsTwoDof) {
  // Bar-Shalom et al. (2001), sec. 5.4.2: N = 50, n = 2, 95%: [1.5, 2.6], quoted to 3 decimals
  // as [1.484, 2.591]; a 3-decimal quote is within 5e-4 of the exact value.
  const ChiSquareRegion r = chi2_average_region(50, 2, 0.05);
  EXPECT_NEAR(r.lower, 1.484, 5e-4);
  EXPECT_NEAR(r.upper, 2.591, 5e-4);
  EXPECT_EQ(r.total_dof, 100.0);
  EXPECT_TRUE(r.contains(2.0));
  EXPECT_FALSE(r.contains(2.6));
}

TEST(Chi2AverageRegion, ClosedFormForOneRunTwoDof) {
  // chi2(2) has CDF 1 - exp(-x/2), so its quantile is -2 log(1 - p).
  const double alpha = 0.1;
  const ChiSquareRegion r = chi2_average_region(1, 2, alpha);
  const double lower = -2.0 * std::log1p(-alpha / 2.0);
  const double upper = -2.0 * std::log(alpha / 2.0);
  EXPECT_NEAR(r.lower, lower, kQuantileRelTol * lower);
  EXPECT_NEAR(r.upper, upper, kQuantileRelTol * upper);
}

// --- per-step Monte Carlo average
// -----------------------------------------------------------------

TEST(McAverageChi2Test, ClosedFormPValueForTwoDof) {
  // One run, 2 dof: F(x) = 1 - exp(-x/2), p = 2 min(F, 1 - F).
  for (const double x : {0.02, 1.0, 3.0, 12.0}) {
    const TestResult r = mc_average_chi2_test(x, 1, 2, 0.05);
    const double f = -std::expm1(-x / 2.0);
    const double expected = 2.0 * std::min(f, 1.0 - f);
    EXPECT_NEAR(r.p_value, expected, 1e-12 * expected + 1e-300) << "x = " << x;
    EXPECT_EQ(r.passed, r.p_value >= 0.05) << "x = " << x;
  }
}

TEST(McAverageChi2Test, SimulatedInputReproducesMeanAndDof) {
  // The input of the campaign tests: chi2(n) draws. Their mean must be n and their variance 2n,
  // each within 4 standard errors: Var(mean) = 2n/M, Var(s^2) ~ (mu4 - sigma^4)/M with the
  // central fourth moment of chi2(n), mu4 = 12 n (n + 4), and sigma^4 = 4 n^2.
  std::mt19937_64 rng(20240601);
  constexpr int kDof = 3;
  constexpr int kDraws = 200000;
  std::chi_squared_distribution<double> chi2(kDof);
  std::vector<double> x(kDraws);
  for (double& v : x) {
    v = chi2(rng);
  }
  const double m = mean_of(x);
  double ss = 0.0;
  for (const double v : x) {
    ss += (v - m) * (v - m);
  }
  const double var = ss / (kDraws - 1);
  const double mean_sd = std::sqrt(2.0 * kDof / kDraws);
  const double mu4 = 12.0 * kDof * (kDof + 4.0);
  const double var_sd = std::sqrt((mu4 - 4.0 * kDof * kDof) / kDraws);
  EXPECT_NEAR(m, kDof, 4.0 * mean_sd);
  EXPECT_NEAR(var, 2.0 * kDof, 4.0 * var_sd);
}

TEST(McAverageChi2Test, FalseAlarmRateMatchesAlpha) {
  std::mt19937_64 rng(77);
  constexpr int kRuns = 50;
  constexpr int kDof = 2;
  constexpr int kTrials = 2000;
  constexpr double kAlpha = 0.05;
  std::chi_squared_distribution<double> chi2(kDof);
  const std::int64_t rejections = count_rejected(kTrials, [&] {
    const TestResult r = mc_average_chi2_test(mean_of_draws(rng, chi2, kRuns), kRuns, kDof, kAlpha);
    EXPECT_EQ(r.passed, r.p_value >= kAlpha) << "region and p-value disagree: " << r.note;
    return !r.passed;
  });
  EXPECT_TRUE(RateConsistent(rejections, kTrials, kAlpha));
}

// Exact power of the test against a covariance mis-scaled by `scale` (NEES multiplied by it).
double exact_power(int runs, int dof, double alpha, double scale) {
  const ChiSquareRegion region = chi2_average_region(runs, dof, alpha);
  const boost::math::chi_squared_distribution<double> d(region.total_dof);
  const double n = runs;
  return boost::math::cdf(d, n * region.lower / scale) +
         boost::math::cdf(boost::math::complement(d, n * region.upper / scale));
}

// Rejection rate of the per-step test on `trials` simulated campaigns with scaled NEES.
std::int64_t rejections_scaled(std::mt19937_64& rng, int runs, int dof, double alpha, double scale,
                               int trials) {
  std::chi_squared_distribution<double> chi2(dof);
  return count_rejected(trials, [&] {
    return !mc_average_chi2_test(mean_of_draws(rng, chi2, runs, scale), runs, dof, alpha).passed;
  });
}

TEST(McAverageChi2Test, RejectsMisScaledInputWithHighProbability) {
  // 500 runs: the exact power against x1.3 exceeds 0.999, and the simulated rate agrees with it.
  std::mt19937_64 rng(1301);
  const double power = exact_power(500, 2, 0.05, 1.3);
  ASSERT_GT(power, 0.999);
  EXPECT_TRUE(RateConsistent(rejections_scaled(rng, 500, 2, 0.05, 1.3, 400), 400, power));
}

TEST(McAverageChi2Test, PowerAtFiftyRunsMatchesTheory) {
  // With 50 runs the same mis-scaling is caught only about half the time: the test's behaviour
  // under the alternative, not only under the null, matches the chi-square model.
  std::mt19937_64 rng(1302);
  const double power = exact_power(50, 2, 0.05, 1.3);
  EXPECT_TRUE(RateConsistent(rejections_scaled(rng, 50, 2, 0.05, 1.3, 1000), 1000, power));
}

// --- single-run time average ---------------------------------------------------------------------

TEST(TimeAverageChi2Test, FalseAlarmRateOnWhiteNis) {
  std::mt19937_64 rng(4242);
  constexpr int kSteps = 100;
  constexpr int kDof = 2;
  constexpr int kTrials = 1000;
  std::chi_squared_distribution<double> chi2(kDof);
  const std::int64_t rejections = count_rejected(kTrials, [&] {
    return !time_average_chi2_test(mean_of_draws(rng, chi2, kSteps), kSteps, kDof, 0.05).passed;
  });
  EXPECT_TRUE(RateConsistent(rejections, kTrials, 0.05));
}

// --- window tests under time correlation -------------------------------------------------------

// One simulated campaign family: NEES with AR(1) error components (phi = 0.9), 20 runs of 400
// steps, tested three ways over the whole window.
struct WindowRates {
  std::int64_t window = 0;     // per-run window averages, t across runs
  std::int64_t decimated = 0;  // every 40th step pooled, chi-square
  std::int64_t naive = 0;      // all steps pooled as if independent
};

constexpr int kWindowRuns = 20;
constexpr int kWindowSteps = 400;
constexpr int kWindowDof = 2;
constexpr double kNeesPhi = 0.9;
// Correlation of NEES at lag h is phi^(2h); at a stride of 40 it is 0.9^80 = 2e-4.
constexpr int kStride = 40;

WindowRates window_rejections(std::mt19937_64& rng, int trials, double scale) {
  WindowRates rates;
  std::vector<double> window_averages(kWindowRuns);
  std::vector<double> decimated;
  for (int t = 0; t < trials; ++t) {
    decimated.clear();
    double total = 0.0;
    for (int i = 0; i < kWindowRuns; ++i) {
      const std::vector<double> nees =
          testing::correlated_nees(rng, kWindowSteps, kWindowDof, kNeesPhi, scale);
      window_averages[static_cast<std::size_t>(i)] = mean_of(nees);
      total += mean_of(nees);
      for (std::size_t k = 0; k < nees.size(); k += kStride) {
        decimated.push_back(nees[k]);
      }
    }
    rates.window += window_average_test(window_averages, kWindowDof, 0.05).passed ? 0 : 1;
    rates.decimated += decimated_chi2_test(decimated, kWindowDof, 0.05).passed ? 0 : 1;
    rates.naive +=
        time_average_chi2_test(total / kWindowRuns, kWindowRuns * kWindowSteps, kWindowDof, 0.05)
                .passed
            ? 0
            : 1;
  }
  return rates;
}

TEST(WindowTests, FalseAlarmRatesUnderTimeCorrelation) {
  std::mt19937_64 rng(9001);
  constexpr int kTrials = 1000;
  const WindowRates rates = window_rejections(rng, kTrials, 1.0);
  // Valid tests hold their level although consecutive steps are correlated.
  EXPECT_TRUE(RateConsistent(rates.window, kTrials, 0.05));
  EXPECT_TRUE(RateConsistent(rates.decimated, kTrials, 0.05));
  // Pooling correlated steps as if independent understates the variance by the factor
  // (1 + phi^2)/(1 - phi^2) = 9.5, so the naive test's false-alarm rate is near
  // 2 (1 - Phi(1.96 / sqrt(9.5))) = 0.52, not 0.05: the reason the window tests exist.
  EXPECT_TRUE(RateAbove(rates.naive, kTrials, 0.3));
}

TEST(WindowTests, RejectMisScaledInput) {
  // The window-average test's power against x1.3 with 20 runs: the window average has sd
  // about 1.3 sqrt(9.5 * 2 * 2 / 400) = 0.40, the mean of 20 of them 0.09, against a shift
  // of 0.6: power above 0.99. The decimated test pools 200 nearly independent values: the
  // exact power of the chi-square test with 200 values is computed below.
  std::mt19937_64 rng(9002);
  constexpr int kTrials = 200;
  const WindowRates rates = window_rejections(rng, kTrials, 1.3);
  EXPECT_TRUE(RateAbove(rates.window, kTrials, 0.9));
  const double decimated_power =
      exact_power(kWindowRuns * kWindowSteps / kStride, kWindowDof, 0.05, 1.3);
  EXPECT_TRUE(RateConsistent(rates.decimated, kTrials, decimated_power));
}

TEST(WindowTests, DecimationShownAdequateByLagAutocorrelation) {
  // A long pilot run: the per-step NEES is strongly correlated (lag-1 correlation phi^2 = 0.81)
  // but the stride-40 subsequence is not: its lag-1 autocorrelation lies within 4/sqrt(K).
  std::mt19937_64 rng(9003);
  const std::vector<double> pilot = testing::correlated_nees(rng, 80000, kWindowDof, kNeesPhi);
  std::vector<double> thinned;
  for (std::size_t k = 0; k < pilot.size(); k += kStride) {
    thinned.push_back(pilot[k]);
  }
  const double bound = 4.0 / std::sqrt(static_cast<double>(thinned.size()));
  EXPECT_GT(lag_autocorrelation(pilot, 1), kNeesPhi * kNeesPhi - 0.05);
  EXPECT_LT(std::abs(lag_autocorrelation(thinned, 1)), bound);
}

TEST(WindowAverageTest, MatchesHandComputedT) {
  // Averages {1, 2, 3} against dof 2: mean 2, t = 0, p = 1; against dof 1 (see MeanTest).
  const std::vector<double> v{1.0, 2.0, 3.0};
  const TestResult r = window_average_test(v, 2, 0.05);
  EXPECT_EQ(r.statistic, 2.0);
  EXPECT_EQ(r.dof, 2.0);
  EXPECT_NEAR(r.p_value, 1.0, 1e-15);
  EXPECT_TRUE(r.passed);
}

// --- lag autocorrelation
// ---------------------------------------------------------------------------

TEST(LagAutocorrelation, HandComputedExample) {
  // x = 1..4: deviations -1.5 -0.5 0.5 1.5, sum of squares 5, lag-1 products 0.75-0.25+0.75.
  const std::vector<double> x{1.0, 2.0, 3.0, 4.0};
  EXPECT_DOUBLE_EQ(lag_autocorrelation(x, 0), 1.0);
  EXPECT_DOUBLE_EQ(lag_autocorrelation(x, 1), 0.25);
  EXPECT_DOUBLE_EQ(lag_autocorrelation(x, 3), (-1.5 * 1.5) / 5.0);
}

TEST(LagAutocorrelation, ArOneMatchesBartlett) {
  // AR(1) with phi = 0.5: r(1) -> 0.5 with variance (1 - phi^2)/K (Bartlett); 5 sd tolerance.
  std::mt19937_64 rng(31);
  std::normal_distribution<double> normal(0.0, 1.0);
  constexpr int kSteps = 20000;
  constexpr double kAr = 0.5;
  std::vector<double> x(kSteps);
  double state = normal(rng) / std::sqrt(1.0 - kAr * kAr);
  for (double& v : x) {
    v = state;
    state = kAr * state + normal(rng);
  }
  EXPECT_NEAR(lag_autocorrelation(x, 1), kAr, 5.0 * std::sqrt((1.0 - kAr * kAr) / kSteps));
}

// --- tests across runs of scalar samples
// ----------------------------------------------------------

TEST(MeanTest, ClosedFormWithTwoDegreesOfFreedom) {
  // {1, 2, 3} against 0: mean 2, s = 1, t = 2 sqrt(3), and for t(2) the two-sided p-value is
  // 1 - |t| / sqrt(2 + t^2).
  const std::vector<double> v{1.0, 2.0, 3.0};
  const TestResult r = mean_test(v, 0.0, 0.05);
  const double t = 2.0 * std::sqrt(3.0);
  const double p = 1.0 - t / std::sqrt(2.0 + t * t);
  EXPECT_NEAR(r.p_value, p, 1e-12);
  EXPECT_EQ(r.statistic, 2.0);
  EXPECT_TRUE(r.passed);  // p = 0.074 > 0.05
  // t_{0.975}(2) = 4.302653: region 0 -/+ 4.302653 / sqrt(3).
  EXPECT_NEAR(r.upper, 4.302652729749464 / std::sqrt(3.0), 1e-9);
  EXPECT_FALSE(mean_test(v, 0.0, 0.1).passed);  // p = 0.074 < 0.1
}

TEST(MeanTest, ZeroSpread) {
  const std::vector<double> v{3.0, 3.0, 3.0};
  EXPECT_EQ(mean_test(v, 3.0, 0.05).p_value, 1.0);
  EXPECT_TRUE(mean_test(v, 3.0, 0.05).passed);
  EXPECT_EQ(mean_test(v, 2.0, 0.05).p_value, 0.0);
  EXPECT_FALSE(mean_test(v, 2.0, 0.05).passed);
}

TEST(VarianceRatioTest, ClosedFormWithTwoDegreesOfFreedom) {
  // {1, 2, 3}: s^2 = 1; predicted 0.25: ratio 4, (N-1) s^2/sigma^2 = 8 ~ chi2(2), upper tail
  // exp(-4), two-sided p = 2 exp(-4).
  const std::vector<double> v{1.0, 2.0, 3.0};
  const TestResult r = variance_ratio_test(v, 0.25, 0.05);
  EXPECT_DOUBLE_EQ(r.statistic, 4.0);
  EXPECT_NEAR(r.p_value, 2.0 * std::exp(-4.0), 1e-12);
  EXPECT_FALSE(r.passed);
  EXPECT_TRUE(variance_ratio_test(v, 1.0, 0.05).passed);
}

// Whether `test` at level 0.05 holds its level on 2000 samples of `size` N(mean, sd^2) draws
// from the generator seeded with `seed`: its rejection rate is consistent with 0.05.
template <class Test>
::testing::AssertionResult HoldsLevelOnNormalSamples(std::uint64_t seed, double mean, double sd,
                                                     std::size_t size, Test test) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(mean, sd);
  constexpr int kTrials = 2000;
  std::vector<double> v(size);
  const std::int64_t rejections = count_rejected(kTrials, [&] {
    draw_into(v, normal, rng);
    return !test(v).passed;
  });
  return RateConsistent(rejections, kTrials, 0.05);
}

TEST(VarianceRatioTest, FalseAlarmRateOnNormalSamples) {
  EXPECT_TRUE(HoldsLevelOnNormalSamples(555, 10.0, 3.0, 10, [](const std::vector<double>& v) {
    return variance_ratio_test(v, 9.0, 0.05);
  }));
}

TEST(MeanTest, FalseAlarmRateOnNormalSamples) {
  EXPECT_TRUE(HoldsLevelOnNormalSamples(
      556, -1.0, 0.1, 8, [](const std::vector<double>& v) { return mean_test(v, -1.0, 0.05); }));
}

TEST(MeanKnownVarianceTest, ClosedFormAndFalseAlarmRate) {
  // {1, 2, 3} against 0 with variance 3: z = 2 / sqrt(3 / 3) = 2, p = erfc(2 / sqrt 2).
  const std::vector<double> v{1.0, 2.0, 3.0};
  const TestResult r = mean_known_variance_test(v, 0.0, 3.0, 0.05);
  EXPECT_NEAR(r.p_value, std::erfc(2.0 / std::sqrt(2.0)), 1e-12);
  EXPECT_FALSE(r.passed);
  EXPECT_NEAR(r.upper, 1.959963984540054, 1e-9);
  EXPECT_TRUE(std::isnan(r.dof));  // normal reference: no degrees of freedom
  EXPECT_TRUE(HoldsLevelOnNormalSamples(557, -1.0, 0.1, 8, [](const std::vector<double>& s) {
    return mean_known_variance_test(s, -1.0, 0.01, 0.05);
  }));
}

TEST(MeanKnownVarianceTest, AnExtremeRunRaisesTheStatisticInsteadOfHidingIt) {
  // 100 null runs (mean 3, sd 0.03) plus one heavy-tailed run at 3 + 3: the mean moves by 0.03,
  // 10 null standard errors, but the sample sd grows to 0.3 and the t-test passes.
  std::mt19937_64 rng(558);
  std::normal_distribution<double> normal(3.0, 0.03);
  std::vector<double> v(100);
  for (double& x : v) x = normal(rng);
  v[17] = 6.0;
  EXPECT_TRUE(mean_test(v, 3.0, 1e-4).passed);
  EXPECT_FALSE(mean_known_variance_test(v, 3.0, 0.03 * 0.03, 1e-4).passed);
}

// --- preconditions -------------------------------------------------------------------------------

TEST(ConsistencyPreconditions, BadArgumentsThrowWithMessage) {
  const std::vector<double> ok{1.0, 2.0, 3.0};
  const std::vector<double> empty;
  const std::vector<double> with_nan{1.0, kNaN, 3.0};
  const std::vector<double> negative{1.0, -2.0};
  EXPECT_TRUE(ThrowsInvalid([] { (void)chi2_average_region(0, 2, 0.05); },
                            {"chi2_average_region", "runs", "0"}));
  EXPECT_TRUE(ThrowsInvalid([] { (void)chi2_average_region(10, -1, 0.05); }, {"dof", "-1"}));
  for (const double alpha : {0.0, 1.0, -0.5, 1.5, kNaN}) {
    EXPECT_TRUE(ThrowsInvalid([&] { (void)chi2_average_region(10, 2, alpha); }, {"alpha"}))
        << alpha;
    EXPECT_TRUE(ThrowsInvalid([&] { (void)mean_test(ok, 0.0, alpha); }, {"alpha"})) << alpha;
  }
  EXPECT_TRUE(ThrowsInvalid([] { (void)mc_average_chi2_test(2.0, -3, 2, 0.05); },
                            {"mc_average_chi2_test", "runs", "-3"}));
  EXPECT_TRUE(
      ThrowsInvalid([] { (void)mc_average_chi2_test(kNaN, 3, 2, 0.05); }, {"average", "nan"}));
  EXPECT_TRUE(
      ThrowsInvalid([] { (void)mc_average_chi2_test(-1.0, 3, 2, 0.05); }, {"average", "-1"}));
  EXPECT_TRUE(ThrowsInvalid([] { (void)time_average_chi2_test(1.0, 0, 2, 0.05); },
                            {"time_average_chi2_test", "steps"}));
  EXPECT_TRUE(ThrowsInvalid([&] { (void)window_average_test(empty, 2, 0.05); },
                            {"window_average_test", "at least 2"}));
  EXPECT_TRUE(ThrowsInvalid([&] { (void)window_average_test(with_nan, 2, 0.05); }, {"[1]", "nan"}));
  EXPECT_TRUE(ThrowsInvalid([&] { (void)window_average_test(negative, 2, 0.05); }, {"[1]", "-2"}));
  EXPECT_TRUE(
      ThrowsInvalid([&] { (void)decimated_chi2_test(empty, 2, 0.05); }, {"decimated_chi2_test"}));
  EXPECT_TRUE(ThrowsInvalid([&] { (void)decimated_chi2_test(ok, 0, 0.05); }, {"dof"}));
  EXPECT_TRUE(ThrowsInvalid([&] { (void)lag_autocorrelation(ok, 3); }, {"lag", "3"}));
  EXPECT_TRUE(ThrowsInvalid([&] { (void)lag_autocorrelation(ok, -1); }, {"lag", "-1"}));
  EXPECT_TRUE(ThrowsInvalid(
      [] {
        (void)lag_autocorrelation(std::vector<double>{2.0, 2.0}, 1);
      },
      {"constant"}));
  EXPECT_TRUE(ThrowsInvalid([&] { (void)mean_test(empty, 0.0, 0.05); }, {"mean_test"}));
  EXPECT_TRUE(ThrowsInvalid([&] { (void)mean_test(ok, kNaN, 0.05); }, {"expected"}));
  EXPECT_TRUE(ThrowsInvalid([&] { (void)variance_ratio_test(ok, 0.0, 0.05); },
                            {"predicted_variance", "0"}));
  EXPECT_TRUE(ThrowsInvalid([&] { (void)variance_ratio_test(with_nan, 1.0, 0.05); },
                            {"variance_ratio_test", "nan"}));
}

}  // namespace
}  // namespace cmkf::verification
