// Clopper-Pearson intervals, exceedance probabilities, Holm's procedure and the range of its
// family-wise alpha (alpha.hpp).
#include <gtest/gtest.h>

#include <boost/math/distributions/binomial.hpp>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "cmkf/constants.hpp"
#include "cmkf/verification/statistics.hpp"
#include "test_support.hpp"

namespace cmkf::verification {
namespace {

using testing::RateConsistent;
using testing::ThrowsInvalid;

// Published interval ends are rounded to 4 decimals: within 5e-5 of the exact value.
constexpr double kFourDecimals = 5e-5;

TEST(ClopperPearson, KnownValues) {
  const Interval zero = clopper_pearson(0, 10, 0.95);
  EXPECT_EQ(zero.lower, 0.0);
  EXPECT_NEAR(zero.upper, 0.3085, kFourDecimals);
  const Interval half = clopper_pearson(5, 10, 0.95);
  EXPECT_NEAR(half.lower, 0.1871, kFourDecimals);
  EXPECT_NEAR(half.upper, 0.8129, kFourDecimals);
  EXPECT_EQ(half.estimate, 0.5);
  const Interval all = clopper_pearson(10, 10, 0.95);
  EXPECT_NEAR(all.lower, 0.6915, kFourDecimals);
  EXPECT_EQ(all.upper, 1.0);
}

TEST(ClopperPearson, ClosedFormAtTheEnds) {
  // x = 0: upper = 1 - (a/2)^(1/n); x = n: lower = (a/2)^(1/n), a = 1 - confidence.
  for (const std::int64_t n : {1, 7, 100, 5000}) {
    const double tail = 0.005;  // confidence 0.99
    const double end = std::pow(tail, 1.0 / static_cast<double>(n));
    EXPECT_NEAR(clopper_pearson(0, n, 0.99).upper, 1.0 - end, 1e-12) << n;
    EXPECT_NEAR(clopper_pearson(n, n, 0.99).lower, end, 1e-12) << n;
  }
}

TEST(ClopperPearson, ExactCoverageAtLeastConfidence) {
  // Coverage P_p(p in CI(X)) summed exactly over the binomial distribution, for several p: the
  // defining property of the exact interval (and it is conservative, so not far above 1-a).
  constexpr std::int64_t kTrials = 40;
  constexpr double kConfidence = 0.9;
  std::vector<Interval> intervals;
  for (std::int64_t x = 0; x <= kTrials; ++x) {
    intervals.push_back(clopper_pearson(x, kTrials, kConfidence));
  }
  for (const double p : {0.01, 0.1, 0.25, 0.5, 0.77, 0.97}) {
    const boost::math::binomial_distribution<double> b(kTrials, p);
    double coverage = 0.0;
    for (std::int64_t x = 0; x <= kTrials; ++x) {
      if (intervals[static_cast<std::size_t>(x)].contains(p)) {
        coverage += boost::math::pdf(b, static_cast<double>(x));
      }
    }
    EXPECT_GE(coverage, kConfidence - 1e-12) << "p = " << p;
  }
}

TEST(ExceedanceProbability, CountsAndIntervals) {
  // |x - 1| > 0.5 for 3 of 10 samples.
  const std::vector<double> x{1.0, 1.6, 0.2, 1.1, 0.9, 1.5, 1.49, 2.0, 0.51, 1.0};
  const TestResult info = exceedance_probability(x, 1.0, 0.5, 0.95);
  const Interval cp = clopper_pearson(3, 10, 0.95);
  EXPECT_EQ(info.statistic, 0.3);
  EXPECT_EQ(info.lower, cp.lower);
  EXPECT_EQ(info.upper, cp.upper);
  EXPECT_TRUE(info.passed);
  EXPECT_EQ(info.p_value, 1.0);
  // Demonstrating P < 0.9 succeeds, P < 0.5 does not (upper end 0.65), and the binomial p-value
  // agrees with the interval: pass iff P(X <= 3 | p0) <= (1 - confidence)/2.
  for (const double p0 : {0.9, 0.7, 0.66, 0.6, 0.5}) {
    const TestResult r = exceedance_probability(x, 1.0, 0.5, 0.95, p0);
    EXPECT_EQ(r.passed, cp.upper <= p0) << p0;
    EXPECT_EQ(r.passed, r.p_value <= 0.025) << p0 << ": " << r.note;
  }
}

// --- Holm ------------------------------------------------------------------------------------

TEST(Holm, WorkedExample) {
  // Holm (1979) as usually illustrated: p = (0.01, 0.04, 0.03, 0.005), alpha = 0.05.
  // Sorted 0.005 <= 0.05/4 reject; 0.01 <= 0.05/3 reject; 0.03 > 0.05/2 stop.
  const std::vector<double> p{0.01, 0.04, 0.03, 0.005};
  const std::vector<bool> expected{true, false, false, true};
  EXPECT_EQ(holm_reject(p, 0.05), expected);
  const FamilyResult f = holm_family(p, 0.05);
  EXPECT_EQ(f.rejected, expected);
  EXPECT_EQ(f.rejections, 2U);
  EXPECT_FALSE(f.passed);
  // Adjusted: 4 x 0.005 = 0.02, 3 x 0.01 = 0.03, max(0.03, 2 x 0.03) = 0.06, max(0.06, 0.04).
  const std::vector<double> adjusted{0.03, 0.06, 0.06, 0.02};
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_NEAR(f.adjusted_p[i], adjusted[i], 1e-15) << i;
  }
  EXPECT_EQ(f.fwer_bound, 0.05);
  EXPECT_NEAR(f.unadjusted_fwer_union_bound, 0.2, 1e-15);
  EXPECT_NEAR(f.unadjusted_fwer_independent, 1.0 - std::pow(0.95, 4), 1e-15);
}

TEST(Holm, RejectsMoreThanBonferroniWhenAllSmall) {
  // All four below alpha/1..alpha/4 in step-down order: Holm rejects all, Bonferroni
  // (threshold 0.0125) only the first.
  const std::vector<double> p{0.012, 0.024, 0.013, 0.04};
  EXPECT_EQ(holm_reject(p, 0.05), (std::vector<bool>{true, true, true, true}));
  const std::vector<double> none{0.2, 1.0, 0.5};
  EXPECT_TRUE(holm_family(none, 0.05).passed);
}

TEST(Holm, FamilyWiseRateUnderGlobalNull) {
  // With all nulls true and independent uniform p-values, Holm rejects anything iff
  // min p <= alpha/m, so its family-wise rate is exactly 1 - (1 - alpha/m)^m.
  std::mt19937_64 rng(8080);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  constexpr int kTests = 10;
  constexpr int kTrials = 2000;
  constexpr double kAlpha = 0.1;
  std::vector<double> p(kTests);
  const std::int64_t any = testing::count_rejected(kTrials, [&] {
    testing::draw_into(p, uniform, rng);
    return !holm_family(p, kAlpha).passed;
  });
  EXPECT_TRUE(RateConsistent(any, kTrials, 1.0 - std::pow(1.0 - kAlpha / kTests, kTests)));
}

TEST(Holm, FromTestResultsNamesTheRejected) {
  std::vector<TestResult> tests(3);
  tests[0].name = "NEES step 10";
  tests[0].p_value = 0.5;
  tests[1].name = "NIS step 10";
  tests[1].p_value = 1e-6;
  tests[2].name = "whiteness lag 1";
  tests[2].p_value = 0.03;  // 2 x 0.03 > 0.05: kept
  const FamilyResult f = holm_family(tests, 0.05);
  EXPECT_EQ(f.rejected, (std::vector<bool>{false, true, false}));
  EXPECT_NE(f.message.find("NIS step 10"), std::string::npos) << f.message;
}

TEST(IntervalPreconditions, BadArgumentsThrowWithMessage) {
  EXPECT_TRUE(
      ThrowsInvalid([] { (void)clopper_pearson(0, 0, 0.95); }, {"clopper_pearson", "trials", "0"}));
  EXPECT_TRUE(ThrowsInvalid([] { (void)clopper_pearson(11, 10, 0.95); }, {"successes", "11"}));
  EXPECT_TRUE(ThrowsInvalid([] { (void)clopper_pearson(-1, 10, 0.95); }, {"successes", "-1"}));
  EXPECT_TRUE(ThrowsInvalid([] { (void)clopper_pearson(1, 10, 1.0); }, {"confidence", "1"}));
  EXPECT_TRUE(ThrowsInvalid([] { (void)clopper_pearson(1, 10, kNaN); }, {"confidence", "nan"}));
  const std::vector<double> empty;
  const std::vector<double> bad{0.1, 1.5};
  const std::vector<double> with_nan{0.1, kNaN};
  EXPECT_TRUE(ThrowsInvalid([&] { (void)holm_reject(empty, 0.05); }, {"holm_reject", "empty"}));
  EXPECT_TRUE(ThrowsInvalid([&] { (void)holm_reject(bad, 0.05); }, {"p_values[1]", "1.5"}));
  EXPECT_TRUE(ThrowsInvalid([&] { (void)holm_family(with_nan, 0.05); }, {"p_values[1]", "nan"}));
  EXPECT_TRUE(ThrowsInvalid([] { (void)holm_reject(std::vector<double>{0.1}, 0.0); },
                            {"alpha_family", "0"}));
  const std::vector<double> x{1.0, 2.0};
  EXPECT_TRUE(ThrowsInvalid([&] { (void)exceedance_probability(empty, 0.0, 1.0, 0.95); },
                            {"exceedance_probability", "samples"}));
  EXPECT_TRUE(
      ThrowsInvalid([&] { (void)exceedance_probability(x, 0.0, -1.0, 0.95); }, {"epsilon", "-1"}));
  EXPECT_TRUE(
      ThrowsInvalid([&] { (void)exceedance_probability(x, kNaN, 1.0, 0.95); }, {"truth", "nan"}));
  EXPECT_TRUE(ThrowsInvalid([&] { (void)exceedance_probability(x, 0.0, 1.0, 0.95, 0.0); },
                            {"max_probability", "0"}));
}

// The one range of a family-wise alpha (alpha.hpp): [1e-12, 0.5). Below it Holm's per-check
// levels alpha / m made `verify --alpha 1e-17` stop with an internal error (the bootstrap's
// confidence 1 - alpha / m rounded to 1), `plan --alpha 1e-300` too (Student's t quantile
// overflowed), and at 5e-324 alpha / m is 0.
TEST(FamilyAlpha, OneRangeWithItsReason) {
  for (const double ok : {kMinAlpha, 1e-9, 0.01, 0.05, 0.4999})
    EXPECT_EQ(alpha_problem("--alpha", ok), "") << ok;
  for (const double bad : {0.0, -0.01, 0.5, 1.0, kNaN, std::numeric_limits<double>::infinity()}) {
    const std::string why = alpha_problem("--alpha", bad);
    EXPECT_EQ(why.rfind("--alpha must be in [1e-12, 0.5), got ", 0), 0U) << why;
  }
  for (const double tiny : {9.99e-13, 1e-17, 1e-300, 5e-324}) {
    const std::string why = alpha_problem("alpha_family", tiny);
    EXPECT_EQ(why.rfind("alpha_family must be in [1e-12, 0.5), got ", 0), 0U) << why;
    EXPECT_NE(why.find("Holm's per-check levels alpha / m"), std::string::npos) << why;
  }
}

// At the bound, with a family of 1e4 checks (the seed's has 52), every kind of check still
// forms its region: finite quantiles, a confidence below 1.
TEST(FamilyAlpha, TheChecksWorkAtTheSmallestPerCheckLevel) {
  const double each = kMinAlpha / 1e4;
  ASSERT_LT(1.0 - each, 1.0);
  std::mt19937_64 gen(7);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<double> x(20);
  for (auto& v : x) v = normal(gen);
  const TestResult t = mean_test(x, 0.0, each);
  EXPECT_TRUE(std::isfinite(t.lower) && std::isfinite(t.upper)) << t.lower << " " << t.upper;
  const TestResult z = mean_known_variance_test(x, 0.0, 1.0, each);
  EXPECT_TRUE(std::isfinite(z.lower) && std::isfinite(z.upper));
  const ChiSquareRegion r = chi2_average_region(2, 1, each);
  EXPECT_TRUE(std::isfinite(r.lower) && std::isfinite(r.upper) && r.upper > r.lower);
  EXPECT_GT(t_test_detection(1.0, 2, each), 0.0);
  const std::vector<double> times{1.0, 2.0, 4.0, 8.0};
  std::vector<std::vector<double>> errors(5, std::vector<double>(times.size()));
  for (auto& run : errors)
    for (std::size_t c = 0; c < times.size(); ++c)
      run[c] = std::exp(normal(gen) * 0.1) / std::sqrt(times[c]);
  const TestResult b = loglog_slope_bootstrap_test(times, errors, -0.5, each, StreamKey{1, 2, 3});
  EXPECT_TRUE(std::isfinite(b.lower) && std::isfinite(b.upper));
}

}  // namespace
}  // namespace cmkf::verification
