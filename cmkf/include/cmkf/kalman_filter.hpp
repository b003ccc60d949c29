#pragma once
/// @file kalman_filter.hpp
/// Linear Kalman filter with Joseph-form update and Cholesky solves (no explicit inverse).
/// @note Propagation: paper eqs. (17) and (23). Update: paper eqs. (24), (25), (27).
#include <Eigen/Cholesky>
#include <cmath>
#include <limits>

#include "cmkf/lti_model.hpp"

namespace cmkf {

enum class UpdateForm {
  Joseph,    ///< P = (I-KH) P (I-KH)^T + K R K^T: PSD for any gain (paper eq. 27)
  Standard,  ///< P = (I-KH) P: equal to Joseph at the optimal gain, kept for cross-checks
};

struct KalmanFilterOptions {
  UpdateForm update_form = UpdateForm::Joseph;
};

/// One measurement update's diagnostics.
template <int M>
struct Innovation {
  Vector<M> nu;      ///< z - H x^-
  Covariance<M> S;   ///< H P^- H^T + R
  double nis = 0.0;  ///< nu^T S^-1 nu
};

/// e^T P^-1 e through a Cholesky factor. @throws cmkf::Error if P is not positive definite.
template <int N>
double normalized_error_squared(const Vector<N>& e, const Covariance<N>& P) {
  const Eigen::LLT<Covariance<N>> llt(P);
  CMKF_ENSURE(llt.info() == Eigen::Success, "covariance is not positive definite");
  return llt.matrixL().solve(e).squaredNorm();
}

namespace detail {

/// Cholesky factor A = L L^T of a small fixed-size symmetric matrix (lower triangle read),
/// with the reciprocals of L's diagonal. Plain loops over compile-time bounds: for the 1-9
/// states and 1-4 measurements of the generic path this is about twice as fast as
/// Eigen::LLT, whose unblocked kernel works on run-time-sized blocks and which also forms
/// the matrix's L1 norm (docs/architecture.md, "Speed of the generic path").
/// compute() fails (returns false) unless every pivot is positive and finite, so a NaN
/// matrix is refused rather than passed on.
template <int N>
class SmallCholesky {
  static_assert(N > 0, "SmallCholesky needs a fixed size");

 public:
  template <typename Derived>
  bool compute(const Eigen::MatrixBase<Derived>& A) {
    static_assert(Derived::RowsAtCompileTime == N && Derived::ColsAtCompileTime == N);
    for (int j = 0; j < N; ++j) {
      double d = A(j, j);
      for (int k = 0; k < j; ++k) d -= L_(j, k) * L_(j, k);
      if (!(d > 0.0) || !(d < kInf)) return false;
      const double l = std::sqrt(d);
      L_(j, j) = l;
      const double inv = 1.0 / l;
      inv_diag_(j) = inv;
      for (int i = j + 1; i < N; ++i) {
        double s = A(i, j);
        for (int k = 0; k < j; ++k) s -= L_(i, k) * L_(j, k);
        L_(i, j) = s * inv;
      }
    }
    return true;
  }
  /// L in the lower triangle (the strict upper triangle is not set).
  const Covariance<N>& L() const { return L_; }
  const Vector<N>& inv_diag() const { return inv_diag_; }

