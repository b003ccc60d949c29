// The "sage_husa" baseline: what it converges to on a model where the theory says where
// (scalar random walk: the only Q with E[nu^2] = S is the truth), its loss of definiteness
// counted and never hidden, and its behaviour on the seed scenario (measured, printed).
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "cmkf/sage_husa_estimator.hpp"
#include "cmkf/seed_model.hpp"
#include "cmkf/simulator.hpp"
#include "lti_fixtures.hpp"
#include "seed_run_test_util.hpp"
#include "test_helpers.hpp"

namespace {

using cmkf::MatrixX;
using cmkf::VectorX;
using DynSh = cmkf::SageHusaEstimator<cmkf::Dynamic, cmkf::Dynamic, cmkf::Dynamic>;

cmkf::DynamicModel random_walk() {
  const MatrixX one = MatrixX::Ones(1, 1);
  return {one, MatrixX::Zero(1, 1), one, MatrixX::Zero(1, 1), {one}, one};
}

// Scalar random walk x+ = x + w, z = x + v, Var(w) = theta = 1, Var(v) = 1. (SH2) moves Q by
// d K (nu^2 - S) K, whose mean vanishes only where the filter's S equals the actual
// innovation variance, i.e. at the truth; the fading window adds noise and a small
// nonlinearity bias. Measured time averages over steps 10^4..10^5 of four records: within
// 1% of the truth for b = 0.99 and 0.999 from starts at 0.5 and 2 (the spread between
// records is ~2%); the test allows 5% on the mean of the four.
TEST(SageHusa, ConvergesToTheTruthOnScalarRandomWalk) {
  const auto model = random_walk();
  const MatrixX one = MatrixX::Ones(1, 1);
  for (double b : {0.99, 0.999})
    for (double t0 : {0.5, 2.0}) {
      double mean = 0.0;
      for (std::uint64_t seed = 1; seed <= 4; ++seed) {
        const auto rec = cmkf::testing::simulate(model, one, 100000, 70 + seed);
        cmkf::SageHusaOptions o;
        o.fading = b;
        DynSh est(model, VectorX::Constant(1, t0), one, one, o);
        est.start(rec.z[0]);
        double avg = 0.0;
        int count = 0;
        for (std::size_t k = 1; k < rec.z.size(); ++k) {
          est.update(rec.u[k - 1], rec.z[k]);
          if (k > 10000) {
            avg += est.estimate().theta_latest(0);
            ++count;
          }
        }
        EXPECT_EQ(est.filter_failures(), 0);
        mean += avg / count / 4.0;
      }
      std::cout << "  sage_husa b " << b << " start " << t0 << ": time-average theta " << mean
                << " (truth 1)\n";
      EXPECT_NEAR(mean, 1.0, 0.05) << "b " << b << " start " << t0;
    }
}

// Small true noise (theta = 0.1, R = 1): the rank-one corrections drive Q negative; the
// estimator reports it: raw theta_latest stays raw, refusals and indefinite steps are
// counted, the theta in force is always admissible, and once S is not positive definite the
// filter only predicts (counted: it does not recover, Q is kept).
TEST(SageHusa, LossOfDefinitenessIsCountedNotHidden) {
  const auto model = random_walk();
  const MatrixX one = MatrixX::Ones(1, 1);
  const auto rec = cmkf::testing::simulate(model, 0.1 * one, 20000, 7);
  DynSh est(model, VectorX::Constant(1, 0.05), one, one);
  est.start(rec.z[0]);
  std::int64_t refused = 0, indefinite = 0;
  for (std::size_t k = 1; k < rec.z.size(); ++k) {
    const auto failures = est.filter_failures();
    est.update(rec.u[k - 1], rec.z[k]);
    const auto& e = est.estimate();
    if (est.filter_failures() > failures) continue;  // prediction only: nothing new published
    const bool ok = e.theta_latest(0) > 0.0;
    EXPECT_EQ(e.admissible, ok);
    if (!ok) ++refused;
    if (est.Q_estimate()(0, 0) < 0.0) ++indefinite;
    EXPECT_GT(e.theta(0), 0.0);
    EXPECT_DOUBLE_EQ(e.theta_latest(0), est.Q_estimate()(0, 0));  // projection is exact here
  }
  EXPECT_EQ(est.estimate().inadmissible_steps, refused);
  EXPECT_EQ(est.indefinite_steps(), indefinite);
  EXPECT_GT(indefinite, 0);
  std::cout << "  sage_husa theta 0.1: " << indefinite << " indefinite steps, "
            << est.filter_failures() << " prediction-only steps of 20000\n";
}

// The seed scenario (10 min, b = 0.99, the seed's initial state from z_0): measured and
// printed, with the bookkeeping checked. (Measured: the first corrections, of the size of P,
// dwarf Q ~ 1e-10 and turn it indefinite within a few steps; S then loses definiteness and the
// filter only predicts for the rest of the run.)
TEST(SageHusa, SeedScenarioMeasured) {
  const int steps = 6000;
  const auto est =
      cmkf::testing::own_filter_on_seed_scenario<cmkf::SageHusaEstimator<6, 4, 2>>(steps);
  const auto& e = est.estimate();
  std::cout << "  sage_husa seed 10 min: theta_latest " << e.theta_latest.transpose()
            << ", refused " << e.inadmissible_steps << ", indefinite " << est.indefinite_steps()
            << ", prediction-only " << est.filter_failures() << " of " << steps << "\n";
}

}  // namespace
