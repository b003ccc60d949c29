// Tests of the "ml" estimator (ml_estimator.hpp): the sensitivity recursions against finite
// differences of the filter's log-likelihood, the per-axis fast path against the generic class,
// robustness under adversarial data, and a short Monte Carlo of the seed scenario against the
// Cramer-Rao bound (docs/math.md, "The maximum-likelihood estimator" and "Whittle Fisher
// information and the Cramer-Rao bound"). Fixed seeds; every statistical bound is a stated quantile
// at a stated false-alarm rate.
#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <array>
#include <boost/math/distributions/chi_squared.hpp>
#include <boost/math/distributions/normal.hpp>
#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <cstring>
#include <functional>
#include <memory>
#include <vector>

#include "cmkf/adaptive_filter.hpp"
#include "cmkf/det_math.hpp"
#include "cmkf/ml_estimator.hpp"
#include "cmkf/random.hpp"
#include "cmkf/seed_ml_estimator.hpp"
#include "cmkf/seed_model.hpp"
#include "cmkf/simulator.hpp"
#include "lti_fixtures.hpp"
#include "test_helpers.hpp"

namespace {

using cmkf::MatrixX;
using cmkf::VectorX;
using Dyn = cmkf::MlEstimator<cmkf::Dynamic, cmkf::Dynamic, cmkf::Dynamic>;

constexpr double kTruth = 1e-6;         // S_v of the seed scenario
constexpr double kTheta0 = 2e-6;        // its initial guess
// CRB relative sd at 10 min (docs/math.md, "Seed scenario reference figures").
constexpr double kCrbRel10min = 0.046;

// A random stable system (n = 3, m = 2, one input, two PSD noise parameters), drawn from the
// project's counter-based stream so the test is deterministic.
cmkf::DynamicModel random_system(std::uint64_t seed) {
  cmkf::RandomStream rng({seed, 0, 7});
  auto draw = [&](int r, int c) {
    MatrixX m(r, c);
    for (int i = 0; i < r; ++i)
      for (int j = 0; j < c; ++j) m(i, j) = rng.normal();
    return m;
  };
  MatrixX F = draw(3, 3);
  F *= 0.9 / Eigen::JacobiSVD<MatrixX>(F).singularValues()(0);  // spectral norm 0.9: stable
  const MatrixX B = draw(3, 1), H = draw(2, 3);
  const MatrixX g1 = draw(3, 1), g2 = draw(3, 1);
  const MatrixX Q0 = 1e-3 * MatrixX::Identity(3, 3);
  const MatrixX Lr = draw(2, 2);
  const MatrixX R = 0.1 * MatrixX::Identity(2, 2) + 0.05 * Lr * Lr.transpose();
  return cmkf::DynamicModel(F, B, H, Q0,
                            {MatrixX(g1 * g1.transpose()), MatrixX(g2 * g2.transpose())}, R);
}

Dyn frozen(const cmkf::DynamicModel& m, const VectorX& theta) {
  cmkf::MlEstimatorOptions o;
  o.adapt = false;
  o.track_log_likelihood = true;
  const MatrixX G = m.H().completeOrthogonalDecomposition().pseudoInverse();
  return Dyn(m, theta, G, MatrixX::Identity(m.states(), m.states()), o);
}

void run(Dyn& e, const cmkf::testing::Record& rec) {
  e.start(rec.z[0]);
  for (std::size_t k = 1; k < rec.z.size(); ++k) e.update(rec.u[k - 1], rec.z[k]);
}

// (S1)-(S5) and (G): the accumulated score and the final state/covariance sensitivities equal
// central differences of the filter run at theta +- h e_i.
TEST(MlEstimator, SensitivitiesMatchFiniteDifferencesRandomSystem) {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const auto model = random_system(seed);
    const VectorX theta = (VectorX(2) << 0.5, 0.2).finished();
    const auto rec = cmkf::testing::simulate(model, model.Q(theta), 300, 100 + seed);
    Dyn base = frozen(model, theta);
    run(base, rec);
    for (int i = 0; i < 2; ++i) {
      const double h = 1e-5 * theta(i);
      VectorX tp = theta, tm = theta;
      tp(i) += h;
      tm(i) -= h;
      Dyn ep = frozen(model, tp), em = frozen(model, tm);
      run(ep, rec);
      run(em, rec);
      const double fd = (ep.log_likelihood() - em.log_likelihood()) / (2 * h);
      EXPECT_NEAR(base.score()(i), fd, 1e-6 * std::abs(fd) + 1e-5)
          << "seed " << seed << ", theta_" << i;
      const VectorX dx = (ep.x() - em.x()) / (2 * h);
      const MatrixX dP = (ep.P() - em.P()) / (2 * h);
      EXPECT_MATRIX_NEAR(dx, base.state_sensitivity()[static_cast<std::size_t>(i)], 1e-6);
      EXPECT_MATRIX_NEAR(dP, base.covariance_sensitivity()[static_cast<std::size_t>(i)], 1e-6);
    }
  }
}

