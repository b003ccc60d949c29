// The campaign's fast path: bit-exact random numbers and truth (so `cmkf simulate --run r`
// reproduces campaign run r), and the per-axis 3-state filters and estimators against the
// 6-state AdaptiveKalmanFilter<6, 4, 2> to rounding.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "cmkf/det_math.hpp"
#include "cmkf/montecarlo/campaign.hpp"
#include "cmkf/normal_stream.hpp"
#include "cmkf/random.hpp"
#include "cmkf/simulator.hpp"

namespace {

using cmkf::mc::Engine;
using cmkf::mc::RunStep;

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

TEST(NormalStream, ReproducesRandomStreamBitForBit) {
  // Mixed single draws, blocks of four as the kernel consumes them and blocks of 1-16 (the
  // largest leaves the most behind at a refill), over several keys.
  std::mt19937_64 pattern(20240613);
  for (std::uint64_t run = 0; run < 20; ++run) {
    const cmkf::StreamKey key{run * 7919 + 3, run, run % 3};
    cmkf::RandomStream ref(key);
    cmkf::NormalStream fast(key);
    for (int i = 0; i < 50000; ++i) {
      if (pattern() % 5 == 0) {
        const double got = fast.normal();
        const double want = ref.normal();
        ASSERT_TRUE(same_bits(got, want))
            << "run " << run << " draw " << i << ": " << got << " vs " << want;
      } else {
        const int n = pattern() % 3 == 0 ? static_cast<int>(pattern() % 16) + 1 : 4;
        const double* got = n == 4 ? fast.take4() : fast.take(n);
        for (int j = 0; j < n; ++j) {
          const double want = ref.normal();
          ASSERT_TRUE(same_bits(got[j], want))
              << "run " << run << " block " << i << "." << j << ": " << got[j] << " vs " << want;
        }
      }
    }
  }
}

TEST(NormalStream, TakesAtMostItsCapacityAtATime) {
  cmkf::NormalStream stream({1, 2, 3});
  EXPECT_NE(stream.take(cmkf::NormalStream::kMaxTake), nullptr);
  EXPECT_THROW(stream.take(cmkf::NormalStream::kMaxTake + 1), cmkf::Error);
  EXPECT_THROW(stream.take(-1), cmkf::Error);
}

TEST(NormalStream, PolarLogIsDetLogBitForBit) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> xs{std::ldexp(1.0, -106),
                         1e-300,
                         0.70710678118654752440,
                         std::nextafter(0.70710678118654752440, 0.0),
                         std::nextafter(0.70710678118654752440, 1.0),
                         0.5,
                         0.999999999999,
                         1.0,
                         std::nextafter(1.0, 0.0)};
  for (int i = 0; i < 200000; ++i) xs.push_back(u(rng));
  for (double x : xs) {
    const double got = cmkf::detail::polar_log(x);
    const double want = cmkf::det::log(x);
    ASSERT_TRUE(same_bits(got, want)) << "x = " << x << ": " << got << " vs " << want;
  }
}

// The fast path's truth is TruthSimulator's, bit for bit, for every state and step.
TEST(SeedKernel, TruthIsTruthSimulatorsBitForBit) {
  auto s = cmkf::mc::load_scenario(
      "seed", {"truth.S_v=[3e-6,1e-6]", "truth.tau=[1800.0,5000.0]",
               "truth.R_diag=[2e-8,1e-6,1e-8,3e-6]", "truth.profile.radius=0.7"});
  for (std::uint64_t run : {0u, 5u}) {
    const auto steps = cmkf::mc::trace_run(s, 9, run, Engine::Fast, 5000);
    cmkf::seed::TruthSimulator sim(s.truth, 9, run);
    for (const RunStep& r : steps) {
      ASSERT_EQ(sim.step(), r.k);
      for (int i = 0; i < 6; ++i)
        ASSERT_TRUE(same_bits(sim.state()(i), r.truth[static_cast<std::size_t>(i)]))
            << "run " << run << " step " << r.k << " state " << i << ": "
            << r.truth[static_cast<std::size_t>(i)] << " vs " << sim.state()(i);
      sim.advance();
    }
  }
}

// |a - b| <= tol * scale, with a message that shows both values and the difference.
::testing::AssertionResult Close(const char* what, std::int64_t k, double a, double b, double tol,
                                 double scale) {
  if (std::isnan(a) && std::isnan(b)) return ::testing::AssertionSuccess();
  const double d = std::abs(a - b);
  if (d <= tol * scale) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << what << " at step " << k << ": fast " << a << ", reference " << b << ", difference "
         << d << " > " << tol * scale;
}

