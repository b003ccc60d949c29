// Uses the installed library: build the seed model, check its observability index, and run the
// covariance-matching estimator for a few steps of the simulator.
#include <cmkf/cmkf.hpp>
#include <cstdio>

int main() {
  const auto model = cmkf::seed::make_model({});
  const auto obs = cmkf::analyze_observability(model.F(), model.H());
  cmkf::CovarianceMatchingEstimator<6, 4, 2> est(model, cmkf::VectorX::Constant(2, 2e-6));
  cmkf::seed::TruthSimulator sim({}, 1, 0);
  est.start(sim.fix());
  for (int k = 0; k < 100; ++k) {
    const auto u = sim.advance();
    est.update(u, sim.fix());
  }
  std::printf("index %d samples %lld\n", obs.index, static_cast<long long>(est.estimate().samples));
  return (obs.index == 2 && est.estimate().samples == 99) ? 0 : 1;
}