// (J) is the Fisher information: at the true theta the score has mean zero and variance
// E[sum_k J_k] (information equality). 400 records; chi-square and normal bounds at 1e-3.
TEST(MlEstimator, ScoreVarianceEqualsInformationRandomSystem) {
  const auto model = random_system(4);
  const VectorX theta = (VectorX(2) << 0.5, 0.2).finished();
  const int runs = 400;
  MatrixX s(runs, 2);
  MatrixX info = MatrixX::Zero(2, 2);
  for (int r = 0; r < runs; ++r) {
    const auto rec = cmkf::testing::simulate(model, model.Q(theta), 200, 5000 + r);
    Dyn e = frozen(model, theta);
    run(e, rec);
    s.row(r) = e.score().transpose();
    // information_log() is in u = log theta: back to theta coordinates.
    info += theta.cwiseInverse().asDiagonal() * (e.information_log() - MatrixX::Identity(2, 2)) *
            theta.cwiseInverse().asDiagonal();
  }
  info /= runs;
  boost::math::chi_squared_distribution<> chi(runs - 1);
  const double alpha = 1e-3 / 4;  // two parameters, mean and variance: Bonferroni
  const double zc = boost::math::quantile(boost::math::normal_distribution<>(), 1 - alpha / 2);
  for (int i = 0; i < 2; ++i) {
    const double mean = s.col(i).mean();
    const double var = (s.col(i).array() - mean).square().sum() / (runs - 1);
    EXPECT_LT(std::abs(mean) / std::sqrt(info(i, i) / runs), zc) << "score mean, theta_" << i;
    const double stat = (runs - 1) * var / info(i, i);
    EXPECT_GT(stat, boost::math::quantile(chi, alpha / 2)) << "theta_" << i;
    EXPECT_LT(stat, boost::math::quantile(chi, 1 - alpha / 2)) << "theta_" << i;
  }
}

// Seed record of one run (both axes), K steps.
struct SeedRecord {
  std::vector<cmkf::Vector<2>> u;
  std::vector<cmkf::Vector<4>> z;
};
SeedRecord seed_record(int K, std::uint64_t seed, std::uint64_t run) {
  cmkf::seed::TruthSimulator sim({}, seed, run);
  SeedRecord r;
  r.z.push_back(sim.fix());
  for (int k = 0; k < K; ++k) {
    r.u.push_back(sim.advance());
    r.z.push_back(sim.fix());
  }
  return r;
}

cmkf::seed::AxisModel seed_axis() {
  const cmkf::seed::FilterParameters fp;
  return cmkf::seed::make_axis_model(fp.dt, fp.tau[0], fp.sigma_ss[0], fp.R_diag[0], fp.R_diag[1],
                                     fp.qa_form);
}
cmkf::Covariance<3> seed_axis_P0() {
  const cmkf::seed::FilterParameters fp;
  cmkf::Covariance<3> P0 = cmkf::Covariance<3>::Zero();
  P0.diagonal() << fp.R_diag[0], fp.R_diag[1], fp.sigma_ss[0] * fp.sigma_ss[0];
  return P0;
}

cmkf::seed::MlAxisEstimator frozen_axis(double theta) {
  cmkf::MlEstimatorOptions o;
  o.adapt = false;
  o.track_log_likelihood = true;
  return cmkf::seed::MlAxisEstimator(seed_axis(), theta, seed_axis_P0(), o);
}

void run_axis(cmkf::seed::MlAxisEstimator& e, const SeedRecord& r) {
  e.start(r.z[0](0), r.z[0](1));
  for (std::size_t k = 0; k < r.u.size(); ++k) e.update(r.u[k](0), r.z[k + 1](0), r.z[k + 1](1));
}