// The per-axis fast path equals the 6-state filter to rounding: both evaluate the same
// recursions (the 6-state matrices are block diagonal and the 36-row least-squares problem
// separates per axis), in a different order of floating-point operations. The filter recursion
// is contractive, so rounding differences stay at ~1e-13 relative; 1e-9 leaves four orders of
// margin while still catching any modelling difference (which shows at 1e-3 or more).
void expect_equivalent(const std::vector<std::string>& sets, std::int64_t steps) {
  const auto s = cmkf::mc::load_scenario("seed", sets);
  constexpr double kTol = 1e-9;
  for (std::uint64_t run : {0u, 3u}) {
    const auto fast = cmkf::mc::trace_run(s, 11, run, Engine::Fast, steps);
    const auto ref = cmkf::mc::trace_run(s, 11, run, Engine::Reference, steps);
    ASSERT_EQ(fast.size(), ref.size());
    for (std::size_t k = 0; k < fast.size(); ++k) {
      const RunStep& f = fast[k];
      const RunStep& r = ref[k];
      ASSERT_EQ(f.k, r.k);
      for (int i = 0; i < 6; ++i) {
        const auto u = static_cast<std::size_t>(i);
        ASSERT_TRUE(same_bits(f.truth[u], r.truth[u])) << "truth differs at step " << f.k;
        const double sd = std::sqrt(r.variance[u]);
        // Estimates: errors relative to the filter's own standard deviation.
        ASSERT_TRUE(Close("estimate", f.k, f.estimate[u], r.estimate[u], kTol, sd));
        ASSERT_TRUE(Close("variance", f.k, f.variance[u], r.variance[u], kTol, r.variance[u]));
      }
      ASSERT_TRUE(Close("NEES", f.k, f.nees, r.nees, kTol, std::max(1.0, r.nees)));
      if (f.k > 0) {
        ASSERT_TRUE(Close("NIS", f.k, f.nis, r.nis, kTol, std::max(1.0, r.nis)));
        for (std::size_t j = 0; j < 4; ++j) ASSERT_TRUE(Close("w", f.k, f.w[j], r.w[j], kTol, 1.0));
      }
      for (std::size_t a = 0; a < 2; ++a) {
        ASSERT_TRUE(Close("S_v in force", f.k, f.theta[a], r.theta[a], kTol, r.theta[a]));
        // Raw values pass through zero: scale by the parameter's magnitude.
        ASSERT_TRUE(Close("raw S_v", f.k, f.theta_raw[a], r.theta_raw[a], kTol, s.filter.S_v0[a]));
      }
      ASSERT_EQ(f.inadmissible_steps, r.inadmissible_steps) << "step " << f.k;
    }
  }
}

TEST(SeedKernel, FastPathEqualsSixStateFilterSeedScenario) { expect_equivalent({}, 3000); }

TEST(SeedKernel, FastPathEqualsSixStateFilterAsymmetricAxes) {
  // Different parameters per axis catch any mix-up of the lanes; a wrong filter (R, tau) and
  // the paper's Q_a form exercise the mismatch paths.
  expect_equivalent({"truth.S_v=[4e-6,0.5e-6]", "filter.S_v0=[1e-6,3e-6]",
                     "filter.tau=[1000.0,7200.0]", "filter.sigma_ss=[2e-3,0.5e-3]",
                     "filter.R_diag=[4e-8,1e-6,1e-8,9e-6]", "filter.qa_form=\"paper\""},
                    3000);
}

TEST(SeedKernel, FaultInjectionTruthIsTruthSimulatorsBitForBit) {
  // Heavy-tailed VRW (five normals per sample) and a delayed fix: the same truth, and the same
  // filter results as the 6-state path (which reads TruthSimulator's fixes).
  for (const char* delay : {"truth.fix_delay=0", "truth.fix_delay=3"}) {
    const auto s = cmkf::mc::load_scenario("seed", {"truth.vrw_shape=\"student_t4\"", delay});
    const auto steps = cmkf::mc::trace_run(s, 4, 2, Engine::Fast, 3000);
    cmkf::seed::TruthSimulator sim(s.truth, 4, 2);
    for (const RunStep& r : steps) {
      for (int i = 0; i < 6; ++i)
        ASSERT_TRUE(same_bits(sim.state()(i), r.truth[static_cast<std::size_t>(i)]))
            << delay << " step " << r.k << " state " << i;
      sim.advance();
    }
  }
  expect_equivalent({"truth.vrw_shape=\"student_t4\"", "truth.fix_delay=2"}, 2000);
}