 private:
  static constexpr double kInf = std::numeric_limits<double>::infinity();
  Covariance<N> L_ = Covariance<N>::Zero();
  Vector<N> inv_diag_ = Vector<N>::Zero();
};

/// B <- L^-1 B for a lower-triangular L (only its lower triangle is read; forward
/// substitution, column by column); inv_diag holds 1 / L(i,i).
template <typename Lower, typename Diag, typename Rhs>
void forward_substitute(const Lower& L, const Diag& inv_diag, Rhs& B) {
  const Eigen::Index m = L.rows();
  for (Eigen::Index c = 0; c < B.cols(); ++c)
    for (Eigen::Index i = 0; i < m; ++i) {
      double s = B(i, c);
      for (Eigen::Index k = 0; k < i; ++k) s -= L(i, k) * B(k, c);
      B(i, c) = s * inv_diag(i);
    }
}

/// B <- S^-1 B = L^-T L^-1 B for S = L L^T. Plain loops with the m reciprocals of L's
/// diagonal formed once: for the small fixed measurement counts of a Kalman update this is
/// several times faster than Eigen's blocked triangular solver (which packs its operands and
/// divides per entry); the same substitutions, no inverse matrix formed.
template <typename Lower, typename Diag, typename Rhs>
void cholesky_solve_small(const Lower& L, const Diag& inv_diag, Rhs& B) {
  // Row operations on all right-hand sides at once (they vectorise); per entry the same
  // sequence of operations as column-by-column substitution.
  const Eigen::Index m = L.rows();
  for (Eigen::Index i = 0; i < m; ++i) {
    for (Eigen::Index k = 0; k < i; ++k) B.row(i) -= L(i, k) * B.row(k);
    B.row(i) *= inv_diag(i);
  }
  for (Eigen::Index i = m - 1; i >= 0; --i) {
    for (Eigen::Index k = i + 1; k < m; ++k) B.row(i) -= L(k, i) * B.row(k);
    B.row(i) *= inv_diag(i);
  }
}

/// out = (A + A^T) / 2 over the pairs of the lower triangle: the same numbers as the
/// expression (IEEE addition commutes, (a + a) / 2 = a) at half the work and with no
/// transposed traversal.
template <typename Square>
void symmetrize_into(const Square& A, Square& out) {
  const Eigen::Index n = A.rows();
  out.resize(n, n);
  for (Eigen::Index j = 0; j < n; ++j) {
    out(j, j) = A(j, j);
    for (Eigen::Index i = j + 1; i < n; ++i) {
      const double v = 0.5 * (A(i, j) + A(j, i));
      out(i, j) = v;
      out(j, i) = v;
    }
  }
}

/// The Cholesky factorisation KalmanFilter uses for S: SmallCholesky for a fixed
/// measurement count, Eigen::LLT for a run-time one.
template <int M>
struct InnovationFactor {
  SmallCholesky<M> llt;
  bool compute(const Covariance<M>& S) { return llt.compute(S); }
  template <typename Rhs>
  void solve_in_place(Rhs& B) const {
    cholesky_solve_small(llt.L(), llt.inv_diag(), B);
  }
  template <typename Rhs>
  void whiten_in_place(Rhs& b) const {
    forward_substitute(llt.L(), llt.inv_diag(), b);
  }
};
template <>
struct InnovationFactor<Dynamic> {
  Eigen::LLT<MatrixX> llt;
  bool compute(const MatrixX& S) {
    llt.compute(S);
    return llt.info() == Eigen::Success;
  }
  template <typename Rhs>
  void solve_in_place(Rhs& B) const {
    llt.solveInPlace(B);
  }
  template <typename Rhs>
  void whiten_in_place(Rhs& b) const {
    llt.matrixL().solveInPlace(b);
  }
};

}  // namespace detail

template <int N, int M, int U>
class KalmanFilter {
 public:
  using Model = LtiModel<N, M, U>;
  using StateVector = Vector<N>;
  using StateCovariance = Covariance<N>;

  /// @pre x0 finite with model.states() entries; P0 symmetric positive definite.
  KalmanFilter(const Model& model, StateVector x0, StateCovariance P0,
               const KalmanFilterOptions& options = {})
      : model_(model), options_(options), x_(std::move(x0)), P_(std::move(P0)) {
    CMKF_ENSURE(x_.size() == model.states() && x_.allFinite(),
                "initial state must have {} finite entries", model.states());
    CMKF_ENSURE(P_.rows() == model.states() && P_.cols() == model.states(),
                "initial covariance must be {}x{}", model.states(), model.states());
    detail::ensure_symmetric_psd(P_, "initial covariance P0", true);
  }

  /// x^- = F x + B u, P^- = F P F^T + Q. @note Paper eqs. (17), (23).
  void predict(const Vector<U>& u, const StateCovariance& Q) {
    xt_.noalias() = model_.F() * x_;
    if constexpr (U == Dynamic) {
      xt_.noalias() += model_.B().lazyProduct(u);  // few inputs: no gemv kernel call
    } else {
      xt_.noalias() += model_.B() * u;
    }
    x_.swap(xt_);
    FP_.noalias() = model_.F() * P_;
    Pt_.noalias() = FP_ * model_.F().transpose();
    Pt_ += Q;
    detail::symmetrize_into(Pt_, P_);
  }