// The same check on the seed axis (fast path): score, dx and dP against central differences.
TEST(MlAxisEstimator, SensitivitiesMatchFiniteDifferencesSeedAxis) {
  const auto rec = seed_record(3000, 77, 0);
  for (double theta : {0.5e-6, 1e-6, 2e-6}) {
    auto base = frozen_axis(theta);
    run_axis(base, rec);
    const double h = 1e-4 * theta;
    auto ep = frozen_axis(theta + h), em = frozen_axis(theta - h);
    run_axis(ep, rec);
    run_axis(em, rec);
    // In units of theta * score (the score in u = log theta, O(sqrt(k)) at the truth).
    const double fd = theta * (ep.log_likelihood() - em.log_likelihood()) / (2 * h);
    EXPECT_NEAR(theta * base.score(), fd, 1e-6 * std::abs(fd) + 1e-4) << "theta " << theta;
    EXPECT_MATRIX_NEAR(Eigen::Vector3d((ep.x() - em.x()) / (2 * h)), base.state_sensitivity(),
                       1e-6 * base.state_sensitivity().cwiseAbs().maxCoeff() + 1e-12);
    EXPECT_MATRIX_NEAR(cmkf::Covariance<3>((ep.P() - em.P()) / (2 * h)),
                       base.covariance_sensitivity(),
                       1e-6 * base.covariance_sensitivity().cwiseAbs().maxCoeff());
  }
}

// The fast per-axis path against the generic class on the 3-state axis model: filter,
// sensitivities, score, information and the adaptive estimate agree to rounding at every step.
TEST(MlAxisEstimator, EqualsGenericClassOnSeedAxis) {
  const auto rec = seed_record(6000, 78, 0);
  for (auto space : {cmkf::MlStepSpace::Linear, cmkf::MlStepSpace::Log}) {
    cmkf::MlEstimatorOptions o;
    o.step_space = space;
    o.conservative_sigmas = 1.0;
    o.track_log_likelihood = true;
    cmkf::seed::MlAxisEstimator fast(seed_axis(), kTheta0, seed_axis_P0(), o);
    cmkf::Matrix<3, 2> G = cmkf::Matrix<3, 2>::Zero();
    G(0, 0) = G(1, 1) = 1.0;
    cmkf::MlEstimator<3, 2, 1> generic(seed_axis(), VectorX::Constant(1, kTheta0), G,
                                       seed_axis_P0(), o);
    fast.start(rec.z[0](0), rec.z[0](1));
    generic.start(rec.z[0].head<2>());
    for (std::size_t k = 0; k < rec.u.size(); ++k) {
      fast.update(rec.u[k](0), rec.z[k + 1](0), rec.z[k + 1](1));
      generic.update(rec.u[k].head<1>(), rec.z[k + 1].head<2>());
      const auto& e = generic.estimate();
      ASSERT_NEAR(fast.theta_hat(), e.theta_latest(0), 1e-9 * e.theta_latest(0)) << "k " << k;
      ASSERT_NEAR(fast.theta(), e.theta(0), 1e-9 * e.theta(0)) << "k " << k;
      ASSERT_NEAR(fast.sd_log(), e.theta_sd(0), 1e-9 * e.theta_sd(0)) << "k " << k;
    }
    EXPECT_MATRIX_REL_NEAR(generic.x(), fast.x(), 1e-9);
    EXPECT_MATRIX_REL_NEAR(generic.P(), fast.P(), 1e-9);
    EXPECT_MATRIX_REL_NEAR(generic.state_sensitivity()[0], fast.state_sensitivity(), 1e-9);
    EXPECT_MATRIX_REL_NEAR(generic.covariance_sensitivity()[0], fast.covariance_sensitivity(),
                           1e-9);
    EXPECT_NEAR(generic.score()(0), fast.score(), 1e-9 * std::abs(fast.score()));
    EXPECT_NEAR(generic.information_log()(0, 0), fast.information_log(),
                1e-9 * fast.information_log());
    EXPECT_NEAR(generic.log_likelihood(), fast.log_likelihood(),
                1e-12 * std::abs(fast.log_likelihood()));
  }
}

