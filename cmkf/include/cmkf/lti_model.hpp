#pragma once
/// @file lti_model.hpp
/// Linear time-invariant model with an affinely parameterised process-noise covariance:
///
///     x_{k+1} = F x_k + B u_k + xi_k,     z_k = H x_k + eta_k,
///     Cov(xi) = Q0 + sum_i theta_i Phi_i,  Cov(eta) = R.
///
/// @note docs/math.md, "The generic LTI form". For the seed model F is the
///       filter transition Fh (paper eq. 17), B = Gh and u the measured delta-v.
#include <Eigen/Cholesky>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "cmkf/error.hpp"
#include "cmkf/types.hpp"

namespace cmkf {

namespace detail {

/// Relative tolerance for symmetry and semidefiniteness checks of user matrices.
inline constexpr double kPsdTolerance = 1e-12;

template <typename Derived>
bool all_finite(const Eigen::MatrixBase<Derived>& m) {
  return m.array().isFinite().all();
}

/// Throws unless `m` is square, finite, symmetric and positive semidefinite (or definite),
/// to a relative tolerance kPsdTolerance of its largest absolute entry.
void ensure_symmetric_psd(const MatrixX& m, const std::string& name, bool definite);

/// Throws unless `rows` is a non-empty increasing subset of [0, m) (MeasurementRows).
inline void ensure_rows(const MeasurementRows& rows, int m) {
  CMKF_ENSURE(!rows.empty(), "a partial measurement needs at least one component");
  for (std::size_t i = 0; i < rows.size(); ++i)
    CMKF_ENSURE(rows[i] >= 0 && rows[i] < m && (i == 0 || rows[i] > rows[i - 1]),
                "measurement rows must increase inside [0, {}), got {} at position {}", m, rows[i],
                i);
}

}  // namespace detail

/// Dimensions and matrices of an LTI model; validated on construction.
/// @tparam N states, M measurements, U inputs (each may be Dynamic).
template <int N, int M, int U>
class LtiModel {
 public:
  static constexpr int kStates = N;
  static constexpr int kMeasurements = M;
  static constexpr int kInputs = U;
  using StateVector = Vector<N>;
  using MeasurementVector = Vector<M>;
  using InputVector = Vector<U>;
  using StateCovariance = Covariance<N>;
  using MeasurementCovariance = Covariance<M>;

  /// @pre F is n x n, B is n x u, H is m x n, Q0 and every Phi_i are n x n symmetric PSD,
  ///      R is m x m symmetric positive definite; all entries finite; at least one Phi_i.
  /// @throws cmkf::Error naming the offending matrix.
  LtiModel(Transition<N> F, InputMatrix<N, U> B, MeasurementMatrix<M, N> H, StateCovariance Q0,
           std::vector<StateCovariance> Phi, MeasurementCovariance R)
      : F_(std::move(F)),
        B_(std::move(B)),
        H_(std::move(H)),
        Q0_(std::move(Q0)),
        Phi_(std::move(Phi)),
        R_(std::move(R)) {
    const auto n = F_.rows();
    CMKF_ENSURE(n > 0 && F_.cols() == n, "F must be square and non-empty, got {}x{}", F_.rows(),
                F_.cols());
    CMKF_ENSURE(B_.rows() == n, "B must have {} rows (states), got {}", n, B_.rows());
    CMKF_ENSURE(H_.cols() == n && H_.rows() > 0, "H must be m x {}, got {}x{}", n, H_.rows(),
                H_.cols());
    CMKF_ENSURE(R_.rows() == H_.rows() && R_.cols() == H_.rows(), "R must be {}x{}, got {}x{}",
                H_.rows(), H_.rows(), R_.rows(), R_.cols());
    CMKF_ENSURE(Q0_.rows() == n && Q0_.cols() == n, "Q0 must be {}x{}, got {}x{}", n, n, Q0_.rows(),
                Q0_.cols());
    CMKF_ENSURE(!Phi_.empty(), "the noise model needs at least one parameter matrix Phi_i");
    CMKF_ENSURE(detail::all_finite(F_), "F has a non-finite entry");
    CMKF_ENSURE(detail::all_finite(B_), "B has a non-finite entry");
    CMKF_ENSURE(detail::all_finite(H_), "H has a non-finite entry");
    detail::ensure_symmetric_psd(Q0_, "Q0", false);
    detail::ensure_symmetric_psd(R_, "R", true);
    for (std::size_t i = 0; i < Phi_.size(); ++i) {
      CMKF_ENSURE(Phi_[i].rows() == n && Phi_[i].cols() == n, "Phi_{} must be {}x{}, got {}x{}", i,
                  n, n, Phi_[i].rows(), Phi_[i].cols());
      detail::ensure_symmetric_psd(Phi_[i], fmt::format("Phi_{}", i), false);
    }
  }

  int states() const { return static_cast<int>(F_.rows()); }
  int measurements() const { return static_cast<int>(H_.rows()); }
  int inputs() const { return static_cast<int>(B_.cols()); }
  int parameters() const { return static_cast<int>(Phi_.size()); }

  const Transition<N>& F() const { return F_; }
  const InputMatrix<N, U>& B() const { return B_; }
  const MeasurementMatrix<M, N>& H() const { return H_; }
  const StateCovariance& Q0() const { return Q0_; }
  const std::vector<StateCovariance>& Phi() const { return Phi_; }
  const MeasurementCovariance& R() const { return R_; }

  /// Q(theta) = Q0 + sum_i theta_i Phi_i. @pre theta.size() == parameters().
  template <typename Theta>
  StateCovariance Q(const Theta& theta) const {
    CMKF_ENSURE(theta.size() == parameters(), "theta has {} entries, the model {}", theta.size(),
                parameters());
    StateCovariance q = Q0_;
    for (int i = 0; i < parameters(); ++i) q += theta[i] * Phi_[static_cast<std::size_t>(i)];
    return q;
  }

 private:
  Transition<N> F_;
  InputMatrix<N, U> B_;
  MeasurementMatrix<M, N> H_;
  StateCovariance Q0_;
  std::vector<StateCovariance> Phi_;
  MeasurementCovariance R_;
};

using DynamicModel = LtiModel<Dynamic, Dynamic, Dynamic>;

/// Copy of a model with dynamic sizes (for one-off analyses: observability, MA form).
template <int N, int M, int U>
DynamicModel to_dynamic(const LtiModel<N, M, U>& m) {
  std::vector<MatrixX> phi(m.Phi().begin(), m.Phi().end());
  return DynamicModel(m.F(), m.B(), m.H(), m.Q0(), std::move(phi), m.R());
}

/// A PSD basis of all symmetric n x n matrices, n (n + 1) / 2 members: e_i e_i^T for
/// i = 0..n-1, then (e_i + e_j)(e_i + e_j)^T for i < j in row order. With it Q(theta) is a full
/// symmetric Q, the parameterisation of the example in docs/math.md, "Identifiability".
std::vector<MatrixX> symmetric_psd_basis(int n);

}  // namespace cmkf
