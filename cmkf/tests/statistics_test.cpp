// Statistical checks of docs/math.md, "Omega and the predicted spread" and "Seed scenario reference
// figures". Every tolerance comes from the asymptotic distribution the library itself predicts
// (Omega), at a stated false-alarm rate, with fixed seeds so CI is deterministic.
#include <gtest/gtest.h>

#include <boost/math/distributions/chi_squared.hpp>
#include <boost/math/distributions/normal.hpp>
#include <boost/math/distributions/students_t.hpp>

#include "cmkf/covariance_matching.hpp"
#include "cmkf/kalman_filter.hpp"
#include "cmkf/seed_model.hpp"
#include "cmkf/simulator.hpp"
#include "lti_fixtures.hpp"
#include "seed_run_test_util.hpp"

namespace {

using cmkf::MatrixX;
using cmkf::VectorX;

// Two-sided normal critical value for `tests` simultaneous tests at family-wise rate alpha.
double bonferroni_z(double alpha, int tests) {
  return boost::math::quantile(boost::math::normal_distribution<>(), 1.0 - alpha / (2.0 * tests));
}

// Compares C_k with Gamma(0) entry by entry: z = (C - Gamma0)_ab / sqrt(Omega_(ab),(ab) / k).
// Entries whose predicted sd is below 1e-9 of the largest are structural zeros of the MA form
// (for the seed, the position part of Z vanishes identically): in floating point they hold only
// rounding residue, so they are checked to be negligible instead of being z-tested.
void expect_moment_matches(const MatrixX& C, const MatrixX& gamma0, const MatrixX& omega, double k,
                           double alpha) {
  const int n = static_cast<int>(C.rows());
  double max_sd = 0.0;
  for (int i = 0; i < n * n; ++i) max_sd = std::max(max_sd, std::sqrt(omega(i, i) / k));
  int tests = 0;
  for (int b = 0; b < n; ++b)
    for (int a = 0; a <= b; ++a)
      if (std::sqrt(omega(a + n * b, a + n * b) / k) > 1e-9 * max_sd) ++tests;
  ASSERT_GT(tests, 0);
  const double zc = bonferroni_z(alpha, tests);
  const double gmax = gamma0.cwiseAbs().maxCoeff();
  double worst = 0.0;
  for (int b = 0; b < n; ++b)
    for (int a = 0; a <= b; ++a) {
      const double sd = std::sqrt(omega(a + n * b, a + n * b) / k);
      if (sd <= 1e-9 * max_sd) {
        EXPECT_LT(std::abs(C(a, b) - gamma0(a, b)), 1e-6 * gmax)
            << "structural zero (" << a << "," << b << ")";
        continue;
      }
      const double z = (C(a, b) - gamma0(a, b)) / sd;
      worst = std::max(worst, std::abs(z));
      EXPECT_LT(std::abs(z), zc) << "entry (" << a << "," << b << "): C = " << C(a, b)
                                 << ", Gamma(0) = " << gamma0(a, b) << ", sd = " << sd;
    }
  std::cout << "  max |z| over " << tests << " entries: " << worst << " (bound " << zc << ")\n";
}

TEST(Section3, EmpiricalCovarianceOfZMatchesGamma0Seed) {
  const auto model = cmkf::seed::make_model({});
  cmkf::CovarianceMatchingEstimator<6, 4, 2> est(model, VectorX::Constant(2, 2e-6));
  cmkf::seed::TruthSimulator sim({}, 31337, 0);
  const int K = 200000;
  cmkf::testing::run_on_truth(est, sim, K);
  const MatrixX Q = model.Q(VectorX::Constant(2, 1e-6));
  const auto& ma = est.moving_average();
  const MatrixX g0 = cmkf::autocovariance(ma, Q, MatrixX(model.R()), 0);
  const MatrixX omega = cmkf::moment_covariance(ma, Q, MatrixX(model.R()));
  expect_moment_matches(est.second_moment(), g0, omega, static_cast<double>(est.estimate().samples),
                        1e-3);
}

TEST(Section3, EmpiricalCovarianceOfZMatchesGamma0IndexThree) {
  const auto model = cmkf::testing::system_with_index(3);
  const VectorX theta = (VectorX(2) << 0.4, 0.1).finished();
  cmkf::CovarianceMatchingEstimator<cmkf::Dynamic, cmkf::Dynamic, cmkf::Dynamic> est(
      model, VectorX::Constant(2, 1.0));
  ASSERT_EQ(est.moving_average().window, 3);
  const auto rec = cmkf::testing::simulate(model, model.Q(theta), 100000, 4242);
  est.start(rec.z[0]);
  for (std::size_t k = 1; k < rec.z.size(); ++k) est.update(rec.u[k - 1], rec.z[k]);
  const MatrixX Q = model.Q(theta);
  const MatrixX g0 = cmkf::autocovariance(est.moving_average(), Q, model.R(), 0);
  const MatrixX omega = cmkf::moment_covariance(est.moving_average(), Q, model.R());
  expect_moment_matches(est.second_moment(), g0, omega, static_cast<double>(est.estimate().samples),
                        1e-3);
}

struct SpreadResult {
  double mean = 0.0, var = 0.0, predicted_sd = 0.0;
  int count = 0;
};

// Monte Carlo of the raw least-squares estimate theta_latest after `steps` steps (linear in
// C_k, so its covariance is G Omega G^T / k up to O(l/k)).
SpreadResult seed_spread(int runs, int steps, std::uint64_t seed) {
  const auto model = cmkf::seed::make_model({});
  std::vector<double> x;
  double predicted = 0.0;
  for (int r = 0; r < runs; ++r) {
    cmkf::CovarianceMatchingEstimator<6, 4, 2> est(model, VectorX::Constant(2, 2e-6));
    cmkf::seed::TruthSimulator sim({}, seed, static_cast<std::uint64_t>(r));
    cmkf::testing::run_on_truth(est, sim, steps);
    for (int a = 0; a < 2; ++a) x.push_back(est.estimate().theta_latest(a));
    if (r == 0) {
      const MatrixX Q = model.Q(VectorX::Constant(2, 1e-6));
      const MatrixX omega = cmkf::moment_covariance(est.moving_average(), Q, MatrixX(model.R()));
      const MatrixX cov = cmkf::asymptotic_theta_covariance(
          est.design_pseudo_inverse(), omega, static_cast<double>(est.estimate().samples));
      predicted = std::sqrt(cov(0, 0));
      EXPECT_NEAR(cov(0, 0), cov(1, 1), 1e-12 * cov(0, 0));  // identical axes
      EXPECT_NEAR(cov(0, 1), 0.0, 1e-12 * cov(0, 0));        // decoupled axes
    }
  }
  SpreadResult s;
  s.count = static_cast<int>(x.size());
  for (double v : x) s.mean += v;
  s.mean /= s.count;
  for (double v : x) s.var += (v - s.mean) * (v - s.mean);
  s.var /= (s.count - 1);
  s.predicted_sd = predicted;
  return s;
}

// Relative std of S_v after 36 000 steps is about 0.32 on the seed scenario, and the
// Monte Carlo spread agrees with the asymptotic prediction.
TEST(Section3, SeedEstimatorSpreadAfterOneHourMatchesPrediction) {
  const int runs = 150;
  const auto s = seed_spread(runs, 36000, 9001);
  const double truth = 1e-6;
  std::cout << "  predicted relative sd " << s.predicted_sd / truth << ", Monte Carlo "
            << std::sqrt(s.var) / truth << " over " << s.count << " axis-runs, mean "
            << s.mean / truth << "\n";
  // The prediction itself: an independent computation gives about 0.32.
  EXPECT_NEAR(s.predicted_sd / truth, 0.32, 0.01);
  // Variance test: (N-1) s^2 / sigma^2 ~ chi2(N-1); two-sided, alpha = 1e-3.
  const double alpha = 1e-3;
  boost::math::chi_squared_distribution<> chi(s.count - 1);
  const double stat = (s.count - 1) * s.var / (s.predicted_sd * s.predicted_sd);
  EXPECT_GT(stat, boost::math::quantile(chi, alpha / 2));
  EXPECT_LT(stat, boost::math::quantile(chi, 1 - alpha / 2));
  // Bias test: the LS estimate is unbiased (linear in an unbiased moment).
  boost::math::students_t_distribution<> t(s.count - 1);
  const double tstat = (s.mean - truth) / std::sqrt(s.var / s.count);
  EXPECT_LT(std::abs(tstat), boost::math::quantile(t, 1 - alpha / 2));
}

// An l = 3 system (not the seed's): the estimator is unbiased with the predicted spread.
TEST(Section3, IndexThreeEstimatorMatchesPrediction) {
  const auto model = cmkf::testing::system_with_index(3);
  const VectorX theta = (VectorX(2) << 0.4, 0.1).finished();
  const int runs = 120, steps = 4000;
  MatrixX est_all(runs, 2);
  MatrixX cov;
  for (int r = 0; r < runs; ++r) {
    cmkf::CovarianceMatchingEstimator<cmkf::Dynamic, cmkf::Dynamic, cmkf::Dynamic> est(
        model, VectorX::Constant(2, 1.0));
    const auto rec = cmkf::testing::simulate(model, model.Q(theta), steps,
                                             100000 + static_cast<std::uint64_t>(r));
    est.start(rec.z[0]);
    for (std::size_t k = 1; k < rec.z.size(); ++k) est.update(rec.u[k - 1], rec.z[k]);
    est_all.row(r) = est.estimate().theta_latest.transpose();
    if (r == 0) {
      const MatrixX Q = model.Q(theta);
      cov = cmkf::asymptotic_theta_covariance(
          est.design_pseudo_inverse(), cmkf::moment_covariance(est.moving_average(), Q, model.R()),
          static_cast<double>(est.estimate().samples));
    }
  }
  const double alpha = 1e-3 / 4;  // four tests, Bonferroni
  boost::math::chi_squared_distribution<> chi(runs - 1);
  boost::math::students_t_distribution<> t(runs - 1);
  for (int i = 0; i < 2; ++i) {
    const double mean = est_all.col(i).mean();
    const double var = (est_all.col(i).array() - mean).square().sum() / (runs - 1);
    const double tstat = (mean - theta(i)) / std::sqrt(var / runs);
    EXPECT_LT(std::abs(tstat), boost::math::quantile(t, 1 - alpha / 2)) << "theta_" << i;
    const double stat = (runs - 1) * var / cov(i, i);
    EXPECT_GT(stat, boost::math::quantile(chi, alpha / 2)) << "theta_" << i;
    EXPECT_LT(stat, boost::math::quantile(chi, 1 - alpha / 2)) << "theta_" << i;
  }
}

// With the true S_v the filter is consistent: Monte Carlo average NEES at the final step in its
// chi2(N n) region (NEES ~ 6; docs/math.md, "Monte Carlo chi-square at steps").
TEST(Section3, TrueCovarianceFilterMonteCarloNees) {
  const auto model = cmkf::seed::make_model({});
  const auto Q = model.Q(VectorX::Constant(2, 1e-6));
  const int runs = 100, steps = 3000;
  double nees = 0.0;
  for (int r = 0; r < runs; ++r) {
    cmkf::seed::TruthSimulator sim({}, 555, static_cast<std::uint64_t>(r));
    const auto init = cmkf::seed::initial_state_from_fix({}, sim.fix());
    cmkf::KalmanFilter<6, 4, 2> f(model, init.x, init.P);
    for (int k = 0; k < steps; ++k) {
      f.predict(sim.advance(), Q);
      f.update(sim.fix());
    }
    nees += f.nees(sim.state());
  }
  boost::math::chi_squared_distribution<> chi(6.0 * runs);
  EXPECT_GT(nees, boost::math::quantile(chi, 5e-4));
  EXPECT_LT(nees, boost::math::quantile(chi, 1 - 5e-4));
}

}  // namespace