  /// Measurement update with z; returns the innovation, S and NIS. @note Paper eqs. (24)-(27).
  /// @throws cmkf::Error if S is not positive definite.
  const Innovation<M>& update(const Vector<M>& z) {
    const auto& H = model_.H();
    HP_.noalias() = H * P_;
    last_.S.noalias() = HP_ * H.transpose();
    last_.S += model_.R();
    CMKF_ENSURE(factor_.compute(last_.S), "innovation covariance S is not positive definite");
    last_.nu = z;
    last_.nu.noalias() -= H * x_;
    // K^T = S^-1 H P (S and P symmetric): a solve, not an inverse.
    Kt_ = HP_;
    factor_.solve_in_place(Kt_);
    x_.noalias() += Kt_.transpose() * last_.nu;
    IKH_.setIdentity(model_.states(), model_.states());
    IKH_.noalias() -= Kt_.transpose() * H;
    if (options_.update_form == UpdateForm::Joseph) {
      FP_.noalias() = IKH_ * P_;
      Pt_.noalias() = FP_ * IKH_.transpose();
      KR_.noalias() = Kt_.transpose() * model_.R();
      Pt_.noalias() += KR_ * Kt_;
    } else {
      Pt_.noalias() = IKH_ * P_;
    }
    detail::symmetrize_into(Pt_, P_);
    w_ = last_.nu;
    factor_.whiten_in_place(w_);
    last_.nis = w_.squaredNorm();
    return last_;
  }

  /// Update with the components `rows` of z only (a partial measurement, docs/math.md, "Partial
  /// measurements"): the same Joseph form with H_s = H(rows, :), R_s = R(rows, rows) and z_s =
  /// z(rows); the other entries of z are not read. The innovation returned has rows.size()
  /// entries; last_innovation() is not changed. Dynamic sizes (an epoch's subset varies).
  /// @pre rows increasing, inside [0, m), not empty; z has m entries.
  /// @throws cmkf::Error if S_s is not positive definite.
  Innovation<Dynamic> update_rows(const VectorX& z, const MeasurementRows& rows) {
    detail::ensure_rows(rows, model_.measurements());
    CMKF_ENSURE(z.size() == model_.measurements(), "measurement must have {} entries, got {}",
                model_.measurements(), z.size());
    const MatrixX Hs = model_.H()(rows, Eigen::all);
    const MatrixX HP = Hs * P_;
    Innovation<Dynamic> inn;
    inn.S = HP * Hs.transpose();
    inn.S += model_.R()(rows, rows);
    const Eigen::LLT<MatrixX> llt(inn.S);
    CMKF_ENSURE(llt.info() == Eigen::Success, "innovation covariance S is not positive definite");
    inn.nu = z(rows) - Hs * x_;
    const MatrixX Kt = llt.solve(HP);  // K^T = S^-1 H P
    x_.noalias() += Kt.transpose() * inn.nu;
    MatrixX IKH = MatrixX::Identity(model_.states(), model_.states());
    IKH.noalias() -= Kt.transpose() * Hs;
    MatrixX Pn;
    if (options_.update_form == UpdateForm::Joseph) {
      Pn = IKH * P_ * IKH.transpose();
      Pn.noalias() += Kt.transpose() * model_.R()(rows, rows) * Kt;
    } else {
      Pn = IKH * P_;
    }
    MatrixX Psym;
    detail::symmetrize_into(Pn, Psym);
    P_ = Psym;
    inn.nis = llt.matrixL().solve(inn.nu).squaredNorm();
    return inn;
  }

  /// (x - x_true)^T P^-1 (x - x_true).
  double nees(const StateVector& truth) const {
    return normalized_error_squared<N>(StateVector(x_ - truth), P_);
  }

  const StateVector& x() const { return x_; }
  const StateCovariance& P() const { return P_; }
  const Innovation<M>& last_innovation() const { return last_; }
  const Model& model() const { return model_; }

 private:
  Model model_;
  KalmanFilterOptions options_;
  StateVector x_;
  StateCovariance P_;
  Innovation<M> last_;
  // Workspace (sized on first use; no allocation per step for dynamic sizes).
  StateVector xt_;
  StateCovariance Pt_, FP_, IKH_;
  Matrix<M, N> HP_, Kt_;
  Gain<N, M> KR_;
  Vector<M> w_;
  detail::InnovationFactor<M> factor_;
};

}  // namespace cmkf
