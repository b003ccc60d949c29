// Whittle Fisher information and Cramer-Rao bound (cmkf/fisher.hpp) against independent
// computations: the exact Fisher information of finite records (finite differences of the exact
// Gaussian log-likelihood), closed forms, an independent quadrature, and the seed scenario.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cmath>
#include <functional>
#include <numbers>
#include <string>
#include <vector>

#include "cmkf/fisher.hpp"
#include "cmkf/random.hpp"
#include "cmkf/seed_model.hpp"
#include "test_helpers.hpp"

namespace {

using cmkf::DynamicModel;
using cmkf::MatrixX;
using cmkf::VectorX;

constexpr double kPi = std::numbers::pi;

// ---------------------------------------------------------------------------------------------
// Independent exact Fisher information of a finite Gaussian record.

using SigmaFunction = std::function<MatrixX(const VectorX&)>;

/// Block Toeplitz covariance of a stationary record y_1..y_K from its autocovariances
/// gamma[h] = E[y_{k+h} y_k^T], h = 0..L (zero beyond).
MatrixX block_toeplitz(const std::vector<MatrixX>& gamma, int K) {
  const auto m = gamma[0].rows();
  MatrixX S = MatrixX::Zero(K * m, K * m);
  for (int k = 0; k < K; ++k)
    for (int l = 0; l <= k; ++l) {
      const auto h = static_cast<std::size_t>(k - l);
      if (h >= gamma.size()) continue;
      S.block(k * m, l * m, m, m) = gamma[h];
      if (h > 0) S.block(l * m, k * m, m, m) = gamma[h].transpose();
    }
  return S;
}

/// Stationary state covariance: P = F P F^T + Q, by the Kronecker form (I - F (x) F) vec P =
/// vec Q (independent of the library).
MatrixX discrete_lyapunov(const MatrixX& F, const MatrixX& Q) {
  const auto n = F.rows();
  MatrixX kron(n * n, n * n);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j) kron.block(i * n, j * n, n, n) = F(i, j) * F;
  const MatrixX A = MatrixX::Identity(n * n, n * n) - kron;
  const VectorX vecQ = Q.reshaped();
  const VectorX vecP = A.partialPivLu().solve(vecQ);
  MatrixX P = vecP.reshaped(n, n);
  return 0.5 * (P + P.transpose());
}

/// Exact covariance of z_1..z_K for a stable system started in its stationary distribution:
/// E[z_{k+h} z_k^T] = H F^h P H^T + [h = 0] R.
MatrixX stationary_record_covariance(const MatrixX& F, const MatrixX& H, const MatrixX& Q,
                                     const MatrixX& R, int K) {
  const MatrixX P = discrete_lyapunov(F, Q);
  std::vector<MatrixX> gamma;
  MatrixX Fh = MatrixX::Identity(F.rows(), F.cols());
  for (int h = 0; h < K; ++h) {
    gamma.push_back(H * Fh * P * H.transpose());
    Fh = F * Fh;
  }
  gamma[0] += R;
  return block_toeplitz(gamma, K);
}

/// Exact Fisher information of the record with covariance Sigma(theta), as the negative Hessian
/// at theta0 of the expected log-likelihood
///     l(theta) = E_theta0[log L(theta)] = -1/2 [log det Sigma(theta) + tr(Sigma(theta)^-1
///     Sigma(theta0))] + const,
/// by central differences with steps h_i = rel_step |theta0_i| and 2 h_i, Richardson-combined
/// (truncation O(h^4)). Uses nothing from the library but its model's matrices.
MatrixX record_information(const SigmaFunction& sigma, const VectorX& theta0, double rel_step) {
  const MatrixX S0 = sigma(theta0);
  const Eigen::LLT<MatrixX> llt0(S0);
  EXPECT_EQ(llt0.info(), Eigen::Success);
  const MatrixX L0 = llt0.matrixL();
  auto ell = [&](const VectorX& th) {
    const Eigen::LLT<MatrixX> llt(sigma(th));
    EXPECT_EQ(llt.info(), Eigen::Success);
    const double logdet = 2.0 * llt.matrixLLT().diagonal().array().log().sum();
    // tr(Sigma^-1 Sigma0) = ||L^-1 L0||_F^2.
    const MatrixX X = llt.matrixL().solve(L0);
    return -0.5 * (logdet + X.squaredNorm());
  };
  const auto p = theta0.size();
  const double l0 = ell(theta0);
  auto hessian = [&](double scale) {
    MatrixX Hs(p, p);
    for (Eigen::Index i = 0; i < p; ++i) {
      const double hi = scale * rel_step * std::abs(theta0(i));
      VectorX tp = theta0, tm = theta0;
      tp(i) += hi;
      tm(i) -= hi;
      Hs(i, i) = (ell(tp) - 2.0 * l0 + ell(tm)) / (hi * hi);
      for (Eigen::Index j = 0; j < i; ++j) {
        const double hj = scale * rel_step * std::abs(theta0(j));
        VectorX pp = theta0, pm = theta0, mp = theta0, mm = theta0;
        pp(i) += hi, pp(j) += hj;
        pm(i) += hi, pm(j) -= hj;
        mp(i) -= hi, mp(j) += hj;
        mm(i) -= hi, mm(j) -= hj;
        Hs(i, j) = Hs(j, i) = (ell(pp) - ell(pm) - ell(mp) + ell(mm)) / (4.0 * hi * hj);
      }
    }
    return Hs;
  };
  return -(4.0 * hessian(1.0) - hessian(2.0)) / 3.0;
}

