#pragma once
// Estimators run over the seed's truth simulator (the seed scenario, docs/architecture.md),
// shared by the estimator tests.
#include <gtest/gtest.h>

#include "cmkf/noise_basis.hpp"
#include "cmkf/seed_model.hpp"
#include "cmkf/simulator.hpp"

namespace cmkf::testing {

/// The data order of noise_estimator.hpp on the simulator's fixes: start(z_0), then
/// update(u_{k-1}, z_k) for k = 1..steps.
template <typename Estimator>
void run_on_truth(Estimator& est, seed::TruthSimulator& sim, int steps) {
  est.start(sim.fix());
  for (int k = 0; k < steps; ++k) {
    const auto u = sim.advance();
    est.update(u, sim.fix());
  }
}

/// An estimator with its own filter (sage_husa, vb) on the seed scenario: run 1, theta0 = 2 S_v,
/// x_0 = G z_0 (G takes the fix's positions and velocities) with the seed's initial covariance,
/// `steps` updates. Checks the bookkeeping every such run keeps: each step either took a sample
/// or only predicted, and the estimate in force is admissible.
template <typename Estimator>
Estimator own_filter_on_seed_scenario(int steps) {
  const auto seed = seed::make_model({});
  seed::TruthSimulator sim({}, 1, 0);
  const auto init = seed::initial_state_from_fix({}, sim.fix());
  Matrix<6, 4> G = Matrix<6, 4>::Zero();
  G(0, 0) = G(1, 1) = G(3, 2) = G(4, 3) = 1.0;
  Estimator est(seed, VectorX::Constant(2, 2e-6), G, init.P);
  run_on_truth(est, sim, steps);
  EXPECT_EQ(est.estimate().samples + est.filter_failures(), steps);
  EXPECT_TRUE(
      admissible_theta(to_dynamic(seed), est.estimate().theta, Admissibility::PositiveParameters));
  return est;
}

}  // namespace cmkf::testing