// SeedMlEstimator (two fast axes) against the generic class on the two-axis seed model: the
// axes are decoupled, so the 2 x 2 information is diagonal and the joint step is per axis.
TEST(SeedMlEstimator, EqualsGenericClassOnSeedModel) {
  const auto rec = seed_record(6000, 79, 0);
  const cmkf::seed::FilterParameters fp;
  cmkf::MlEstimatorOptions o;
  o.conservative_sigmas = 1.5;
  cmkf::seed::SeedMlEstimator fast(fp, VectorX::Constant(2, kTheta0), o);
  auto generic = cmkf::seed::make_ml_estimator(fp, VectorX::Constant(2, kTheta0), o);
  EXPECT_EQ(fast.name(), "ml");
  EXPECT_EQ(generic.name(), "ml");
  fast.start(rec.z[0]);
  generic.start(rec.z[0]);
  for (std::size_t k = 0; k < rec.u.size(); ++k) {
    fast.update(rec.u[k], rec.z[k + 1]);
    generic.update(rec.u[k], rec.z[k + 1]);
    const auto& a = fast.estimate();
    const auto& b = generic.estimate();
    ASSERT_TRUE(cmkf::testing::MatrixNear(b.theta_latest, a.theta_latest, 0.0, 1e-9)) << k;
    ASSERT_TRUE(cmkf::testing::MatrixNear(b.theta, a.theta, 0.0, 1e-9)) << k;
    ASSERT_TRUE(cmkf::testing::MatrixNear(b.theta_sd, a.theta_sd, 0.0, 1e-9)) << k;
    ASSERT_EQ(a.samples, b.samples);
  }
  EXPECT_EQ(generic.information_log()(0, 1), 0.0);  // decoupled axes: exact zeros
  EXPECT_EQ(fast.estimate().samples, 6000);
  EXPECT_TRUE(fast.estimate().admissible);
}

// Epochs without a fix (missing, or edited by a gate): the fast axes skip as the generic class
// does ((S1) alone; docs/math.md, "Missing and edited measurements"), to rounding, and a skip
// is not an update (the estimate differs from the one that used every fix).
TEST(SeedMlEstimator, SkipsAnEpochAsTheGenericClassDoes) {
  const auto rec = seed_record(3000, 83, 0);
  const cmkf::seed::FilterParameters fp;
  cmkf::seed::SeedMlEstimator fast(fp, VectorX::Constant(2, kTheta0));
  cmkf::seed::SeedMlEstimator every(fp, VectorX::Constant(2, kTheta0));
  auto generic = cmkf::seed::make_ml_estimator(fp, VectorX::Constant(2, kTheta0));
  EXPECT_TRUE(fast.handles_missing_measurements());
  fast.start(rec.z[0]);
  every.start(rec.z[0]);
  generic.start(rec.z[0]);
  std::int64_t skipped = 0;
  for (std::size_t k = 0; k < rec.u.size(); ++k) {
    every.update(rec.u[k], rec.z[k + 1]);
    if (k % 7 == 3 || (k >= 1000 && k < 1040)) {
      fast.skip(rec.u[k]);
      generic.skip(rec.u[k]);
      ++skipped;
    } else {
      fast.update(rec.u[k], rec.z[k + 1]);
      generic.update(rec.u[k], rec.z[k + 1]);
    }
    ASSERT_TRUE(
        cmkf::testing::MatrixNear(generic.estimate().theta, fast.estimate().theta, 0.0, 1e-9))
        << k;
    ASSERT_EQ(fast.estimate().samples, generic.estimate().samples);
  }
  EXPECT_EQ(fast.estimate().samples, 3000 - skipped);
  EXPECT_NE(fast.estimate().theta(0), every.estimate().theta(0));
}

// The conservative value: theta in force = theta_hat exp(c sd(u)).
TEST(SeedMlEstimator, ConservativeValueIsUpperConfidenceValue) {
  const auto rec = seed_record(600, 80, 0);
  cmkf::MlEstimatorOptions o;
  o.conservative_sigmas = 2.0;
  cmkf::seed::SeedMlEstimator e(cmkf::seed::FilterParameters{}, VectorX::Constant(2, kTheta0), o);
  e.start(rec.z[0]);
  for (std::size_t k = 0; k < rec.u.size(); ++k) e.update(rec.u[k], rec.z[k + 1]);
  const auto& est = e.estimate();
  for (int a = 0; a < 2; ++a) {
    EXPECT_GT(est.theta_sd(a), 0.0);
    EXPECT_NEAR(est.theta(a), est.theta_latest(a) * std::exp(2.0 * est.theta_sd(a)),
                1e-12 * est.theta(a));
  }
}