/// max_ij |A_ij - B_ij| / sqrt(B_ii B_jj): scale-free distance between information matrices.
double normalised_distance(const MatrixX& A, const MatrixX& B) {
  double worst = 0.0;
  for (Eigen::Index i = 0; i < A.rows(); ++i)
    for (Eigen::Index j = 0; j < A.cols(); ++j)
      worst = std::max(worst, std::abs(A(i, j) - B(i, j)) / std::sqrt(B(i, i) * B(j, j)));
  return worst;
}

/// Per-sample information from two record lengths: (I(2K) - I(K)) / K. The edge terms (the
/// start-up of the record, O(1) in K) cancel; what remains decays like rho^K, rho < 1 the
/// largest modulus of the poles and spectral-factor zeros of the record's process.
MatrixX per_sample_information(const std::function<MatrixX(const VectorX&, int)>& sigma,
                               const VectorX& theta0, int K) {
  const double rel_step = 5e-3;
  const MatrixX IK =
      record_information([&](const VectorX& t) { return sigma(t, K); }, theta0, rel_step);
  const MatrixX I2K =
      record_information([&](const VectorX& t) { return sigma(t, 2 * K); }, theta0, rel_step);
  return (I2K - IK) / K;
}

// ---------------------------------------------------------------------------------------------
// Random small stable systems (project's deterministic random stream, fixed seeds).

struct RandomSystem {
  DynamicModel model;
  VectorX theta;
};

/// Spectral radius `radius`, or uniform in [0.3, 0.9] when radius is 0.
RandomSystem random_stable_system(int n, int m, int p, std::uint64_t seed, double radius = 0.0) {
  cmkf::RandomStream rng({seed, 0, 0});
  auto normal = [&](Eigen::Index r, Eigen::Index c) {
    MatrixX a(r, c);
    for (Eigen::Index j = 0; j < c; ++j)
      for (Eigen::Index i = 0; i < r; ++i) a(i, j) = rng.normal();
    return a;
  };
  MatrixX F = normal(n, n);
  const double rho = Eigen::EigenSolver<MatrixX>(F, false).eigenvalues().cwiseAbs().maxCoeff();
  const double target = 0.3 + 0.6 * rng.uniform();
  F *= (radius > 0.0 ? radius : target) / rho;
  const MatrixX H = normal(m, n);
  std::vector<MatrixX> Phi;
  for (int i = 0; i < p; ++i) {
    const MatrixX A = normal(n, n);
    Phi.push_back(A * A.transpose() / n);
  }
  const MatrixX Br = normal(m, m);
  const MatrixX R = 0.5 * Br * Br.transpose() / m + 0.2 * MatrixX::Identity(m, m);
  const MatrixX Q0 = 0.05 * MatrixX::Identity(n, n);
  VectorX theta(p);
  for (int i = 0; i < p; ++i) theta(i) = 0.5 + 1.5 * rng.uniform();
  return {DynamicModel(F, MatrixX::Zero(n, 1), H, Q0, Phi, R), theta};
}

// ---------------------------------------------------------------------------------------------
// (a) Random stable systems: Whittle against the exact record information.

struct StableCase {
  int n, m, p;
  std::uint64_t seed;
  double radius = 0.0;  ///< 0: random in [0.3, 0.9]
};

class WhittleVsExactRecord : public ::testing::TestWithParam<StableCase> {};

