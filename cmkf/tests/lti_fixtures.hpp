#pragma once
// Small generic LTI systems and a generic simulator for tests (not the seed model).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <random>
#include <vector>

#include "cmkf/lti_model.hpp"
#include "cmkf/ml_estimator.hpp"
#include "cmkf/random.hpp"

namespace cmkf::testing {

/// Observable test systems with observability index l = 1, 2 or 3, each with two PSD noise
/// parameter matrices (so the estimator has something non-trivial to identify).
inline DynamicModel system_with_index(int l) {
  MatrixX F, B, H, R;
  std::vector<MatrixX> Phi;
  if (l == 1) {
    F.resize(2, 2);
    F << 0.9, 0.1, -0.2, 0.7;
    B = MatrixX::Ones(2, 1);
    H = MatrixX::Identity(2, 2);
    R = MatrixX::Identity(2, 2) * 0.05;
    Phi = {MatrixX::Identity(2, 2).col(0) * MatrixX::Identity(2, 2).row(0),
           MatrixX::Identity(2, 2).col(1) * MatrixX::Identity(2, 2).row(1)};
  } else if (l == 2) {
    F.resize(3, 3);
    F << 1, 0.1, 0, 0, 0.95, 0.1, 0, 0, 0.8;
    B.resize(3, 1);
    B << 0.005, 0.1, 0;
    H.resize(2, 3);
    H << 1, 0, 0, 0, 0, 1;
    R = MatrixX::Identity(2, 2) * 0.01;
    Phi = {MatrixX::Zero(3, 3), MatrixX::Zero(3, 3)};
    Phi[0](1, 1) = 1.0;
    Phi[1](2, 2) = 1.0;
  } else {
    // Position/velocity/acceleration chain plus a second channel b that drives v: only p and b
    // measured, index 3; O_3 is 6 x 4, so its pseudo-inverse is not an inverse. (A scalar
    // chain with square O_3 identifies only one lag-0 direction.)
    F.resize(4, 4);
    F << 1, 0.2, 0.02, 0, 0, 1, 0.2, 0.1, 0, 0, 0.9, 0, 0, 0, 0, 0.8;
    B.resize(4, 1);
    B << 0, 0.02, 0.2, 0;
    H.resize(2, 4);
    H << 1, 0, 0, 0, 0, 0, 0, 1;
    R = MatrixX::Identity(2, 2) * 0.02;
    Eigen::Vector4d g(0.02, 0.2, 1.0, 0.0);
    Phi = {MatrixX(g * g.transpose()), MatrixX::Zero(4, 4)};
    Phi[1](3, 3) = 1.0;
  }
  const MatrixX Q0 = MatrixX::Identity(F.rows(), F.rows()) * 1e-4;
  return DynamicModel(F, B, H, Q0, Phi, R);
}

/// Draws of one simulated record, kept so tests can apply formulas to the same noise.
struct Record {
  std::vector<VectorX> x, z, u, xi, eta;  // x_k, z_k (k = 0..K), u_k, xi_k (k = 0..K-1)
};

/// Simulates K steps of `model` with Cov(xi) = Q, inputs u_k = sin(0.1 k) (known), from x_0
/// drawn N(0, I). Noise through the project's counter-based stream.
inline Record simulate(const DynamicModel& model, const MatrixX& Q, int K, std::uint64_t seed) {
  RandomStream rng({seed, 0, 0});
  const int n = model.states(), m = model.measurements(), nu = model.inputs();
  const Eigen::LLT<MatrixX> lq(Q + 1e-300 * MatrixX::Identity(n, n));
  const Eigen::LLT<MatrixX> lr(model.R());
  // Q may be singular: factor through the eigen decomposition instead of LLT.
  const Eigen::SelfAdjointEigenSolver<MatrixX> eq(Q);
  const MatrixX Lq = eq.eigenvectors() * eq.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal();
  const MatrixX Lr = lr.matrixL();
  auto normals = [&](int d) {
    VectorX v(d);
    for (int i = 0; i < d; ++i) v(i) = rng.normal();
    return v;
  };
  Record r;
  VectorX x = normals(n);
  for (int k = 0; k <= K; ++k) {
    const VectorX eta = Lr * normals(m);
    r.x.push_back(x);
    r.eta.push_back(eta);
    r.z.push_back(model.H() * x + eta);
    if (k == K) break;
    const VectorX u = VectorX::Constant(nu, std::sin(0.1 * k));
    const VectorX xi = Lq * normals(n);
    r.u.push_back(u);
    r.xi.push_back(xi);
    x = model.F() * x + model.B() * u + xi;
  }
  (void)lq;
  return r;
}

/// "ml" frozen at a theta (adapt = false, log-likelihood tracked) on a 300-step record of
/// system_with_index(2) drawn at theta = (0.02, 0.01): the likelihood and score tests' setup.
struct FrozenMl {
  using Estimator = MlEstimator<Dynamic, Dynamic, Dynamic>;
  DynamicModel model = system_with_index(2);
  VectorX theta = (VectorX(2) << 0.02, 0.01).finished();
  Record rec;
  MatrixX G = model.H().completeOrthogonalDecomposition().pseudoInverse();
  MatrixX P0 = MatrixX::Identity(model.states(), model.states());

  explicit FrozenMl(std::uint64_t seed) : rec(simulate(model, model.Q(theta), 300, seed)) {}
  Estimator at(const VectorX& t) const {
    MlEstimatorOptions o;
    o.adapt = false;
    o.track_log_likelihood = true;
    return Estimator(model, t, G, P0, o);
  }
};

/// The score of an estimator run at theta equals central differences of its log-likelihood:
/// `make(t)` builds a frozen estimator at t (adapt = false, log-likelihood tracked) and
/// `run(e)` feeds it the record; `score` is the run's at theta.
template <class Make, class Run>
void expect_score_is_likelihood_gradient(const VectorX& score, const VectorX& theta, Make make,
                                         Run run) {
  for (Eigen::Index i = 0; i < theta.size(); ++i) {
    const double h = 1e-5 * theta(i);
    VectorX tp = theta, tm = theta;
    tp(i) += h;
    tm(i) -= h;
    auto ep = make(tp);
    auto em = make(tm);
    run(ep);
    run(em);
    const double fd = (ep.log_likelihood() - em.log_likelihood()) / (2 * h);
    EXPECT_NEAR(score(i), fd, 1e-6 * std::abs(fd) + 1e-5) << "theta_" << i;
  }
}

}  // namespace cmkf::testing
