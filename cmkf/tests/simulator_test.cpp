#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "cmkf/seed_model.hpp"
#include "cmkf/simulator.hpp"
#include "test_helpers.hpp"

namespace {

using cmkf::seed::TruthParameters;
using cmkf::seed::TruthSimulator;

TEST(Simulator, DeterministicPerSeedAndRun) {
  TruthSimulator a({}, 9, 3), b({}, 9, 3), c({}, 9, 4);
  for (int k = 0; k < 1000; ++k) {
    const auto ua = a.advance(), ub = b.advance(), uc = c.advance();
    ASSERT_EQ(ua, ub);
    ASSERT_EQ(a.fix(), b.fix());
    ASSERT_EQ(a.state(), b.state());
    if (k == 0) {
      EXPECT_NE(ua, uc);
    }
  }
}

TEST(Simulator, NoiselessProfileFollowsTheTableCircle) {
  TruthParameters p;
  p.S_v = {0.0, 0.0};
  p.sigma_ss = {1e-300, 1e-300};
  TruthSimulator s(p, 1, 0);
  EXPECT_NEAR(s.state()(0), 0.5, 1e-12);
  EXPECT_NEAR(s.state()(4), 0.5 * 2 * std::numbers::pi / 20.0, 1e-12);
  // Reference recording, first step: r_x(0.1) = 0.5 + a T^2/2, v_x(0.1) = a T.
  s.advance();
  EXPECT_NEAR(s.state()(0), 0.49975325989, 1e-11);
  EXPECT_NEAR(s.state()(1), -0.00493480220054, 1e-13);
  // One period later: the held-acceleration trajectory drifts from the circle exactly as the
  // independent reference recording's truth does (truth.csv, t = 20).
  for (int k = 1; k < 200; ++k) s.advance();
  EXPECT_NEAR(s.time(), 20.0, 1e-12);
  EXPECT_NEAR(s.state()(0), 0.450651977995, 1e-11);
  EXPECT_NEAR(s.state()(3), 0.000258389889377, 1e-13);
  EXPECT_NEAR(s.state()(4), 0.157079632679, 1e-12);
}

TEST(Simulator, InputIsDeltaVPlusBiasPlusNoise) {
  TruthParameters p;
  p.S_v = {0.0, 0.0};
  TruthSimulator s(p, 2, 0);
  for (int k = 0; k < 10; ++k) {
    const Eigen::Vector2d a = s.acceleration();
    const double bx = s.state()(2), by = s.state()(5);
    const auto u = s.advance();
    EXPECT_NEAR(u(0), 0.1 * a(0) + 0.1 * bx, 1e-15);
    EXPECT_NEAR(u(1), 0.1 * a(1) + 0.1 * by, 1e-15);
  }
}

TEST(Simulator, RejectsInvalidParameters) {
  TruthParameters p;
  p.S_v[0] = -1.0;
  EXPECT_THROW(TruthSimulator(p, 0, 0), cmkf::Error);
  p = {};
  p.profile.period = 0.0;
  EXPECT_THROW(TruthSimulator(p, 0, 0), cmkf::Error);
}

// Noise levels: the empirical variances of the VRW, bias increments and fix noise match the
// model (each a chi-square bound at alpha = 1e-6 on 20 000 samples).
TEST(Simulator, NoiseVariancesMatchModel) {
  TruthParameters p;
  TruthSimulator s(p, 77, 0);
  const int K = 20000;
  double su = 0.0, sw = 0.0, sr = 0.0;
  for (int k = 0; k < K; ++k) {
    const Eigen::Vector2d a = s.acceleration();
    const double b = s.state()(2);
    const auto u = s.advance();
    const double nu = u(0) - 0.1 * a(0) - 0.1 * b;
    const double w = s.state()(2) - std::exp(-0.1 / 3600.0) * b;
    su += nu * nu;
    sw += w * w;
    sr += std::pow(s.fix()(0) - s.state()(0), 2);
  }
  // Var of a sample variance of normals: 2 sigma^4 / K; 5 standard errors.
  auto near = [&](double sum, double var) {
    EXPECT_NEAR(sum / K, var, 5 * var * std::sqrt(2.0 / K));
  };
  near(su, 1e-6 * 0.1);
  near(sw, cmkf::seed::bias_noise_variance(0.1, 3600.0, 1e-3));
  near(sr, 1e-8);
}

TEST(Simulator, FixDelayReportsEarlierFix) {
  TruthParameters p;
  TruthSimulator plain(p, 21, 0);
  p.fix_delay = 1;
  TruthSimulator delayed(p, 21, 0);
  Eigen::Vector4d previous = plain.fix();
  EXPECT_EQ(delayed.fix(), plain.fix());  // k = 0: z_0
  for (int k = 0; k < 50; ++k) {
    plain.advance();
    delayed.advance();
    EXPECT_EQ(delayed.fix(), previous) << "k = " << k + 1;
    EXPECT_EQ(delayed.state(), plain.state());
    previous = plain.fix();
  }
}

// Student-t VRW: same variance as the Gaussian one, excess kurtosis 6 / (4 - 4) is infinite
// for nu = 4, so check the variance and that the tails are heavier (sample kurtosis > 4).
TEST(Simulator, StudentTVrwHasModelVarianceAndHeavyTails) {
  TruthParameters p;
  p.vrw_shape = cmkf::seed::NoiseShape::StudentT4;
  TruthSimulator s(p, 33, 0);
  const int K = 200000;
  double m2 = 0.0, m4 = 0.0;
  for (int k = 0; k < K; ++k) {
    const Eigen::Vector2d a = s.acceleration();
    const double b = s.state()(2);
    const auto u = s.advance();
    const double nu = (u(0) - 0.1 * a(0) - 0.1 * b) / std::sqrt(1e-7);
    m2 += nu * nu;
    m4 += nu * nu * nu * nu;
  }
  m2 /= K;
  m4 /= K;
  // Var of the sample variance of t4 is infinite in theory; 5% is ~10 sd of a Gaussian sample
  // and comfortably above the t4 fluctuation seen at this size for a fixed seed.
  EXPECT_NEAR(m2, 1.0, 0.05);
  EXPECT_GT(m4 / (m2 * m2), 4.0);
}

}  // namespace