// Adversarial data: huge innovations, constant data, alternating extremes. theta stays
// positive, finite and inside its bounds; the estimator never throws on finite data.
TEST(MlEstimator, ThetaStaysPositiveAndFiniteUnderAdversarialInputs) {
  const cmkf::seed::FilterParameters fp;
  const double lo = kTheta0 * 1e-4 * (1 - 1e-12), hi = kTheta0 * 1e4 * (1 + 1e-12);
  auto check = [&](const cmkf::NoiseEstimate& e, const char* what, int k) {
    for (int a = 0; a < 2; ++a) {
      ASSERT_TRUE(std::isfinite(e.theta(a)) && e.theta(a) > 0.0) << what << " k " << k;
      ASSERT_TRUE(std::isfinite(e.theta_latest(a)) && e.theta_latest(a) >= lo &&
                  e.theta_latest(a) <= hi)
          << what << " k " << k << ": " << e.theta_latest(a);
      ASSERT_TRUE(std::isfinite(e.theta_sd(a)) && e.theta_sd(a) > 0.0) << what << " k " << k;
    }
  };
  using Gen = std::function<void(int, cmkf::Vector<2>&, cmkf::Vector<4>&)>;
  const std::vector<std::pair<const char*, Gen>> cases = {
      {"constant",
       [](int, cmkf::Vector<2>& u, cmkf::Vector<4>& z) {
         u.setZero();
         z << 0.5, 0.0, 0.0, 0.0;
       }},
      {"huge innovations",
       [](int k, cmkf::Vector<2>& u, cmkf::Vector<4>& z) {
         u.setZero();
         z.setConstant(k % 2 ? 1e6 : -1e6);
       }},
      {"extremes",
       [](int k, cmkf::Vector<2>& u, cmkf::Vector<4>& z) {
         u.setConstant(k % 3 ? 1e150 : -1e150);
         z.setConstant(k % 2 ? 1e300 : -1e300);
       }},
      {"one outlier",
       [](int k, cmkf::Vector<2>& u, cmkf::Vector<4>& z) {
         u.setZero();
         z.setZero();
         if (k == 500) z.setConstant(1e8);
       }},
  };
  for (const auto& [what, gen] : cases) {
    cmkf::seed::SeedMlEstimator fast(fp, VectorX::Constant(2, kTheta0),
                                     cmkf::MlEstimatorOptions{.conservative_sigmas = 1.0});
    auto generic = cmkf::seed::make_ml_estimator(fp, VectorX::Constant(2, kTheta0));
    cmkf::Vector<2> u;
    cmkf::Vector<4> z;
    gen(0, u, z);
    fast.start(z);
    generic.start(z);
    for (int k = 1; k <= 3000; ++k) {
      gen(k, u, z);
      fast.update(u, z);
      generic.update(u, z);
      check(fast.estimate(), what, k);
      check(generic.estimate(), what, k);
    }
  }
  // Non-finite data is a precondition violation, not a silent corruption.
  cmkf::seed::SeedMlEstimator e(fp, VectorX::Constant(2, kTheta0));
  e.start(cmkf::Vector<4>::Zero());
  EXPECT_THROW(e.update(cmkf::Vector<2>(NAN, 0.0), cmkf::Vector<4>::Zero()), cmkf::Error);
  EXPECT_THROW(e.update(cmkf::Vector<2>::Zero(), cmkf::Vector<4>::Constant(INFINITY)), cmkf::Error);
}

