// The steady-state means of a mismatched filter's NEES, per-state NEES and NIS (mismatch.hpp;
// docs/math.md, "The adaptive filter's null").
#include <Eigen/Cholesky>

#include "cmkf/als_estimator.hpp"
#include "cmkf/error.hpp"
#include "cmkf/verification/mismatch.hpp"

namespace cmkf::verification {

namespace {

MatrixX symmetric(const MatrixX& a) { return 0.5 * (a + a.transpose()); }

// Adds tr(P^-1 Pi) and Pi_ii / P_ii.
void add_nees(const MatrixX& P, const MatrixX& Pi, SteadyStateMeans& out) {
  const Eigen::LLT<MatrixX> llt(P);
  CMKF_ENSURE(llt.info() == Eigen::Success,
              "the filter's steady covariance is not positive definite");
  out.nees += llt.solve(Pi).trace();
  out.components += Pi.diagonal().cwiseQuotient(P.diagonal());
}

}  // namespace

SteadyStateMeans steady_state_means(const MismatchedFilter& f) {
  const auto n = f.F.rows();
  const int k = f.measure_every;
  CMKF_ENSURE(k >= 1, "measure_every must be >= 1, got {}", k);
  CMKF_ENSURE(f.F.cols() == n && f.H.cols() == n && f.Q_filter.rows() == n &&
                  f.Q_truth.rows() == n && f.R_filter.rows() == f.H.rows() &&
                  f.R_truth.rows() == f.H.rows(),
              "the filter's and the truth's matrices do not conform");
  CMKF_ENSURE(f.F_truth.size() == 0 || f.F_truth == f.F,
              "a dynamics mismatch has no steady state of this form (F_truth differs from F)");
  // The lifted model over one measurement interval: F^k and Q' = sum_{i<k} F^i Q F^iT.
  MatrixX Fk = MatrixX::Identity(n, n), Qf = MatrixX::Zero(n, n), Qt = MatrixX::Zero(n, n);
  for (int i = 0; i < k; ++i) {
    Qf = symmetric(f.F * Qf * f.F.transpose() + f.Q_filter);
    Qt = symmetric(f.F * Qt * f.F.transpose() + f.Q_truth);
    Fk = f.F * Fk;
  }
  const MatrixX& H = f.H;
  const MatrixX I = MatrixX::Identity(n, n);
  // The filter's prior P- and gain K at the measured step; the true prior error under that
  // gain, e-_{j+1} = A e-_j - F^k K v_j + w'_j with A = F^k (I - K H), has the covariance
  // Pi- = A Pi- A^T + Q'_truth + F^k K R_truth K^T F^kT.
  const MatrixX Pm = steady_state_prediction_covariance(Fk, H, Qf, f.R_filter);
  const Eigen::LLT<MatrixX> ls(symmetric(H * Pm * H.transpose() + f.R_filter));
  CMKF_ENSURE(ls.info() == Eigen::Success,
              "the filter's innovation covariance is not positive definite");
  const MatrixX K = ls.solve(H * Pm).transpose();
  const MatrixX IKH = I - K * H;
  const MatrixX FK = Fk * K;
  const MatrixX Pim = discrete_lyapunov(Fk * IKH, symmetric(Qt + FK * f.R_truth * FK.transpose()));
  SteadyStateMeans out;
  out.components = VectorX::Zero(n);
  out.nis = ls.solve(symmetric(H * Pim * H.transpose() + f.R_truth)).trace();
  // The posteriors in Joseph form, the filter's with its R, the true one with the truth's; then
  // the priors of the base steps up to the next measurement.
  MatrixX P = symmetric(IKH * Pm * IKH.transpose() + K * f.R_filter * K.transpose());
  MatrixX Pi = symmetric(IKH * Pim * IKH.transpose() + K * f.R_truth * K.transpose());
  add_nees(P, Pi, out);
  for (int j = 1; j < k; ++j) {
    P = symmetric(f.F * P * f.F.transpose() + f.Q_filter);
    Pi = symmetric(f.F * Pi * f.F.transpose() + f.Q_truth);
    add_nees(P, Pi, out);
  }
  out.nees /= k;
  out.components /= k;
  return out;
}

}  // namespace cmkf::verification