// K = 100, 2K = 200 (records of up to 400 scalars). The edge terms are exponentially small
// here: the analytic record information 1/2 tr(Sigma^-1 Sigma_i Sigma^-1 Sigma_j) gives
// (I(2K) - I(K)) / K equal to the Whittle value to ~1e-14 already at K = 30 (checked while
// writing this test). What remains is the finite-difference error: roundoff ~eps |l| / h^2
// (|l| ~ the record length) and Richardson truncation O(h^4), balanced at h = 5e-3 theta to
// ~1e-8 (measured 1e-9 .. 1e-7 over these systems). Tolerance 1e-6 normalised.
TEST_P(WhittleVsExactRecord, PerSampleInformationMatches) {
  const StableCase c = GetParam();
  const RandomSystem sys = random_stable_system(c.n, c.m, c.p, c.seed, c.radius);
  const DynamicModel& model = sys.model;
  const auto fisher = cmkf::whittle_fisher_information(model, sys.theta);
  ASSERT_TRUE(fisher.converged) << fisher.message;
  ASSERT_TRUE(fisher.identifiable) << fisher.message;
  EXPECT_LE(fisher.spectral_radius, 0.9 + 1e-12);
  const int K = 100;
  const MatrixX exact = per_sample_information(
      [&](const VectorX& t, int k) {
        return stationary_record_covariance(model.F(), model.H(), model.Q(t), model.R(), k);
      },
      sys.theta, K);
  const double d = normalised_distance(exact, fisher.information);
  RecordProperty("normalised_distance", std::to_string(d));
  std::printf("  n=%d m=%d p=%d rho=%.3f: |(I(2K)-I(K))/K - I_whittle| = %.2e (normalised)\n", c.n,
              c.m, c.p, fisher.spectral_radius, d);
  EXPECT_LT(d, 1e-6) << "exact:\n" << exact << "\nWhittle:\n" << fisher.information;
}

INSTANTIATE_TEST_SUITE_P(Fisher, WhittleVsExactRecord,
                         ::testing::Values(StableCase{1, 1, 1, 101}, StableCase{1, 2, 1, 102},
                                           StableCase{2, 1, 1, 103}, StableCase{2, 1, 2, 104},
                                           StableCase{2, 2, 2, 105}, StableCase{3, 1, 2, 106},
                                           StableCase{3, 2, 1, 107}, StableCase{3, 2, 2, 108},
                                           StableCase{2, 2, 2, 109, 0.9},
                                           StableCase{3, 1, 1, 110, 0.9}));

// The finite-difference helper itself against the analytic exact information of a Gaussian
// record, 1/2 tr(Sigma^-1 Sigma_i Sigma^-1 Sigma_j) (Sigma is affine in theta, so Sigma_i is
// exact): confirms the helper's accuracy that the tolerance above relies on.
TEST(Fisher, FiniteDifferenceHelperMatchesAnalyticRecordInformation) {
  const RandomSystem sys = random_stable_system(2, 2, 2, 105);
  const DynamicModel& model = sys.model;
  const int K = 60;
  auto sigma = [&](const VectorX& t) {
    return stationary_record_covariance(model.F(), model.H(), model.Q(t), model.R(), K);
  };
  const MatrixX fd = record_information(sigma, sys.theta, 5e-3);
  const MatrixX S = sigma(sys.theta);
  std::vector<MatrixX> dS;
  for (int i = 0; i < 2; ++i) {
    VectorX e = VectorX::Zero(2);
    e(i) = 1.0;
    dS.push_back(sigma(sys.theta + e) - S);  // exact: Sigma is affine in theta
  }
  const Eigen::LLT<MatrixX> llt(S);
  MatrixX analytic(2, 2);
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j)
      analytic(i, j) = 0.5 * (llt.solve(dS[static_cast<std::size_t>(i)]) *
                              llt.solve(dS[static_cast<std::size_t>(j)]))
                                 .trace();
  EXPECT_LT(normalised_distance(fd, analytic), 1e-8) << fd << "\n" << analytic;
}

// ---------------------------------------------------------------------------------------------
// (b) Closed form: scalar AR(1) plus noise, x' = a x + xi (Var q = theta), z = x + eta (Var r).
// S(w) = q / |e^{iw} - a|^2 + r, dS/dq = 1 / |e^{iw} - a|^2, so the integrand is
// 1 / (A - B cos w)^2 with A = q + r (1 + a^2), B = 2 r a, and
//     I = 1/(4 pi) int dw / (A - B cos w)^2 = A / (2 (A^2 - B^2)^(3/2)).
// a = 1 is the local-level (random walk plus noise) model: part of the unit-circle tests below.
double ar1_plus_noise_information(double a, double q, double r) {
  const double A = q + r * (1.0 + a * a), B = 2.0 * r * a;
  return A / (2.0 * std::pow(A * A - B * B, 1.5));
}

DynamicModel scalar_model(double a, double r) {
  return DynamicModel(MatrixX::Constant(1, 1, a), MatrixX::Zero(1, 1), MatrixX::Identity(1, 1),
                      MatrixX::Zero(1, 1), {MatrixX::Identity(1, 1)}, MatrixX::Constant(1, 1, r));
}

