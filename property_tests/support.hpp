#pragma once
/// @file support.hpp
/// Assertion helpers (failures print expected, actual, difference and the tolerance with its
/// derivation), reference numerics (SVD condition numbers) and a generic simulator that keeps
/// its noise draws so formulas can be applied to the same draws.
#include <rapidcheck.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "cmkf/lti_model.hpp"
#include "cmkf/random.hpp"
#include "generators.hpp"

namespace cmkf::property {

/// With CMKF_PROPERTY_MARGINS set, every tolerance check prints "margin NAME err/tol" on stderr,
/// so that an audit can see how close the observed errors come to the derived tolerances.
inline void report_margin(std::string_view what, double ratio) {
  static const bool enabled = std::getenv("CMKF_PROPERTY_MARGINS") != nullptr;
  if (enabled)
    std::fprintf(stderr, "margin %.*s %.3e\n", static_cast<int>(what.size()), what.data(), ratio);
}

/// Fails the case unless max |expected - actual| <= tol (and actual is finite); the message
/// has both matrices, their difference, the tolerance and how it was derived.
inline void require_close(std::string_view what, const MatrixX& expected, const MatrixX& actual,
                          double tol, std::string_view derivation) {
  if (expected.rows() != actual.rows() || expected.cols() != actual.cols()) {
    RC_FAIL(std::string(what) + ": shape mismatch, expected " + std::to_string(expected.rows()) +
            "x" + std::to_string(expected.cols()) + ", actual " + std::to_string(actual.rows()) +
            "x" + std::to_string(actual.cols()));
  }
  const double err = expected.size() ? (expected - actual).cwiseAbs().maxCoeff() : 0.0;
  report_margin(what, tol > 0.0 ? err / tol : (err > 0.0 ? kInf : 0.0));
  if (err <= tol && actual.allFinite()) return;
  RC_FAIL(std::string(what) + ": max |difference| = " + format_double(err) + " > tolerance " +
          format_double(tol) + " (" + std::string(derivation) +
          ")\nexpected: " + format_matrix(expected) + "\nactual: " + format_matrix(actual) +
          "\ndifference (actual - expected): " + format_matrix(actual - expected));
}

inline void require_near(std::string_view what, double expected, double actual, double tol,
                         std::string_view derivation) {
  const double err = std::abs(expected - actual);
  report_margin(what, tol > 0.0 ? err / tol : (err > 0.0 ? kInf : 0.0));
  if (err <= tol && std::isfinite(actual)) return;
  RC_FAIL(std::string(what) + ": expected " + format_double(expected) + ", actual " +
          format_double(actual) + ", |difference| = " + format_double(err) + " > tolerance " +
          format_double(tol) + " (" + std::string(derivation) + ")");
}

/// Fails with `message` unless `condition`.
inline void require(bool condition, const std::string& message) {
  if (!condition) RC_FAIL(message);
}

/// Smallest eigenvalue of the symmetric part.
inline double min_eigenvalue(const MatrixX& a) {
  const Eigen::SelfAdjointEigenSolver<MatrixX> eig(0.5 * (a + a.transpose()),
                                                   Eigen::EigenvaluesOnly);
  return eig.eigenvalues().minCoeff();
}

/// A model around a bare pair (B = 0, Q0 = 0, Phi = {I}, R = I), for the observability
/// analyses that need a DynamicModel.
inline DynamicModel model_for_pair(const MatrixX& F, const MatrixX& H) {
  const auto n = F.rows(), m = H.rows();
  return DynamicModel(F, MatrixX::Zero(n, 1), H, MatrixX::Zero(n, n), {MatrixX::Identity(n, n)},
                      MatrixX::Identity(m, m));
}

/// Lower factor L with L L^T = A for a symmetric PSD A (through the eigen-decomposition, so
/// singular A is fine).
inline MatrixX psd_factor(const MatrixX& A) {
  const Eigen::SelfAdjointEigenSolver<MatrixX> eig(A);
  return eig.eigenvectors() * eig.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal();
}

/// One simulated record with every draw kept: x_k, z_k (k = 0..K), u_k, xi_k (k = 0..K-1).
struct Record {
  std::vector<VectorX> x, z, u, xi, eta;
};

/// x_0 ~ N(x0, P0), x_{k+1} = F x_k + B u_k + xi_k, z_k = H x_k + eta_k, xi ~ N(0, Q),
/// eta ~ N(0, R), known inputs u_k ~ N(0, input_scale^2 I); noise from the project's
/// counter-based stream (seed, 0, 0).
inline Record simulate(const MatrixX& F, const MatrixX& B, const MatrixX& H, const MatrixX& Q,
                       const MatrixX& R, const VectorX& x0, const MatrixX& P0, int K,
                       std::uint64_t seed, double input_scale = 1.0) {
  RandomStream rng({seed, 0, 0});
  const auto n = F.rows(), m = H.rows(), nu = B.cols();
  const MatrixX Lq = psd_factor(Q), Lr = psd_factor(R), Lp = psd_factor(P0);
  auto normals = [&](Eigen::Index d) {
    VectorX v(d);
    for (Eigen::Index i = 0; i < d; ++i) v(i) = rng.normal();
    return v;
  };
  Record r;
  VectorX x = x0 + Lp * normals(n);
  for (int k = 0; k <= K; ++k) {
    const VectorX eta = Lr * normals(m);
    r.x.push_back(x);
    r.eta.push_back(eta);
    r.z.push_back(H * x + eta);
    if (k == K) break;
    const VectorX u = input_scale * normals(nu);
    const VectorX xi = Lq * normals(n);
    r.u.push_back(u);
    r.xi.push_back(xi);
    x = F * x + B * u + xi;
  }
  return r;
}

/// max_k |v_k|_inf over a sequence.
inline double max_abs(const std::vector<VectorX>& v) {
  double m = 0.0;
  for (const auto& e : v)
    if (e.size()) m = std::max(m, e.cwiseAbs().maxCoeff());
  return m;
}

/// Infinity norm (max row sum): the norm the rounding bounds below are stated in.
inline double norm_inf(const MatrixX& a) {
  return a.size() ? a.cwiseAbs().rowwise().sum().maxCoeff() : 0.0;
}

}  // namespace cmkf::property
