#pragma once
/// @file kalman_filter.hpp
/// Linear Kalman filter with Joseph-form update and Cholesky solves (no explicit inverse).
/// @note Propagation: seed eqs. (17) and (23). Update: seed eqs. (24), (25), (27).
#include <Eigen/Cholesky>

#include "cmkf/lti_model.hpp"

namespace cmkf {

enum class UpdateForm {
  Joseph,    ///< P = (I-KH) P (I-KH)^T + K R K^T: PSD for any gain (seed eq. 27)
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

  /// x^- = F x + B u, P^- = F P F^T + Q. @note Seed eqs. (17), (23).
  void predict(const Vector<U>& u, const StateCovariance& Q) {
    x_ = model_.F() * x_ + model_.B() * u;
    P_ = model_.F() * P_ * model_.F().transpose() + Q;
    P_ = 0.5 * (P_ + P_.transpose()).eval();
  }

  /// Measurement update with z; returns the innovation, S and NIS. @note Seed eqs. (24)-(27).
  /// @throws cmkf::Error if S is not positive definite.
  const Innovation<M>& update(const Vector<M>& z) {
    const auto& H = model_.H();
    const Matrix<M, N> HP = H * P_;
    last_.S = HP * H.transpose() + model_.R();
    const Eigen::LLT<Covariance<M>> llt(last_.S);
    CMKF_ENSURE(llt.info() == Eigen::Success, "innovation covariance S is not positive definite");
    last_.nu = z - H * x_;
    // K^T = S^-1 H P (S and P symmetric): a solve, not an inverse.
    const Gain<N, M> K = llt.solve(HP).transpose();
    x_ += K * last_.nu;
    const StateCovariance IKH = StateCovariance::Identity(model_.states(), model_.states()) - K * H;
    if (options_.update_form == UpdateForm::Joseph) {
      P_ = IKH * P_ * IKH.transpose() + K * model_.R() * K.transpose();
    } else {
      P_ = IKH * P_;
    }
    P_ = 0.5 * (P_ + P_.transpose()).eval();
    last_.nis = llt.matrixL().solve(last_.nu).squaredNorm();
    return last_;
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
};

}  // namespace cmkf