TEST(Fisher, Ar1PlusNoiseMatchesClosedForm) {
  for (double a : {0.0, 0.7, -0.5, 0.95, 0.9999}) {
    for (double q : {0.1, 1.0}) {
      const double r = 0.5;
      const auto fisher =
          cmkf::whittle_fisher_information(scalar_model(a, r), VectorX::Constant(1, q));
      const double expected = ar1_plus_noise_information(a, q, r);
      EXPECT_NEAR(fisher.information(0, 0), expected, 1e-10 * expected)
          << "a = " << a << ", q = " << q << "; " << fisher.message;
    }
  }
  // No measurement noise, a = 0: z is white with variance q, I = 1 / (2 q^2).
  const auto white =
      cmkf::whittle_fisher_information(scalar_model(0.0, 1e-12), VectorX::Constant(1, 2.0));
  EXPECT_NEAR(white.information(0, 0), 1.0 / 8.0, 1e-9);
}

// ---------------------------------------------------------------------------------------------
// 3. F with eigenvalues on the unit circle.

// Local level: x' = x + xi, z = x + eta. The differenced series y_k = z_k - z_{k-1} = xi_{k-1} +
// eta_k - eta_{k-1} is a stationary MA(1) with spectrum q + r |1 - e^{-iw}|^2 = q + 2r - 2r cos w:
// closed form (A = q + 2r, B = 2r, the AR(1) formula at a = 1), and the exact information of
// the differenced record (tridiagonal Toeplitz covariance) by finite differences.
TEST(Fisher, LocalLevelMatchesDifferencedSeries) {
  for (double q : {0.05, 1.0}) {
    const double r = 0.5;
    const auto fisher =
        cmkf::whittle_fisher_information(scalar_model(1.0, r), VectorX::Constant(1, q));
    EXPECT_EQ(fisher.unit_circle_eigenvalues, 1);
    const double closed = ar1_plus_noise_information(1.0, q, r);
    EXPECT_NEAR(fisher.information(0, 0), closed, 1e-10 * closed) << fisher.message;
    const MatrixX exact = per_sample_information(
        [&](const VectorX& t, int K) {
          return block_toeplitz(
              {MatrixX::Constant(1, 1, t(0) + 2.0 * r), MatrixX::Constant(1, 1, -r)}, K);
        },
        VectorX::Constant(1, q), 100);
    EXPECT_LT(normalised_distance(exact, fisher.information), 1e-6)
        << exact << " vs " << fisher.information;
  }
}

// Fully measured state (H = I): y_k = z_k - F z_{k-1} = xi_{k-1} + eta_k - F eta_{k-1} is a
// stationary MA(1) for ANY F, with Gamma(0) = Q + R + F R F^T, Gamma(1) = -F R; its exact
// record information by finite differences. Q(theta) is positive definite, so the spectrum of y
// is positive definite on the whole circle (no zero at the unit-circle angles).
struct UnitCircleCase {
  std::string name;
  MatrixX F;
  std::vector<MatrixX> Phi;
  VectorX theta;
};

UnitCircleCase double_integrator() {
  // Jordan block (double eigenvalue 1), theta = (S_v of a Q_a-type basis, position noise).
  MatrixX F(2, 2), Qa(2, 2), Pr = MatrixX::Zero(2, 2);
  F << 1.0, 1.0, 0.0, 1.0;
  Qa << 0.25, 0.5, 0.5, 1.0;
  Pr(0, 0) = 1.0;
  return {"double_integrator", F, {Qa, Pr}, (VectorX(2) << 0.8, 0.3).finished()};
}

UnitCircleCase seed_like_axis() {
  // The seed's filter transition with T = 0.5, tau = 2 (double eigenvalue 1, phi = 0.78),
  // theta = (S_v on the T^3/4 basis, bias noise variance).
  const auto axis = cmkf::seed::make_axis_model(0.5, 2.0, 1.0, 0.05, 0.1, cmkf::seed::QaForm::Note);
  MatrixX Lb = MatrixX::Zero(3, 3);
  Lb(2, 2) = 1.0;
  return {"seed_like_axis", axis.F(), {axis.Phi()[0], Lb}, (VectorX(2) << 1.0, 0.4).finished()};
}

UnitCircleCase rotation() {
  // Undamped rotation by 1 rad per step: eigenvalues e^{+-i} on the circle away from w = 0.
  MatrixX F(2, 2);
  F << std::cos(1.0), -std::sin(1.0), std::sin(1.0), std::cos(1.0);
  MatrixX P1 = MatrixX::Zero(2, 2), P2 = MatrixX::Zero(2, 2);
  P1(0, 0) = 1.0;
  P2(1, 1) = 1.0;
  return {"rotation", F, {P1, P2}, (VectorX(2) << 0.6, 1.2).finished()};
}

class UnitCircleFullyMeasured : public ::testing::TestWithParam<UnitCircleCase> {};

