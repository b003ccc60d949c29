// The "als" estimator: the fixed filter, exact moments, the semidefinite constraint against
// known optima, unbiasedness by Monte Carlo on a small system, and the seed scenario's spread.
#include <gtest/gtest.h>

#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <iostream>

#include "cmkf/als_estimator.hpp"
#include "cmkf/seed_model.hpp"
#include "cmkf/simulator.hpp"
#include "lti_fixtures.hpp"
#include "seed_run_test_util.hpp"
#include "test_helpers.hpp"

namespace {

using cmkf::MatrixX;
using cmkf::VectorX;
using DynAls = cmkf::AlsEstimator<cmkf::Dynamic, cmkf::Dynamic, cmkf::Dynamic>;

// The SDA solution satisfies the filter Riccati equation and its gain stabilises F (I - K H).
TEST(Als, FixedGainIsTheStabilisingRiccatiSolution) {
  const auto seed = cmkf::to_dynamic(cmkf::seed::make_model({}));
  const VectorX theta0 = VectorX::Constant(2, 2e-6);
  const auto am = cmkf::als_model(seed, theta0, 4);
  const MatrixX& P = am.predicted_covariance;
  const MatrixX& F = seed.F();
  const MatrixX& H = seed.H();
  const MatrixX S = H * P * H.transpose() + seed.R();
  const MatrixX res = F * P * F.transpose() -
                      F * P * H.transpose() * S.ldlt().solve(H * P) * F.transpose() +
                      seed.Q(theta0) - P;
  EXPECT_LT(res.cwiseAbs().maxCoeff(), 1e-12 * P.cwiseAbs().maxCoeff());
  EXPECT_LT(am.spectral_radius, 1.0);
  const MatrixX X = MatrixX::Identity(6, 6);
  const MatrixX Pe = cmkf::discrete_lyapunov(am.closed_loop, X);
  EXPECT_MATRIX_NEAR(Pe, MatrixX(am.closed_loop * Pe * am.closed_loop.transpose() + X),
                     1e-9 * Pe.cwiseAbs().maxCoeff());
}

// Exact autocovariances (A2) return theta (linear model, full rank), seed and index 1..3.
TEST(Als, ExactMomentsReturnTheta) {
  const auto seed = cmkf::seed::make_model({});
  const cmkf::AlsEstimator<6, 4, 2> est(seed, VectorX::Constant(2, 2e-6));
  const VectorX ts = (VectorX(2) << 1e-6, 4e-7).finished();
  const auto& am = est.als_model_data();
  EXPECT_MATRIX_REL_NEAR(ts, est.theta_from_moments(am.constant + am.design * ts), 1e-8);
  for (int l = 1; l <= 3; ++l) {
    const auto model = cmkf::testing::system_with_index(l);
    const DynAls e(model, VectorX::Constant(2, 1.0));
    const VectorX t = (VectorX(2) << 0.25, 1.5).finished();
    const auto& a = e.als_model_data();
    EXPECT_MATRIX_REL_NEAR(t, e.theta_from_moments(a.constant + a.design * t), 1e-8);
  }
}

// (A4) against optima known in closed form: Q = diag(t1, t2) (PSD iff t >= 0). Diagonal
// Hessian: the clipped point; coupled Hessian H = [2 1; 1 2], t_u = (-1, 1): KKT gives
// (0, 1/2) (multiplier 3/2 > 0 on t1 = 0).
TEST(Als, ConstrainedQuadraticMatchesKnownOptima) {
  const MatrixX I = MatrixX::Identity(2, 2);
  const cmkf::DynamicModel m(I, MatrixX::Zero(2, 1), I, MatrixX::Zero(2, 2),
                             {MatrixX(I.col(0) * I.col(0).transpose()),
                              MatrixX(I.col(1) * I.col(1).transpose())},
                             I);
  const VectorX start = VectorX::Ones(2);
  const cmkf::PsdConstrainedQuadratic diag(m, MatrixX(I * 3.0));
  EXPECT_MATRIX_NEAR((VectorX(2) << 0.0, 2.0).finished(),
                     diag.solve((VectorX(2) << -1.0, 2.0).finished(), start), 1e-6);
  MatrixX Hc(2, 2);
  Hc << 2, 1, 1, 2;
  const cmkf::PsdConstrainedQuadratic coupled(m, Hc);
  const VectorX got = coupled.solve((VectorX(2) << -1.0, 1.0).finished(), start);
  EXPECT_MATRIX_NEAR((VectorX(2) << 0.0, 0.5).finished(), got, 1e-6);
  EXPECT_TRUE((got.array() >= 0.0).all());
}

// A scalar random walk whose noise is really zero: (A3) falls negative on about half of the
// records, the estimate is then the constrained optimum, here max(theta_u, 0), PSD always.
TEST(Als, NegativeUnconstrainedEstimateIsProjectedOnTheCone) {
  const MatrixX one = MatrixX::Ones(1, 1);
  const cmkf::DynamicModel model(one, MatrixX::Zero(1, 1), one, MatrixX::Zero(1, 1), {one}, one);
  int constrained = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    cmkf::AlsOptions o;
    o.lags = 3;
    o.solve_every = 50;
    DynAls est(model, VectorX::Constant(1, 0.1), o);
    const auto rec = cmkf::testing::simulate(model, MatrixX::Zero(1, 1), 2000, seed);
    est.start(rec.z[0]);
    for (std::size_t k = 1; k < rec.z.size(); ++k) est.update(rec.u[k - 1], rec.z[k]);
    const double tu = est.unconstrained_theta()(0), t = est.estimate().theta_latest(0);
    EXPECT_TRUE(est.estimate().admissible);
    EXPECT_GE(t, 0.0);
    EXPECT_NEAR(t, std::max(tu, 0.0), 1e-6 * std::abs(tu) + 1e-12);
    if (tu < 0.0) ++constrained;
  }
  EXPECT_GT(constrained, 2);
  EXPECT_LT(constrained, 18);
}