TEST(MlAxisStep, TheOverflowTestFlagsOnlyTheLaneThatOverflowedAndRestartClearsIt) {
  // ml_axis_step.hpp's helpers in two lanes (as the campaign's seed kernel runs them) and in
  // double (as MlAxisEstimator does).
  using d2 = double __attribute__((vector_size(16)));
  const d2 p0[6] = {{1, 2}, {0, 0}, {0, 0}, {3, 4}, {0, 0}, {5, 6}};
  cmkf::seed::MlAxisState<d2> s;
  cmkf::seed::ml_axis_restart<d2>(s, p0, d2{7, 8}, d2{9, 10});
  EXPECT_EQ(s.x[0][1], 8.0);
  EXPECT_EQ(s.x[1][0], 9.0);
  EXPECT_EQ(s.p[5][1], 6.0);
  d2 bad = cmkf::seed::ml_axis_nonfinite(s);
  EXPECT_EQ(bad[0], 0.0);
  EXPECT_EQ(bad[1], 0.0);
  s.dp[3][1] = INFINITY;
  bad = cmkf::seed::ml_axis_nonfinite(s);
  EXPECT_EQ(bad[0], 0.0);
  EXPECT_TRUE(std::isnan(bad[1]));
  s.x[2][0] = NAN;
  bad = cmkf::seed::ml_axis_nonfinite(s);
  EXPECT_TRUE(std::isnan(bad[0]));
  cmkf::seed::MlAxisState<double> one;
  const double p0_one[6] = {1, 0, 0, 1, 0, 1};
  cmkf::seed::ml_axis_restart(one, p0_one, 1.0, 2.0);
  EXPECT_EQ(cmkf::seed::ml_axis_nonfinite(one), 0.0);
  one.dx[2] = -INFINITY;
  EXPECT_TRUE(std::isnan(cmkf::seed::ml_axis_nonfinite(one)));
}

// (GN) in four lanes (as the campaign's seed kernel runs it) equals seed::ml_gauss_newton per
// lane bit for bit: both step spaces, with and without forgetting and adaptation, and lanes
// whose score or information is NaN or infinite at some steps (refused there, and only there).
TEST(MlGaussNewton, TheStepInLanesIsTheScalarStepBitForBit) {
  using d4 = double __attribute__((vector_size(32)));
  const auto same_bits = [](double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; };
  for (const auto space : {cmkf::MlStepSpace::Linear, cmkf::MlStepSpace::Log})
    for (const double forgetting : {0.0, 0.3})
      for (const bool adapt : {true, false}) {
        cmkf::MlEstimatorOptions o;
        o.step_space = space;
        o.forgetting_initial = forgetting;
        o.adapt = adapt;
        const cmkf::seed::MlAxisBounds b{2e-7, 2e-3, std::expm1(-o.max_step),
                                         std::expm1(o.max_step)};
        cmkf::seed::MlStepBounds<d4> bl;
        std::array<cmkf::seed::MlAxisScalars, 4> one{};
        d4 theta{}, Ru{}, forget{}, score{}, refused{};
        for (int l = 0; l < 4; ++l) {
          bl.lo[l] = b.lo;
          bl.hi[l] = b.hi;
          bl.step_lo[l] = b.step_lo;
          bl.step_hi[l] = b.step_hi;
          one[l].theta = one[l].theta_used = theta[l] = 1e-6 * (1 + l);
          one[l].Ru = Ru[l] = o.prior_information;
          one[l].forget = forget[l] = o.forgetting_initial;
        }
        const auto lanes_exp = [](d4 x) {
          for (int l = 0; l < 4; ++l) x[l] = cmkf::det::exp(x[l]);
          return x;
        };
        for (int k = 0; k < 400; ++k) {
          d4 g{}, J{};
          for (int l = 0; l < 4; ++l) {
            // Scores on both sides and of every size, so that both clamps bind at times.
            g[l] = std::sin(0.37 * k + l) * std::pow(10.0, 5.0 + (k + l) % 4);
            J[l] = 1e10 * (1.1 + std::cos(0.11 * k * (l + 1)));
          }
          if (k % 7 == 3) g[k % 4] = NAN;
          if (k % 11 == 5) J[(k + 1) % 4] = INFINITY;
          if (k % 13 == 8) g[(k + 2) % 4] = -INFINITY;
          const auto used = cmkf::seed::ml_gauss_newton_step<d4>(o, bl, g, J, theta, Ru, forget,
                                                                 score, lanes_exp);
          refused = used ? refused : refused + 1.0;
          for (int l = 0; l < 4; ++l) {
            cmkf::seed::ml_gauss_newton(o, b, g[l], J[l], one[l]);
            ASSERT_TRUE(same_bits(theta[l], one[l].theta) && same_bits(Ru[l], one[l].Ru) &&
                        same_bits(forget[l], one[l].forget) && same_bits(score[l], one[l].score))
                << "step " << k << ", lane " << l << ": theta " << theta[l] << " vs "
                << one[l].theta;
            ASSERT_EQ(static_cast<std::int64_t>(refused[l]), one[l].refused);
          }
        }
        // The comparison is of steps that moved theta and of refused inputs.
        for (int l = 0; l < 4; ++l) {
          EXPECT_GT(one[l].refused, 0);
          if (adapt) {
            EXPECT_NE(one[l].theta, 1e-6 * (1 + l));
          }
        }
      }
}