TEST_P(UnitCircleFullyMeasured, WhittleMatchesDifferencedRecord) {
  const UnitCircleCase& c = GetParam();
  const auto n = c.F.rows();
  const MatrixX Q0 = 0.1 * MatrixX::Identity(n, n);
  const MatrixX R = 0.3 * MatrixX::Identity(n, n) + 0.05 * MatrixX::Ones(n, n);
  const DynamicModel model(c.F, MatrixX::Zero(n, 1), MatrixX::Identity(n, n), Q0, c.Phi, R);
  const auto fisher = cmkf::whittle_fisher_information(model, c.theta);
  ASSERT_TRUE(fisher.identifiable) << fisher.message;
  EXPECT_GE(fisher.unit_circle_eigenvalues, 1) << fisher.message;
  const MatrixX exact = per_sample_information(
      [&](const VectorX& t, int K) {
        const MatrixX Q = model.Q(t);
        return block_toeplitz({Q + R + c.F * R * c.F.transpose(), -c.F * R}, K);
      },
      c.theta, 100);
  const double d = normalised_distance(exact, fisher.information);
  std::printf("  %s: |(I(2K)-I(K))/K - I_whittle| = %.2e (normalised)\n", c.name.c_str(), d);
  EXPECT_LT(d, 1e-6) << "exact:\n" << exact << "\nWhittle:\n" << fisher.information;
}

INSTANTIATE_TEST_SUITE_P(Fisher, UnitCircleFullyMeasured,
                         ::testing::Values(double_integrator(), seed_like_axis(), rotation()),
                         [](const auto& param_info) { return param_info.param.name; });

// The seed's own structure (position and velocity measured, bias not) with its stationary transform
// (docs/math.md, "Whittle Fisher information and the Cramer-Rao bound"): y_k = z_k - F_rv z_{k-1}
// ("differenced fixes minus the integrated delta-v") = f_b b_{k-1} + xi_rv,k-1 + eta_k - F_rv
// eta_{k-1}, f_b = (-T^2/2, -T), b the stationary AR(1) bias. Its autocovariance: f_b f_b^T
// sigma_b^2 phi^h plus the MA(1) terms.
TEST(Fisher, SeedAxisStructureMatchesNoteTransform) {
  const double T = 0.5, tau = 2.0;
  const auto axis = cmkf::seed::make_axis_model(T, tau, 1.0, 0.05, 0.1, cmkf::seed::QaForm::Note);
  MatrixX Lb = MatrixX::Zero(3, 3);
  Lb(2, 2) = 1.0;
  const DynamicModel model(axis.F(), axis.B(), axis.H(), MatrixX::Zero(3, 3),
                           {MatrixX(axis.Phi()[0]), Lb}, axis.R());
  const VectorX theta = (VectorX(2) << 1.0, 0.4).finished();
  const auto fisher = cmkf::whittle_fisher_information(model, theta);
  ASSERT_TRUE(fisher.identifiable) << fisher.message;
  EXPECT_EQ(fisher.unit_circle_eigenvalues, 2);
  const MatrixX Frv = axis.F().topLeftCorner(2, 2);
  const MatrixX fb = axis.F().topRightCorner(2, 1);
  const double phi = axis.F()(2, 2);
  const MatrixX R = axis.R();
  const MatrixX exact = per_sample_information(
      [&](const VectorX& t, int K) {
        const MatrixX Q = model.Q(t);
        const double var_b = Q(2, 2) / (1.0 - phi * phi);
        std::vector<MatrixX> gamma;
        for (int h = 0; h < K; ++h) gamma.push_back(fb * fb.transpose() * var_b * std::pow(phi, h));
        gamma[0] += Q.topLeftCorner(2, 2) + R + Frv * R * Frv.transpose();
        gamma[1] += -Frv * R;
        return block_toeplitz(gamma, K);
      },
      theta, 100);
  const double d = normalised_distance(exact, fisher.information);
  std::printf("  seed axis structure: |(I(2K)-I(K))/K - I_whittle| = %.2e (normalised)\n", d);
  EXPECT_LT(d, 1e-6) << "exact:\n" << exact << "\nWhittle:\n" << fisher.information;
}

// ---------------------------------------------------------------------------------------------
// (c) The seed scenario (docs/math.md, "Seed scenario reference figures").

cmkf::seed::FilterParameters seed_scenario() { return {}; }  // T 0.1, tau 3600, sigma 1e-3, R
VectorX seed_theta() { return VectorX::Constant(2, 1e-6); }

/// Independent quadrature: composite midpoint rule on [0, pi] with one cell [0, w0], Ng
/// geometric cells on [w0, w1] and Nu uniform cells on [w1, pi]; Richardson on (N, 2N) cells
/// (midpoint error O(h^2)). Nodes never hit w = 0.
MatrixX graded_midpoint(const DynamicModel& model, const VectorX& theta, int Ng, int Nu) {
  auto rule = [&](int scale) {
    const double w0 = 1e-9, w1 = 0.05;
    std::vector<double> edges{0.0};
    const int ng = Ng * scale, nu = Nu * scale;
    for (int k = 0; k <= ng; ++k) edges.push_back(w0 * std::pow(w1 / w0, double(k) / ng));
    for (int k = 1; k <= nu; ++k) edges.push_back(w1 + (kPi - w1) * k / nu);
    MatrixX sum = MatrixX::Zero(theta.size(), theta.size());
    for (std::size_t k = 0; k + 1 < edges.size(); ++k) {
      const double a = edges[k], b = edges[k + 1];
      sum += (b - a) * cmkf::whittle_integrand(model, theta, 0.5 * (a + b));
    }
    return MatrixX(sum / (2.0 * kPi));
  };
  return (4.0 * rule(2) - rule(1)) / 3.0;
}

