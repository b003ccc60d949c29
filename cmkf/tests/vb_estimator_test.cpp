// The "vb" baseline (variational-Bayes adaptive filter, Huang et al. 2018): with priors much
// stronger than the data it is the Kalman filter of the nominal model; with the prediction
// prior pinned its R estimate finds the true R from a wrong nominal one; with both adapting it
// behaves as measured (docs/baselines.md, "vb"); and it runs on the seed.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <iostream>

#include "cmkf/kalman_filter.hpp"
#include "cmkf/seed_model.hpp"
#include "cmkf/simulator.hpp"
#include "cmkf/vb_estimator.hpp"
#include "lti_fixtures.hpp"
#include "seed_run_test_util.hpp"

namespace {

using cmkf::MatrixX;
using cmkf::VectorX;
using DynVb = cmkf::VbEstimator<cmkf::Dynamic, cmkf::Dynamic, cmkf::Dynamic>;

cmkf::DynamicModel random_walk(double r) {
  const MatrixX one = MatrixX::Ones(1, 1);
  return {one, MatrixX::Zero(1, 1), one, MatrixX::Zero(1, 1), {one}, r * one};
}

// tau = 1e9 and u_0 - m - 1 = 1e9 with rho = 1: P_k|k-1 = (tau P~ + A) / (tau + 1) and
// R_k = (tau R + sum B) / (tau + k) differ from the nominal by O(k / tau) = 1e-6 relative, so
// the VB filter is the Kalman filter of (Q(theta0), R) to that order.
TEST(Vb, StrongPriorsGiveTheNominalKalmanFilter) {
  const auto model = cmkf::testing::system_with_index(2);
  const VectorX theta0 = VectorX::Constant(2, 0.01);
  const int n = model.states(), m = model.measurements();
  const auto rec = cmkf::testing::simulate(model, model.Q(theta0), 500, 11);
  cmkf::VbOptions o;
  o.tau = 1e9;
  o.rho = 1.0;
  const MatrixX G = MatrixX::Identity(n, m) * 0.5;
  const MatrixX P0 = MatrixX::Identity(n, n);
  DynVb vb(model, theta0, G, P0, o);
  vb.start(rec.z[0]);
  cmkf::KalmanFilter<cmkf::Dynamic, cmkf::Dynamic, cmkf::Dynamic> kf(model, G * rec.z[0], P0);
  for (std::size_t k = 1; k < rec.z.size(); ++k) {
    vb.update(rec.u[k - 1], rec.z[k]);
    kf.predict(rec.u[k - 1], model.Q(theta0));
    kf.update(rec.z[k]);
    ASSERT_LT((vb.x() - kf.x()).norm(), 1e-5 * (1.0 + kf.x().norm())) << "k " << k;
    ASSERT_LT((vb.P() - kf.P()).norm(), 1e-5 * kf.P().norm()) << "k " << k;
  }
  EXPECT_LT((vb.estimate().R - model.R()).norm(), 1e-5 * model.R().norm());
  EXPECT_LT((vb.estimate().theta_latest - theta0).norm(), 1e-4 * theta0.norm());
  EXPECT_EQ(vb.filter_failures(), 0);
}

// Scalar random walk, truth Q = 1 and R = 1, the nominal Q right. With the prediction prior
// pinned (tau = 1e6: P_k|k-1 is the nominal filter's), the R posterior is an exponentially
// weighted mean of B = e e^T + H P H^T, whose expectation at the optimal gain is R: from a
// nominal R of 2 or 0.5 its running mean finds 1 (measured over four records of 10^5 steps,
// printed; the test allows 3 %).
TEST(Vb, RFindsTheTruthWhenThePredictionPriorIsPinned) {
  for (const double r_nominal : {2.0, 0.5}) {
    double r = 0.0;
    for (std::uint64_t seed = 1; seed <= 4; ++seed) {
      const auto rec =
          cmkf::testing::simulate(random_walk(1.0), MatrixX::Ones(1, 1), 100000, 90 + seed);
      cmkf::VbOptions o;
      o.tau = 1e6;
      DynVb vb(random_walk(r_nominal), VectorX::Constant(1, 1.0), MatrixX::Ones(1, 1),
               MatrixX::Ones(1, 1), o);
      vb.start(rec.z[0]);
      for (std::size_t k = 1; k < rec.z.size(); ++k) vb.update(rec.u[k - 1], rec.z[k]);
      EXPECT_EQ(vb.filter_failures(), 0);
      r += vb.R_mean()(0, 0) / 4.0;
    }
    std::cout << "  vb, P pinned, nominal R " << r_nominal << ": mean R " << r << " (truth 1)\n";
    EXPECT_NEAR(r, 1.0, 0.03);
  }
}

// The paper's defaults (tau = 3, rho = 1 - exp(-4), 10 passes) on the same random walk, from a
// nominal Q of 2 and the right R: P and R adapt together, and a measured random walk does not
// separate them (docs/baselines.md, "vb"). Measured, printed, and held to what was measured:
// the R estimate drifts far below the truth and the recovered Q stays near the nominal. A
// change of either by a factor 2 is a change of the method, which this test reports.
TEST(Vb, JointAdaptationOnAMeasuredRandomWalkIsAsMeasured) {
  const auto rec = cmkf::testing::simulate(random_walk(1.0), MatrixX::Ones(1, 1), 20000, 91);
  DynVb vb(random_walk(1.0), VectorX::Constant(1, 2.0), MatrixX::Ones(1, 1), MatrixX::Ones(1, 1));
  vb.start(rec.z[0]);
  for (std::size_t k = 1; k < rec.z.size(); ++k) vb.update(rec.u[k - 1], rec.z[k]);
  const double r = vb.R_mean()(0, 0), q = vb.estimate().theta_latest(0);
  std::cout << "  vb, paper defaults, nominal Q 2 (truth 1), R 1: after 2e4 steps mean R " << r
            << ", recovered Q " << q << ", last R " << vb.estimate().R(0, 0) << "\n";
  EXPECT_EQ(vb.filter_failures(), 0);
  EXPECT_GT(r, 0.0);
  EXPECT_LT(r, 0.5);         // measured 0.067
  EXPECT_NEAR(q, 2.0, 0.5);  // measured 2.19
}

TEST(Vb, RefusesInvalidOptions) {
  const auto model = random_walk(1.0);
  const MatrixX one = MatrixX::Ones(1, 1);
  for (const auto& set :
       {std::function<void(cmkf::VbOptions&)>([](auto& o) { o.tau = 0.0; }),
        std::function<void(cmkf::VbOptions&)>([](auto& o) { o.rho = 1.5; }),
        std::function<void(cmkf::VbOptions&)>([](auto& o) { o.iterations = 0; })}) {
    cmkf::VbOptions o;
    set(o);
    EXPECT_THROW(DynVb(model, VectorX::Constant(1, 1.0), one, one, o), cmkf::Error);
  }
  EXPECT_THROW(DynVb(model, VectorX::Constant(1, -1.0), one, one), cmkf::Error);
}

TEST(Vb, SeedScenarioMeasured) {
  const int steps = 6000;
  const auto est = cmkf::testing::own_filter_on_seed_scenario<cmkf::VbEstimator<6, 4, 2>>(steps);
  const auto& e = est.estimate();
  std::cout << "  vb seed 10 min: theta_latest " << e.theta_latest.transpose() << ", refused "
            << e.inadmissible_steps << ", prediction-only " << est.filter_failures() << " of "
            << steps << ", R diagonal " << est.R_mean().diagonal().transpose() << "\n";
  EXPECT_EQ(e.R.rows(), 4);
}

}  // namespace
