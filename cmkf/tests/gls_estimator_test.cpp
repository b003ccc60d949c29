// The "gls" estimator: the stacked moment model and its covariance against the lag-0 code and
// the reference figures of docs/math.md, exact moments, on-line moments against a direct
// computation, identifiability, and a Monte Carlo of the seed scenario against the predicted
// spread.
#include <gtest/gtest.h>

#include <boost/math/distributions/chi_squared.hpp>
#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <iostream>

#include "cmkf/gls_estimator.hpp"
#include "cmkf/seed_model.hpp"
#include "cmkf/simulator.hpp"
#include "lti_fixtures.hpp"
#include "seed_run_test_util.hpp"
#include "test_helpers.hpp"

namespace {

using cmkf::MatrixX;
using cmkf::VectorX;
using SeedGls = cmkf::GlsEstimator<6, 4, 2>;
using DynGls = cmkf::GlsEstimator<cmkf::Dynamic, cmkf::Dynamic, cmkf::Dynamic>;

cmkf::GlsOptions with_lags(int lags) {
  cmkf::GlsOptions o;
  o.lags = lags;
  return o;
}

// The exact stacked moments (M1) return theta for every lag count, on the seed and on
// systems with observability index 1, 2, 3 (the affine model is exact; a few cond * eps).
TEST(Gls, ExactMomentsReturnTheta) {
  const auto seed = cmkf::seed::make_model({});
  const VectorX ts = (VectorX(2) << 1e-6, 3.7e-7).finished();
  for (int L = 0; L <= 3; ++L) {
    const SeedGls est(seed, VectorX::Constant(2, 2e-6), with_lags(L));
    const VectorX m =
        cmkf::lag_moments(est.moving_average(), L, MatrixX(seed.Q(ts)), MatrixX(seed.R()));
    EXPECT_MATRIX_REL_NEAR(ts, est.theta_from_moments(m), 1e-8) << "lags " << L;
  }
  for (int l = 1; l <= 3; ++l) {
    const auto model = cmkf::testing::system_with_index(l);
    const VectorX theta = (VectorX(2) << 0.25, 1.5).finished();
    for (int L = 0; L <= l + 1; ++L) {
      const DynGls est(model, VectorX::Constant(2, 1.0), with_lags(L));
      const VectorX m = cmkf::lag_moments(est.moving_average(), L, model.Q(theta), model.R());
      EXPECT_MATRIX_REL_NEAR(theta, est.theta_from_moments(m), 1e-8) << "index " << l << " lags "
                                                                     << L;
    }
  }
}

// (M2) for lag 0 over all n^2 entries is the existing moment_covariance() (docs/math.md,
// "Omega and the predicted spread"): an independent implementation of the same formula.
TEST(Gls, LagZeroOmegaIsMomentCovariance) {
  const auto model = cmkf::testing::system_with_index(2);
  const VectorX theta = (VectorX(2) << 0.3, 0.7).finished();
  const DynGls est(model, theta, with_lags(2));
  const auto& ma = est.moving_average();
  std::vector<MatrixX> gamma;
  for (int h = 0; h <= ma.order(); ++h)
    gamma.push_back(cmkf::autocovariance(ma, model.Q(theta), model.R(), h));
  const MatrixX omega =
      cmkf::lag_moment_covariance(gamma, cmkf::lag_moment_list(model.states(), 0, false));
  const MatrixX ref = cmkf::moment_covariance(ma, model.Q(theta), model.R());
  EXPECT_MATRIX_NEAR(ref, omega, 1e-13 * ref.cwiseAbs().maxCoeff());
}

// Z can live in a subspace: for the index-2 and index-3 test systems Gamma(0) has rank 2 (of
// 3 and 4; the other eigenvalues are rounding, below 1e-16 of the largest), so the weights are
// formed in the whitened 2-dimensional coordinates; the seed's Gamma(0) is definite (6).
TEST(Gls, WhitenedDimensionIsTheRankOfGammaZero) {
  const SeedGls seed(cmkf::seed::make_model({}), VectorX::Constant(2, 1e-6));
  EXPECT_EQ(seed.weights().whitened_dimension, 6);
  EXPECT_EQ(seed.least_squares_summary().rank, 2);
  for (int l = 2; l <= 3; ++l) {
    const auto model = cmkf::testing::system_with_index(l);
    const DynGls est(model, VectorX::Constant(2, 1.0), with_lags(l));
    EXPECT_EQ(est.weights().whitened_dimension, 2) << "index " << l;
  }
}

// The predicted spread of the seed scenario after 1 h (36 000 samples): the reference of
// docs/math.md figures are 0.115 relative sd for lags 0..2 and 0.31 for lag 0 with GLS weights
// (against 0.32 unweighted and the CRB 0.0187). Weights at the truth.
TEST(Gls, PredictedSpreadOfSeedScenarioMatchesReferenceFigures) {
  const auto seed = cmkf::seed::make_model({});
  const VectorX truth = VectorX::Constant(2, 1e-6);
  const double K = 36000.0;
  auto rel_sd = [&](int L) {
    const SeedGls est(seed, truth, with_lags(L));
    return std::sqrt(est.weights().covariance(0, 0) / K) / truth(0);
  };
  const double l0 = rel_sd(0), l2 = rel_sd(2);
  std::cout << "  predicted relative sd at 1 h: lag 0 " << l0 << ", lags 0..2 " << l2 << "\n";
  EXPECT_NEAR(l2, 0.115, 0.01);
  EXPECT_NEAR(l0, 0.31, 0.02);
}

// The on-line moments are the stacked (1/(K-h)) sum Z_k Z_{k-h}^T of the residuals that the
// seed estimator forms from the same data (an independent implementation of Z_k).
TEST(Gls, OnlineMomentsAreThoseOfTheSeedResidual) {
  const auto model = cmkf::testing::system_with_index(3);
  const VectorX theta = (VectorX(2) << 0.4, 0.1).finished();
  const auto rec = cmkf::testing::simulate(model, model.Q(theta), 600, 17);
  DynGls est(model, theta, with_lags(3));
  cmkf::CovarianceMatchingEstimator<cmkf::Dynamic, cmkf::Dynamic, cmkf::Dynamic> seed(model, theta);
  std::vector<VectorX> Z;
  est.start(rec.z[0]);
  seed.start(rec.z[0]);
  for (std::size_t k = 1; k < rec.z.size(); ++k) {
    est.update(rec.u[k - 1], rec.z[k]);
    const auto before = seed.estimate().samples;
    seed.update(rec.u[k - 1], rec.z[k]);
    if (seed.estimate().samples > before) Z.push_back(seed.last_residual());
  }
  ASSERT_EQ(static_cast<std::int64_t>(Z.size()), est.estimate().samples);
  const int n = model.states();
  for (int h = 0; h <= 3; ++h) {
    MatrixX s = MatrixX::Zero(n, n);
    for (std::size_t k = static_cast<std::size_t>(h); k < Z.size(); ++k)
      s += Z[k] * Z[k - static_cast<std::size_t>(h)].transpose();
    s /= static_cast<double>(Z.size() - static_cast<std::size_t>(h));
    EXPECT_MATRIX_NEAR(s.reshaped(), est.sample_moments().segment(h * n * n, n * n),
                       1e-12 * s.cwiseAbs().maxCoeff())
        << "lag " << h;
  }
  EXPECT_MATRIX_NEAR(est.theta_from_moments(est.sample_moments()), est.estimate().theta_latest,
                     1e-12);
  EXPECT_GE(est.reweights(), 4);  // theta0, then 64, 128, 256, 512 samples
}

// The unidentifiable example of docs/math.md (full symmetric Q, 6 parameters): lags 0..2 give rank
// 5 of 6 (docs/math.md, "Identifiability"), and the estimator refuses it naming that rank.
TEST(Gls, UnidentifiableExampleRefusedNamingRank) {
  MatrixX F(3, 3), H(2, 3);
  F << .8, .2, 0, .3, .5, 0, .1, .9, .7;
  H << 1, 0, 1, 0, 1, 0;
  const cmkf::DynamicModel model(F, MatrixX::Zero(3, 1), H, MatrixX::Zero(3, 3),
                                 cmkf::symmetric_psd_basis(3), MatrixX::Identity(2, 2));
  try {
    const DynGls est(model, VectorX::Ones(6), with_lags(2));
    FAIL() << "accepted an unidentifiable model";
  } catch (const cmkf::Error& e) {
    EXPECT_NE(std::string(e.what()).find("rank 5 of 6"), std::string::npos) << e.what();
  }
}

// Seed scenario, 1 h, lags 0..2, started at 2 x S_v with re-evaluated weights: over 30 runs
// (60 axis-estimates) the spread agrees with the predicted sd at the truth (chi-square, two-
// sided alpha = 1e-3) and the mean with the truth (t test). Measured: see the printed line.
TEST(GlsStatistical, SeedScenarioOneHourSpreadMatchesPrediction) {
  const auto seed = cmkf::seed::make_model({});
  const int runs = 30, steps = 36000;
  const double truth = 1e-6;
  std::vector<double> x;
  double predicted = 0.0;
  for (int r = 0; r < runs; ++r) {
    SeedGls est(seed, VectorX::Constant(2, 2e-6));
    cmkf::seed::TruthSimulator sim({}, 4242, static_cast<std::uint64_t>(r));
    cmkf::testing::run_on_truth(est, sim, steps);
    for (int a = 0; a < 2; ++a) x.push_back(est.estimate().theta_latest(a));
    if (r == 0) {
      const SeedGls at_truth(seed, VectorX::Constant(2, truth));
      predicted = std::sqrt(at_truth.weights().covariance(0, 0) /
                            static_cast<double>(est.estimate().samples));
    }
  }
  const auto N = static_cast<double>(x.size());
  double mean = 0.0, var = 0.0;
  for (double v : x) mean += v / N;
  for (double v : x) var += (v - mean) * (v - mean) / (N - 1.0);
  std::cout << "  gls lags 0..2, 1 h: Monte Carlo relative sd " << std::sqrt(var) / truth
            << " (predicted " << predicted / truth << "), mean " << mean / truth << " over "
            << x.size() << " axis-runs\n";
  const double alpha = 1e-3;
  const boost::math::chi_squared_distribution<> chi(N - 1.0);
  const double stat = (N - 1.0) * var / (predicted * predicted);
  EXPECT_GT(stat, boost::math::quantile(chi, alpha / 2));
  EXPECT_LT(stat, boost::math::quantile(chi, 1 - alpha / 2));
  const boost::math::students_t_distribution<> t(N - 1.0);
  EXPECT_LT(std::abs(mean - truth) / std::sqrt(var / N), boost::math::quantile(t, 1 - alpha / 2));
}

}  // namespace