TEST(FisherSeed, QuadratureConvergesAndMatchesIndependentRule) {
  const DynamicModel model = cmkf::to_dynamic(cmkf::seed::make_model(seed_scenario()));
  const auto fisher = cmkf::whittle_fisher_information(model, seed_theta());
  ASSERT_TRUE(fisher.converged) << fisher.message;
  EXPECT_LE(fisher.error_estimate, 1e-10);
  EXPECT_EQ(fisher.unit_circle_eigenvalues, 4);  // the double eigenvalue 1 of each axis
  // Refined grid: tighter tolerance, 8x the base panels, finer grading, deeper toward w = 0.
  cmkf::WhittleOptions fine;
  fine.relative_tolerance = 1e-13;
  fine.base_panels = 64;
  fine.grading_ratio = 2.0;
  fine.min_feature_width = 1e-13;
  const auto refined = cmkf::whittle_fisher_information(model, seed_theta(), fine);
  ASSERT_TRUE(refined.converged) << refined.message;
  const double d_refined = normalised_distance(fisher.information, refined.information);
  // Independent graded midpoint rule (Richardson, 2 x (2400 + 2400) cells).
  const MatrixX midpoint = graded_midpoint(model, seed_theta(), 1200, 1200);
  const double d_mid = normalised_distance(fisher.information, midpoint);
  std::printf("  seed: default vs refined %.2e, vs graded midpoint %.2e; %s\n", d_refined, d_mid,
              fisher.message.c_str());
  EXPECT_LT(d_refined, 1e-10);
  EXPECT_LT(d_mid, 1e-7);
}

TEST(FisherSeed, SymmetricPositiveDefiniteAndAxesDecoupled) {
  const DynamicModel model = cmkf::to_dynamic(cmkf::seed::make_model(seed_scenario()));
  const auto fisher = cmkf::whittle_fisher_information(model, seed_theta());
  const MatrixX& I = fisher.information;
  EXPECT_TRUE(fisher.identifiable) << fisher.message;
  EXPECT_EQ(fisher.rank, 2);
  EXPECT_MATRIX_NEAR(I, MatrixX(I.transpose()), 0.0);
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<MatrixX>(I).eigenvalues().minCoeff(), 0.0);
  EXPECT_LT(std::abs(I(0, 1)) / std::sqrt(I(0, 0) * I(1, 1)), 1e-12);
  EXPECT_NEAR(I(0, 0), I(1, 1), 1e-12 * I(0, 0));  // identical axes
  // Each axis equals the one-axis model's information.
  const auto p = seed_scenario();
  const auto axis = cmkf::seed::make_axis_model(p.dt, p.tau[0], p.sigma_ss[0], p.R_diag[0],
                                                p.R_diag[1], p.qa_form);
  const auto one = cmkf::whittle_fisher_information(axis, VectorX::Constant(1, 1e-6));
  EXPECT_NEAR(one.information(0, 0), I(0, 0), 1e-10 * I(0, 0));
}

// The CRB of S_v per axis after 10 min (6000 steps) and 1 h (36 000 steps). Measured:
// 0.04572 and 0.01866 relative (T^3/4 form), i.e. the reference 0.046 and 0.0187 are per axis
// (S_vx and S_vy estimated separately; a shared S_v from both axes would be 1/sqrt(2) lower).
TEST(FisherSeed, CramerRaoBoundMatchesTheNote) {
  const auto fisher =
      cmkf::whittle_fisher_information(cmkf::seed::make_model(seed_scenario()), seed_theta());
  const auto ten_min = cmkf::cramer_rao_bound(fisher, 6000.0);
  const auto hour = cmkf::cramer_rao_bound(fisher, 36000.0);
  std::printf("  seed CRB relative std of S_v: 10 min %.5f / %.5f, 1 h %.5f / %.5f (x / y)\n",
              ten_min.relative_std(0), ten_min.relative_std(1), hour.relative_std(0),
              hour.relative_std(1));
  for (int a = 0; a < 2; ++a) {
    EXPECT_NEAR(hour.relative_std(a), 0.0187, 1e-4);
    EXPECT_NEAR(ten_min.relative_std(a), 0.046, 5e-4);
  }
  // The seed's printed T^3/3 basis changes the bound by 0.2%.
  auto paper = seed_scenario();
  paper.qa_form = cmkf::seed::QaForm::Paper;
  const auto fp = cmkf::whittle_fisher_information(cmkf::seed::make_model(paper), seed_theta());
  const double rel = cmkf::cramer_rao_bound(fp, 36000.0).relative_std(0);
  EXPECT_NEAR(rel, hour.relative_std(0), 0.005 * hour.relative_std(0));
  EXPECT_NE(rel, hour.relative_std(0));
}

