// Innovation whiteness: white sequences pass, coloured ones fail, the null distributions hold
// their level, and the streaming path equals the batch one.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <boost/math/distributions/beta.hpp>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "cmkf/verification/statistics.hpp"
#include "cmkf/verification/whiteness.hpp"
#include "test_support.hpp"

namespace cmkf::verification {
namespace {

using testing::RateConsistent;
using testing::ThrowsInvalid;

// N runs of K steps of m-component innovations; component c is a stationary Gaussian AR(1)
// with coefficient phi (0: white) and standard deviation scales[c].
std::vector<Eigen::MatrixXd> simulate(std::mt19937_64& rng, int runs, int steps,
                                      const std::vector<double>& scales, double phi) {
  std::normal_distribution<double> normal(0.0, 1.0);
  const auto m = static_cast<Eigen::Index>(scales.size());
  const double drive = std::sqrt(1.0 - phi * phi);
  std::vector<Eigen::MatrixXd> out;
  for (int i = 0; i < runs; ++i) {
    Eigen::MatrixXd nu(steps, m);
    for (Eigen::Index c = 0; c < m; ++c) {
      double state = normal(rng);
      for (Eigen::Index t = 0; t < steps; ++t) {
        nu(t, c) = scales[static_cast<std::size_t>(c)] * state;
        state = phi * state + drive * normal(rng);
      }
    }
    out.push_back(std::move(nu));
  }
  return out;
}

WhitenessOptions options_with(int max_lag, std::vector<int> steps) {
  WhitenessOptions o;
  o.max_lag = max_lag;
  o.ensemble_steps = std::move(steps);
  return o;
}

TEST(InnovationWhiteness, WhiteSequencePasses) {
  std::mt19937_64 rng(2024);
  constexpr int kRuns = 20;
  constexpr int kSteps = 500;
  const auto runs = simulate(rng, kRuns, kSteps, {1.0, 2.0}, 0.0);
  const WhitenessResult r = innovation_whiteness(runs, options_with(5, {100, 250, 400}));
  EXPECT_TRUE(r.passed) << r.message;
  EXPECT_EQ(r.ensemble.size(), 15U);
  EXPECT_EQ(r.time_average.size(), 10U);
  EXPECT_EQ(r.family.tests, 25U);
  EXPECT_EQ(r.min_steps, kSteps);
  for (const WhitenessEntry& e : r.time_average) {
    // Null sd sqrt((K - j)/K^2 / N), exactly as documented.
    EXPECT_DOUBLE_EQ(e.sigma, std::sqrt((kSteps - e.lag) / (1.0 * kSteps * kSteps) / kRuns));
  }
}

TEST(InnovationWhiteness, ArOneSequenceFails) {
  std::mt19937_64 rng(2025);
  constexpr int kRuns = 50;
  constexpr int kSteps = 500;
  constexpr double kPhi = 0.5;
  const auto runs = simulate(rng, kRuns, kSteps, {1.0, 2.0}, kPhi);
  const WhitenessResult r = innovation_whiteness(runs, options_with(3, {100, 250, 400}));
  EXPECT_FALSE(r.passed) << r.message;
  // The run-averaged lag-j autocorrelation estimates phi^j; Bartlett's variance of r(1) for an
  // AR(1) is (1 - phi^2)/K per run, averaged over N runs; 5 sd tolerance (the O(1/K) bias of
  // the estimator is ten times smaller).
  const double sd = std::sqrt((1.0 - kPhi * kPhi) / (kSteps * kRuns));
  for (const WhitenessEntry& e : r.time_average) {
    if (e.lag == 1) {
      EXPECT_NEAR(e.value, kPhi, 5.0 * sd) << "component " << e.component;
      EXPECT_FALSE(e.passed);
    }
  }
  // The ensemble statistic at lag 1 is a correlation estimated from 50 runs: near 0.5 with sd
  // about (1 - 0.25)/sqrt(N m) = 0.075, i.e. 5 null sigmas (1/sqrt(N m) = 0.1) from zero, so it
  // is rejected even after Holm's adjustment over the 15 entries.
  for (std::size_t i = 0; i < r.ensemble.size(); ++i) {
    const WhitenessEntry& e = r.ensemble[i];
    if (e.lag == 1) {
      EXPECT_GT(e.value, e.upper) << "step " << e.step;
      EXPECT_TRUE(r.family.rejected[i]) << "step " << e.step;
    }
  }
}

// Rejection counts of one ensemble and one time-average entry at lag 1, and of the family.
struct NullCounts {
  std::int64_t ensemble = 0;
  std::int64_t time_average = 0;
  std::int64_t family = 0;
};

NullCounts null_rejections(std::uint64_t seed, int trials, int runs, int steps,
                           const std::vector<double>& scales) {
  std::mt19937_64 rng(seed);
  const WhitenessOptions options = options_with(2, {40});
  NullCounts counts;
  for (int t = 0; t < trials; ++t) {
    const WhitenessResult r =
        innovation_whiteness(simulate(rng, runs, steps, scales, 0.0), options);
    counts.ensemble += r.ensemble[0].passed ? 0 : 1;          // step 40, lag 1
    counts.time_average += r.time_average[0].passed ? 0 : 1;  // lag 1, component 0
    counts.family += r.passed ? 0 : 1;
  }
  return counts;
}

TEST(InnovationWhiteness, ScalarFalseAlarmRates) {
  // Scalar innovations: rho(k, k+1) is the cosine between two independent isotropic vectors of
  // R^N, so rho^2 ~ Beta(1/2, (N-1)/2) exactly and the test's exact false-alarm rate is
  // P(rho^2 > z^2 / N), a little below alpha because rho is bounded. The time-average entry
  // averages 20 nearly normal r(1) and is close to alpha.
  constexpr int kTrials = 1000;
  constexpr int kRuns = 20;
  const NullCounts c = null_rejections(501, kTrials, kRuns, 100, {1.0});
  const double z = 1.959963984540054;
  const double exact = boost::math::cdf(boost::math::complement(
      boost::math::beta_distribution<double>(0.5, (kRuns - 1) / 2.0), z * z / kRuns));
  EXPECT_TRUE(RateConsistent(c.ensemble, kTrials, exact));
  EXPECT_TRUE(RateConsistent(c.time_average, kTrials, 0.05));
  // The family (2 ensemble + 2 time-average entries, Holm) stays at or below its level.
  EXPECT_LE(clopper_pearson(c.family, kTrials, testing::kRateConfidence).lower, 0.05);
}

TEST(InnovationWhiteness, VectorFalseAlarmRateWithUnequalScales) {
  // Two components with standard deviations 1 and 3. The null variance of rho is then
  // tr(S^2)/(N tr(S)^2) = 0.82/N, not 1/(N m) = 0.5/N: the trace-based variance must hold the
  // level where the naive 1/(N m) would give a rate near 2 (1 - Phi(1.96 sqrt(0.5/0.82))) = 0.13.
  constexpr int kTrials = 1000;
  const NullCounts c = null_rejections(502, kTrials, 20, 100, {1.0, 3.0});
  EXPECT_TRUE(RateConsistent(c.ensemble, kTrials, 0.05));
  EXPECT_TRUE(RateConsistent(c.time_average, kTrials, 0.05));
}

TEST(InnovationWhiteness, StreamingAndMergedEqualBatch) {
  std::mt19937_64 rng(77);
  const auto runs = simulate(rng, 9, 120, {1.0, 0.5, 2.0}, 0.2);
  const WhitenessOptions options = options_with(4, {10, 60, 10});  // duplicates are merged
  const WhitenessResult batch = innovation_whiteness(runs, options);

  WhitenessAccumulator whole(3, options);
  WhitenessAccumulator first(3, options);
  WhitenessAccumulator second(3, options);
  for (std::size_t i = 0; i < runs.size(); ++i) {
    RunWhitenessAccumulator run(3, options);
    for (Eigen::Index t = 0; t < runs[i].rows(); ++t) {
      run.add(runs[i].row(t).transpose());
    }
    EXPECT_EQ(run.steps(), 120);
    whole.add_run(run);
    (i < 4 ? first : second).add_run(run);
  }
  first.merge(second);
  EXPECT_EQ(first.runs(), 9);
  const WhitenessResult streamed = whole.result();
  const WhitenessResult merged = first.result();
  ASSERT_EQ(batch.ensemble.size(), 8U);
  ASSERT_EQ(streamed.ensemble.size(), batch.ensemble.size());
  ASSERT_EQ(merged.time_average.size(), batch.time_average.size());
  for (std::size_t i = 0; i < batch.ensemble.size(); ++i) {
    // Same additions in the same order: bit-identical.
    EXPECT_EQ(streamed.ensemble[i].value, batch.ensemble[i].value);
    // Merging re-associates the sums over runs: equal to rounding (9 terms of size <= 1).
    EXPECT_NEAR(merged.ensemble[i].value, batch.ensemble[i].value, 64 * 9 * 1.1e-16);
    EXPECT_NEAR(merged.ensemble[i].sigma, batch.ensemble[i].sigma, 64 * 9 * 1.1e-16);
  }
  for (std::size_t i = 0; i < batch.time_average.size(); ++i) {
    EXPECT_EQ(streamed.time_average[i].value, batch.time_average[i].value);
    EXPECT_NEAR(merged.time_average[i].value, batch.time_average[i].value, 64 * 9 * 1.1e-16);
  }
  EXPECT_EQ(merged.passed, batch.passed);
}

TEST(InnovationWhiteness, RunsOfDifferentLengths) {
  std::mt19937_64 rng(78);
  std::vector<Eigen::MatrixXd> runs;
  const std::vector<int> lengths{300, 500, 800};
  for (const int k : lengths) {
    runs.push_back(simulate(rng, 1, k, {1.0}, 0.0).front());
  }
  const WhitenessResult r = innovation_whiteness(runs, options_with(2, {}));
  EXPECT_EQ(r.min_steps, 300);
  EXPECT_TRUE(r.ensemble.empty());
  for (const WhitenessEntry& e : r.time_average) {
    double var = 0.0;
    for (const int k : lengths) {
      var += (k - e.lag) / (1.0 * k * k);
    }
    EXPECT_DOUBLE_EQ(e.sigma, std::sqrt(var) / 3.0);
  }
}

TEST(InnovationWhiteness, BadArgumentsThrowWithMessage) {
  std::mt19937_64 rng(79);
  const auto runs = simulate(rng, 3, 50, {1.0, 1.0}, 0.0);
  const std::vector<Eigen::MatrixXd> none;
  EXPECT_TRUE(ThrowsInvalid([&] { (void)innovation_whiteness(none, WhitenessOptions{}); },
                            {"innovation_whiteness", "empty"}));
  EXPECT_TRUE(ThrowsInvalid([&] { (void)innovation_whiteness(runs, options_with(0, {})); },
                            {"max_lag", "0"}));
  EXPECT_TRUE(ThrowsInvalid([&] { (void)innovation_whiteness(runs, options_with(2, {-4})); },
                            {"ensemble_steps", "-4"}));
  EXPECT_TRUE(ThrowsInvalid([&] { (void)innovation_whiteness(runs, options_with(5, {45})); },
                            {"runs[0]", "50", "51"}));
  WhitenessOptions bad_alpha;
  bad_alpha.family_alpha = 1.0;
  EXPECT_TRUE(
      ThrowsInvalid([&] { (void)innovation_whiteness(runs, bad_alpha); }, {"family_alpha", "1"}));
  auto mixed = runs;
  mixed[1] = Eigen::MatrixXd::Ones(50, 3);
  EXPECT_TRUE(ThrowsInvalid([&] { (void)innovation_whiteness(mixed, WhitenessOptions{}); },
                            {"runs[1]", "3 columns"}));
  auto with_nan = runs;
  with_nan[2](7, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(ThrowsInvalid([&] { (void)innovation_whiteness(with_nan, WhitenessOptions{}); },
                            {"runs[2]", "non-finite"}));
  auto zero_component = runs;
  zero_component[0].col(1).setZero();
  EXPECT_TRUE(ThrowsInvalid([&] { (void)innovation_whiteness(zero_component, WhitenessOptions{}); },
                            {"component 1", "zero"}));
  const std::vector<Eigen::MatrixXd> single{runs[0]};
  EXPECT_TRUE(ThrowsInvalid([&] { (void)innovation_whiteness(single, options_with(2, {5})); },
                            {"at least 2 runs", "1"}));
  WhitenessAccumulator a(2, options_with(2, {5}));
  WhitenessAccumulator b(2, options_with(2, {9}));
  EXPECT_TRUE(ThrowsInvalid([&] { a.merge(b); }, {"merge", "ensemble steps"}));
  EXPECT_TRUE(ThrowsInvalid([&] { (void)a.result(); }, {"no run"}));
  RunWhitenessAccumulator run(2, options_with(2, {5}));
  EXPECT_TRUE(ThrowsInvalid([&] { run.add(Eigen::Vector3d::Ones()); }, {"3", "2"}));
  run.add(Eigen::Vector2d::Ones());
  EXPECT_TRUE(ThrowsInvalid([&] { a.add_run(run); }, {"add_run", "1 steps", "8"}));
  EXPECT_TRUE(ThrowsInvalid([&] { RunWhitenessAccumulator bad(0, WhitenessOptions{}); },
                            {"components", "0"}));
}

}  // namespace
}  // namespace cmkf::verification