TEST(MlEstimator, RejectsInvalidArguments) {
  const cmkf::seed::FilterParameters fp;
  EXPECT_THROW(cmkf::seed::SeedMlEstimator(fp, VectorX::Constant(2, -1.0)), cmkf::Error);
  EXPECT_THROW(cmkf::seed::SeedMlEstimator(fp, VectorX::Constant(3, 1e-6)), cmkf::Error);
  EXPECT_THROW(cmkf::seed::SeedMlEstimator(fp, VectorX::Constant(2, 1e-6),
                                           cmkf::MlEstimatorOptions{.max_step = 0.0}),
               cmkf::Error);
  EXPECT_THROW(cmkf::seed::make_ml_estimator(fp, VectorX::Constant(2, 0.0)), cmkf::Error);
  cmkf::seed::SeedMlEstimator e(fp, VectorX::Constant(2, 1e-6));
  EXPECT_THROW(e.update(cmkf::Vector<2>::Zero(), cmkf::Vector<4>::Zero()), cmkf::Error);
  e.start(cmkf::Vector<4>::Zero());
  EXPECT_THROW(e.start(cmkf::Vector<4>::Zero()), cmkf::Error);
}

// Short Monte Carlo of the seed scenario, 100 runs x 10 min (both axes: 200 independent
// axis-estimates, fixed seed), each estimator inside the CMKF (AdaptiveKalmanFilter accepts
// it as any NoiseEstimator). Bias: t-test; spread: (n-1) s^2 / sigma_CRB^2 ~ chi2(n-1) with the
// CRB at 10 min (0.046 relative); and the estimator's own sd(u) against the same CRB.
// Family-wise alpha = 1e-3 over the three statistical tests.
TEST(SeedMlEstimator, ShortMonteCarloMatchesCramerRaoBound) {
  const int runs = 100, steps = 6000;
  const cmkf::seed::FilterParameters fp;
  const auto model = cmkf::seed::make_model(fp);
  std::vector<double> rel, sdu;
  for (int r = 0; r < runs; ++r) {
    cmkf::seed::TruthSimulator sim({}, 424242, static_cast<std::uint64_t>(r));
    const auto init = cmkf::seed::initial_state_from_fix(fp, sim.fix());
    cmkf::AdaptiveKalmanFilter<6, 4, 2> akf(
        model, std::make_unique<cmkf::seed::SeedMlEstimator>(fp, VectorX::Constant(2, kTheta0)),
        init.x, init.P, sim.fix());
    for (int k = 0; k < steps; ++k) {
      const auto u = sim.advance();
      akf.step(u, sim.fix());
    }
    const auto& e = akf.estimator().estimate();
    for (int a = 0; a < 2; ++a) {
      rel.push_back(e.theta_latest(a) / kTruth - 1.0);
      sdu.push_back(e.theta_sd(a));
    }
  }
  const int n = static_cast<int>(rel.size());
  double mean = 0, var = 0, msd = 0;
  for (int i = 0; i < n; ++i) {
    mean += rel[static_cast<std::size_t>(i)];
    msd += sdu[static_cast<std::size_t>(i)];
  }
  mean /= n;
  msd /= n;
  for (double x : rel) var += (x - mean) * (x - mean);
  var /= (n - 1);
  std::cout << "  " << n << " axis-estimates at 10 min: relative bias " << mean << ", sd "
            << std::sqrt(var) << " (CRB " << kCrbRel10min << "), mean sd(u) " << msd << "\n";
  const double alpha = 1e-3 / 3;
  boost::math::students_t_distribution<> t(n - 1);
  EXPECT_LT(std::abs(mean) / std::sqrt(var / n), boost::math::quantile(t, 1 - alpha / 2));
  boost::math::chi_squared_distribution<> chi(n - 1);
  const double stat = (n - 1) * var / (kCrbRel10min * kCrbRel10min);
  EXPECT_GT(stat, boost::math::quantile(chi, alpha / 2));
  EXPECT_LT(stat, boost::math::quantile(chi, 1 - alpha / 2));
  // The estimator's own uncertainty: the accumulated expected information is (nearly) data
  // independent; its mean over runs is within 5% of the bound (measured: < 2%).
  EXPECT_NEAR(msd / kCrbRel10min, 1.0, 0.05);
}

}  // namespace