// Scaling with R. Exact: (R, Q0, theta) -> c (R, Q0, theta) scales S by c, hence I by 1/c^2.
// Bounds: the S_v information reaches z only through the scalar increment noise nu (variance
// S_v T per step), so by data processing theta^2 I <= 1/2 per axis for any R, approached as
// R -> 0; and more measurement noise cannot add information (I decreases as R grows).
TEST(FisherSeed, InformationScalesWithR) {
  const auto base =
      cmkf::whittle_fisher_information(cmkf::seed::make_model(seed_scenario()), seed_theta());
  for (double c : {0.01, 4.0}) {
    auto p = seed_scenario();
    for (double& r : p.R_diag) r *= c;
    for (double& s : p.sigma_ss) s *= std::sqrt(c);  // Q0 = Q_b scales with sigma_ss^2
    const auto scaled =
        cmkf::whittle_fisher_information(cmkf::seed::make_model(p), c * seed_theta());
    EXPECT_MATRIX_REL_NEAR(MatrixX(base.information / (c * c)), scaled.information, 1e-9);
  }
  double previous = 0.5;
  for (double c : {1e-8, 1e-4, 1e-2, 1.0, 1e2, 1e4}) {
    auto p = seed_scenario();
    for (double& r : p.R_diag) r *= c;
    const auto f = cmkf::whittle_fisher_information(cmkf::seed::make_model(p), seed_theta());
    const double dimensionless = f.information(0, 0) * 1e-12;  // theta^2 I
    EXPECT_LT(dimensionless, previous) << "R x " << c;
    if (c == 1e-8) {
      EXPECT_GT(dimensionless, 0.49);
    }
    previous = dimensionless;
  }
}

// ---------------------------------------------------------------------------------------------
// (d) Unidentifiable parameters are refused by the CRB, naming the rank.

void expect_refused(const cmkf::FisherInformation& fisher, const std::string& rank_text) {
  EXPECT_FALSE(fisher.identifiable);
  try {
    (void)cmkf::cramer_rao_bound(fisher, 1000.0);
    ADD_FAILURE() << "cramer_rao_bound accepted a singular information matrix";
  } catch (const cmkf::Error& e) {
    EXPECT_NE(std::string(e.what()).find(rank_text), std::string::npos) << e.what();
  }
}

TEST(Fisher, RefusesUnidentifiableParameters) {
  {  // The same basis matrix twice: only theta_1 + theta_2 is identifiable.
    const RandomSystem sys = random_stable_system(2, 1, 1, 201);
    const MatrixX phi = sys.model.Phi()[0];
    const DynamicModel dup(sys.model.F(), sys.model.B(), sys.model.H(), sys.model.Q0(), {phi, phi},
                           sys.model.R());
    const auto fisher = cmkf::whittle_fisher_information(dup, VectorX::Constant(2, 0.7));
    EXPECT_EQ(fisher.rank, 1);
    expect_refused(fisher, "rank 1 of 2");
  }
  {  // Noise on a state the measurements never see.
    MatrixX F = MatrixX::Zero(2, 2), H(1, 2), P1 = MatrixX::Zero(2, 2), P2 = MatrixX::Zero(2, 2);
    F(0, 0) = 0.5;
    F(1, 1) = 0.3;
    H << 1.0, 0.0;
    P1(0, 0) = 1.0;
    P2(1, 1) = 1.0;
    const DynamicModel model(F, MatrixX::Zero(2, 1), H, MatrixX::Zero(2, 2), {P1, P2},
                             MatrixX::Identity(1, 1));
    const auto fisher = cmkf::whittle_fisher_information(model, VectorX::Constant(2, 1.0));
    EXPECT_EQ(fisher.information(1, 1), 0.0);
    EXPECT_EQ(fisher.rank, 1);
    expect_refused(fisher, "rank 1 of 2");
  }
  {  // The example of docs/math.md, "Identifiability", full symmetric Q: the spectrum
     // identifies only 5 of the 6 parameters (the lag-0 moments 4, lags 0..2 5).
    MatrixX F(3, 3), H(2, 3);
    F << .8, .2, 0, .3, .5, 0, .1, .9, .7;
    H << 1, 0, 1, 0, 1, 0;
    std::vector<MatrixX> basis;  // PSD basis of symmetric 3x3: e_i e_i^T, (e_i + e_j)(e_i + e_j)^T
    for (int i = 0; i < 3; ++i)
      for (int j = i; j < 3; ++j) {
        VectorX v = VectorX::Zero(3);
        v(i) = 1.0;
        v(j) = 1.0;
        basis.push_back(v * v.transpose());
      }
    const DynamicModel model(F, MatrixX::Zero(3, 1), H, MatrixX::Zero(3, 3), basis,
                             0.1 * MatrixX::Identity(2, 2));
    const auto fisher = cmkf::whittle_fisher_information(model, VectorX::Constant(6, 0.5));
    EXPECT_EQ(fisher.rank, 5) << fisher.message;
    expect_refused(fisher, "rank 5 of 6");
  }
}