TEST(SeedKernel, FastPathEqualsSixStateFilterFixedEstimator) {
  expect_equivalent({"filter.estimator=\"fixed\"", "filter.S_v0=[1e-6,1e-6]"}, 2000);
}

TEST(SeedKernel, FastPathEqualsSixStateFilterMlEstimator) {
  // "ml": the kernel drives cmkf::seed::SeedMlEstimator itself, so the two paths differ only
  // in the filter's operation order.
  expect_equivalent({"filter.estimator=\"ml\""}, 3000);
  expect_equivalent({"filter.estimator=\"ml\"", "truth.S_v=[4e-6,0.5e-6]",
                     "filter.S_v0=[1e-6,3e-6]", "filter.tau=[1000.0,7200.0]"},
                    2000);
}

TEST(SeedKernel, FastPathEqualsSixStateFilterBaselineEstimators) {
  // "gls", "als", "sage_husa", "vb": the kernel drives the library's estimator, as for "ml".
  for (const char* name : {"gls", "als", "sage_husa", "vb"}) {
    SCOPED_TRACE(name);
    expect_equivalent({fmt::format("filter.estimator=\"{}\"", name)}, 3000);
    expect_equivalent({fmt::format("filter.estimator=\"{}\"", name), "truth.S_v=[4e-6,0.5e-6]",
                       "filter.S_v0=[1e-6,3e-6]", "filter.tau=[1000.0,7200.0]"},
                      2000);
  }
}

TEST(SeedKernel, BaselineEstimatorsAdaptWithinTheFirstMinutes) {
  // Each baseline moves S_v away from S_v0 within 5 min and keeps it positive (the seed's
  // admissibility rule, or ALS's constraint), so the campaign measures an adaptive filter.
  // Not "sage_husa": on the seed its Q turns indefinite within the first steps (d_1 = 1/(1+b)
  // weighs the first, noisiest correction by one half), S stops being positive definite and it
  // only predicts from then on (SageHusa.SeedScenarioMeasured counts it), so its S_v stays at
  // S_v0: its divergence is what the comparison shows.
  for (const char* name : {"gls", "als", "vb"}) {
    const auto s = cmkf::mc::load_scenario("seed", {fmt::format("filter.estimator=\"{}\"", name)});
    const auto steps = cmkf::mc::trace_run(s, 5, 0, Engine::Fast, 3000);
    for (const RunStep& r : steps)
      for (std::size_t a = 0; a < 2; ++a) ASSERT_GT(r.theta[a], 0.0) << name << " step " << r.k;
    for (std::size_t a = 0; a < 2; ++a) EXPECT_NE(steps.back().theta[a], s.filter.S_v0[a]) << name;
  }
}

TEST(SeedKernel, MlEstimatorMovesTowardTheTruthAndStaysPositive) {
  // From S_v0 = 2 x truth, after 20 min the ML estimate of every lane is within 30% of the
  // truth (its CRB relative sd there is 0.032 per axis, so this fails only for a broken
  // estimator) and it never leaves (0, inf).
  const auto s = cmkf::mc::load_scenario("seed", {"filter.estimator=\"ml\""});
  for (std::uint64_t run : {0u, 1u, 2u}) {
    const auto steps = cmkf::mc::trace_run(s, 5, run, Engine::Fast, 12000);
    for (const RunStep& r : steps)
      for (std::size_t a = 0; a < 2; ++a) ASSERT_GT(r.theta[a], 0.0) << "step " << r.k;
    for (std::size_t a = 0; a < 2; ++a)
      EXPECT_NEAR(steps.back().theta[a] / s.truth.S_v[a], 1.0, 0.3) << "run " << run;
  }
}

TEST(SeedKernel, InadmissibleStepsOccurAndAreCountedJointly) {
  // Early raw estimates are noisy and often negative on one axis: the joint rule must have
  // refused some pairs in the first minute, and the S_v in force must then stay unchanged.
  const auto s = cmkf::mc::load_scenario("seed");
  const auto steps = cmkf::mc::trace_run(s, 1, 0, Engine::Fast, 600);
  ASSERT_GT(steps.back().inadmissible_steps, 0);
  for (std::size_t k = 1; k < steps.size(); ++k) {
    const bool refused = steps[k].inadmissible_steps > steps[k - 1].inadmissible_steps;
    if (refused) {
      EXPECT_EQ(steps[k].theta, steps[k - 1].theta) << "step " << k;
      EXPECT_FALSE(steps[k].theta_raw[0] > 0.0 && steps[k].theta_raw[1] > 0.0);
    } else if (k >= 2) {
      EXPECT_EQ(steps[k].theta, steps[k].theta_raw) << "step " << k;
    }
  }
}

}  // namespace