// ALS is consistent: on the index-2 system (fixed gain at 2 x theta) the Monte Carlo mean
// over 40 records of 5000 steps agrees with the truth (t test per parameter, alpha = 1e-3).
TEST(AlsStatistical, UnbiasedOnIndexTwoSystem) {
  const auto model = cmkf::testing::system_with_index(2);
  const VectorX truth = (VectorX(2) << 0.4, 0.1).finished();
  const int runs = 40;
  MatrixX all(runs, 2);
  for (int r = 0; r < runs; ++r) {
    DynAls est(model, 2.0 * truth);
    const auto rec =
        cmkf::testing::simulate(model, model.Q(truth), 5000, 500 + static_cast<std::uint64_t>(r));
    est.start(rec.z[0]);
    for (std::size_t k = 1; k < rec.z.size(); ++k) est.update(rec.u[k - 1], rec.z[k]);
    est.solve();
    all.row(r) = est.unconstrained_theta().transpose();
  }
  const boost::math::students_t_distribution<> t(runs - 1);
  for (int i = 0; i < 2; ++i) {
    const double mean = all.col(i).mean();
    const double sd = std::sqrt((all.col(i).array() - mean).square().sum() / (runs - 1));
    std::cout << "  als theta_" << i << ": mean " << mean << " (truth " << truth(i) << "), sd "
              << sd << "\n";
    EXPECT_LT(std::abs(mean - truth(i)) / (sd / std::sqrt(runs)),
              boost::math::quantile(t, 1 - 1e-3 / 4));
  }
}

// Seed scenario, 1 h, fixed gain at 2 x S_v, lags 0..10: measured spread and mean over 10 runs
// (20 axis-estimates), printed; the mean agrees with the truth (t test, alpha = 1e-3).
TEST(AlsStatistical, SeedScenarioOneHour) {
  const auto seed = cmkf::seed::make_model({});
  const int runs = 10, steps = 36000;
  std::vector<double> x;
  for (int r = 0; r < runs; ++r) {
    cmkf::AlsEstimator<6, 4, 2> est(seed, VectorX::Constant(2, 2e-6));
    cmkf::seed::TruthSimulator sim({}, 4242, static_cast<std::uint64_t>(r));
    cmkf::testing::run_on_truth(est, sim, steps);
    est.solve();
    for (int a = 0; a < 2; ++a) x.push_back(est.unconstrained_theta()(a));
  }
  const auto N = static_cast<double>(x.size());
  double mean = 0.0, var = 0.0;
  for (double v : x) mean += v / N;
  for (double v : x) var += (v - mean) * (v - mean) / (N - 1.0);
  std::cout << "  als lags 0..10, 1 h: Monte Carlo relative sd " << std::sqrt(var) / 1e-6
            << ", mean " << mean / 1e-6 << " over " << x.size() << " axis-runs\n";
  const boost::math::students_t_distribution<> t(N - 1.0);
  EXPECT_LT(std::abs(mean - 1e-6) / std::sqrt(var / N), boost::math::quantile(t, 1 - 1e-3 / 2));
}

}  // namespace