// ---------------------------------------------------------------------------------------------
// CRB helper and preconditions.

TEST(Fisher, CramerRaoBoundIsInverseOfTotalInformation) {
  const RandomSystem sys = random_stable_system(3, 2, 2, 301);
  const auto fisher = cmkf::whittle_fisher_information(sys.model, sys.theta);
  const auto crb = cmkf::cramer_rao_bound(fisher, 500.0);
  EXPECT_MATRIX_NEAR(MatrixX::Identity(2, 2), MatrixX(crb.covariance * 500.0 * fisher.information),
                     1e-12);
  for (int i = 0; i < 2; ++i) {
    EXPECT_DOUBLE_EQ(crb.std_dev(i), std::sqrt(crb.covariance(i, i)));
    EXPECT_DOUBLE_EQ(crb.relative_std(i), crb.std_dev(i) / sys.theta(i));
  }
  const auto crb4 = cmkf::cramer_rao_bound(fisher, 2000.0);
  EXPECT_MATRIX_REL_NEAR(MatrixX(crb.std_dev / 2.0), MatrixX(crb4.std_dev), 1e-14);
  EXPECT_THROW((void)cmkf::cramer_rao_bound(fisher, 0.0), cmkf::Error);
}

TEST(Fisher, RefusesExplosiveModelsAndBadInput) {
  EXPECT_THROW(
      (void)cmkf::whittle_fisher_information(scalar_model(1.01, 0.5), VectorX::Constant(1, 1.0)),
      cmkf::Error);
  EXPECT_THROW(
      (void)cmkf::whittle_fisher_information(scalar_model(0.5, 0.5), VectorX::Constant(2, 1.0)),
      cmkf::Error);
  EXPECT_THROW(
      (void)cmkf::whittle_fisher_information(scalar_model(0.5, 0.5), VectorX::Constant(1, -1.0)),
      cmkf::Error);            // Q(theta) not PSD
  cmkf::WhittleOptions tight;  // too few evaluations for a narrow feature on a coarse grid
  tight.base_panels = 1;
  tight.grading_ratio = 1e3;
  tight.max_evaluations = 60;
  tight.relative_tolerance = 1e-12;
  EXPECT_THROW((void)cmkf::whittle_fisher_information(scalar_model(0.9999, 0.5),
                                                      VectorX::Constant(1, 1.0), tight),
               cmkf::Error);
  tight.require_convergence = false;
  const auto loose =
      cmkf::whittle_fisher_information(scalar_model(0.9999, 0.5), VectorX::Constant(1, 1.0), tight);
  EXPECT_FALSE(loose.converged);
}

TEST(Fisher, GivesUpSoonOnAFeatureItCannotResolve) {
  // A mutated tracking model (found by the scenario fuzzer): F is triangular in the order
  // x2, x1, x4, x3 with diagonal 1, 0, 1, 1, a defective eigenvalue 1 whose peak the
  // measurements do not difference away. The bisection stalls; it must give up after
  // kStallEvaluations without halving the error, not after the whole 400 000 budget.
  MatrixX F(4, 4), H(2, 4), Phi(4, 4);
  F << 0, 1, 0, 0, 0, 1, 0, 0, 0, 0, 1, 1, 2, 0, 0, 1;
  H << 1, 0, 0.5, 0, 0, 0, 1, 0;
  Phi << 1.0 / 3, 0.5, 0, 0, 0.5, 1, 0, 0, 0, 0, 1.0 / 3, 0.5, 0, 0, 0.5, 1;
  const DynamicModel model(F, MatrixX::Zero(4, 1), H, MatrixX::Zero(4, 4), {Phi},
                           MatrixX::Identity(2, 2));
  const VectorX theta = VectorX::Constant(1, 0.01);
  try {
    (void)cmkf::whittle_fisher_information(model, theta);
    ADD_FAILURE() << "converged on an unresolvable feature";
  } catch (const cmkf::Error& e) {
    EXPECT_NE(std::string(e.what()).find("did not halve the error"), std::string::npos) << e.what();
  }
  cmkf::WhittleOptions loose;
  loose.require_convergence = false;
  const auto r = cmkf::whittle_fisher_information(model, theta, loose);
  EXPECT_FALSE(r.converged);
  EXPECT_LT(r.evaluations, 100000);
}

}  // namespace
