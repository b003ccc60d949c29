#include <gtest/gtest.h>

#include <boost/math/quadrature/gauss_kronrod.hpp>
#include <unsupported/Eigen/MatrixFunctions>

#include "cmkf/seed_model.hpp"
#include "test_helpers.hpp"

namespace {

using namespace cmkf::seed;

TEST(SeedModel, TruthTransitionIsMatrixExponential) {
  for (double dt : {0.01, 0.1, 1.0}) {
    for (double tau : {10.0, 3600.0}) {
      Eigen::Matrix3d A;
      A << 0, 1, 0, 0, 0, 0, 0, 0, -1.0 / tau;
      const Eigen::Matrix3d expected = (A * dt).exp();
      EXPECT_MATRIX_NEAR(expected, truth_axis_transition(dt, tau), 1e-15);
    }
  }
}

TEST(SeedModel, FilterTransitionAbsorbsBiasInput) {
  // (F - Fh) x = Gh T b  (docs/math.md, "The seed model and the Q_a correction").
  const double T = 0.1, tau = 3600.0;
  const Eigen::Matrix3d d = truth_axis_transition(T, tau) - filter_axis_transition(T, tau);
  const Eigen::Vector3d Gh(T / 2, 1.0, 0.0);
  Eigen::Matrix3d expected = Eigen::Matrix3d::Zero();
  expected.col(2) = Gh * T;
  EXPECT_MATRIX_NEAR(expected, d, 1e-17);
}

TEST(SeedModel, BiasNoiseEqualsItsIntegral) {
  // Q_b = int_0^T e^{-2s/tau} (2 sigma^2 / tau) ds, the discretised PSD of paper eqs. (3), (7).
  for (double tau : {1.0, 100.0, 3600.0}) {
    const double T = 0.1, sigma = 1e-3;
    const double integral = boost::math::quadrature::gauss_kronrod<double, 15>::integrate(
        [&](double s) { return std::exp(-2.0 * s / tau) * 2.0 * sigma * sigma / tau; }, 0.0, T);
    EXPECT_NEAR(bias_noise_variance(T, tau, sigma), integral, 1e-14 * integral);
  }
  EXPECT_NEAR(bias_noise_variance(0.1, 3600.0, 1e-3), 5.55e-11, 0.01e-11);  // the seed's value
}

TEST(SeedModel, QaBasisIsCovarianceOfGhTimesNoise) {
  // Q_a = Gh (S_v T) Gh^T for the corrected form (docs/math.md, "The seed model and the Q_a correction"); the paper's form differs only in (1,1).
  const double T = 0.1;
  const Eigen::Vector3d Gh(T / 2, 1.0, 0.0);
  EXPECT_MATRIX_NEAR(Eigen::Matrix3d(Gh * T * Gh.transpose()), qa_axis_basis(T, QaForm::Note),
                     1e-18);
  Eigen::Matrix3d paper = qa_axis_basis(T, QaForm::Note);
  paper(0, 0) = T * T * T / 3.0;
  EXPECT_MATRIX_NEAR(paper, qa_axis_basis(T, QaForm::Paper), 0.0);
}

TEST(SeedModel, TwoAxisModelIsBlockDiagonal) {
  FilterParameters p;
  p.tau = {1800.0, 5400.0};
  p.R_diag = {1e-8, 2e-6, 3e-8, 4e-6};
  const auto m = make_model(p);
  EXPECT_MATRIX_NEAR(filter_axis_transition(0.1, 5400.0), (m.F().block<3, 3>(3, 3)), 0.0);
  EXPECT_MATRIX_NEAR(Eigen::Matrix3d::Zero(), (m.F().block<3, 3>(0, 3)), 0.0);
  EXPECT_EQ(m.R()(3, 3), 4e-6);
  EXPECT_EQ((m.Phi()[0].block<3, 3>(3, 3).norm()), 0.0);
  EXPECT_EQ((m.Phi()[1].block<3, 3>(0, 0).norm()), 0.0);
  EXPECT_NEAR(m.Q0()(5, 5), bias_noise_variance(0.1, 5400.0, 1e-3), 0.0);
}

TEST(SeedModel, ValidatesParameters) {
  FilterParameters p;
  p.dt = 0.0;
  EXPECT_THROW(make_model(p), cmkf::Error);
  p = {};
  p.tau[1] = -1.0;
  EXPECT_THROW(make_model(p), cmkf::Error);
  p = {};
  p.R_diag[2] = 0.0;
  EXPECT_THROW(make_model(p), cmkf::Error);
  p = {};
  p.sigma_ss[0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(make_model(p), cmkf::Error);
}

TEST(SeedModel, InitialStateFromFirstFix) {
  const auto s = initial_state_from_fix({}, Eigen::Vector4d(1, 2, 3, 4));
  EXPECT_MATRIX_NEAR((Eigen::Matrix<double, 6, 1>() << 1, 2, 0, 3, 4, 0).finished(), s.x, 0.0);
  EXPECT_EQ(s.P(2, 2), 1e-6);
  EXPECT_EQ(s.P(0, 0), 1e-8);
}

}  // namespace
