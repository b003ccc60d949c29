#pragma once
/// @file ml_estimator.hpp
/// On-line maximum-likelihood estimation of the process-noise parameters theta
/// (`filter.estimator = "ml"`): a recursive prediction-error method (RPEM) with a
/// Gauss-Newton direction on the exact Kalman-innovations log-likelihood.
///
/// Model (docs/math.md, "The generic LTI form"): x_{k+1} = F x_k + B u_k + xi_k,
/// z_k = H x_k + eta_k, Cov(xi) = Q(theta) = Q0 + sum_i theta_i Phi_i, Cov(eta) = R. For the
/// seed model (docs/math.md, "The seed model and the Q_a correction") theta = (S_vx, S_vy) and
/// the two axes are decoupled. The recursions below are derived in docs/math.md,
/// "The maximum-likelihood estimator".
///
/// Log-likelihood by the prediction-error decomposition (Schweppe 1965; Ljung 1999, sect. 7.4):
///
///     l_k(theta) = -1/2 sum_{j<=k} (log det S_j + nu_j^T S_j^-1 nu_j)            (L)
///
/// with nu_j, S_j the innovation and its covariance of the Kalman filter run at theta. Its
/// derivatives come from the filter's sensitivity recursions (Gupta & Mehra 1974), one set per
/// parameter i, propagated alongside the filter:
///
///     dx-_i = F dx_i,                  dP-_i = F dP_i F^T + Phi_i                 (S1)
///     dnu_i = -H dx-_i,                dS_i  = H dP-_i H^T                        (S2)
///     dK_i  = (dP-_i H^T - K dS_i) S^-1                                           (S3)
///     dx_i  = dx-_i + dK_i nu + K dnu_i                                           (S4)
///     dP_i  = (I - K H) dP-_i (I - K H)^T                                         (S5)
///
/// (S5) is the derivative of P = (I - KH) P- (equivalently of the Joseph form) at the optimal
/// gain: the dK terms cancel because S K^T = H P-. Per step the score and the expected
/// information increment are
///
///     g_i  = -1/2 [tr(S^-1 dS_i) - nu^T S^-1 dS_i S^-1 nu] - dnu_i^T S^-1 nu       (G)
///     J_ij = dnu_i^T S^-1 dnu_j + 1/2 tr(S^-1 dS_i S^-1 dS_j)                     (J)
///
/// and the recursive Gauss-Newton step (Ljung & Soderstrom 1983, ch. 3, the RPEM algorithm;
/// Ljung 1999, sect. 11.4) is, with cumulative information R_k = lambda_k R_{k-1} + J_k:
///
///     theta_k = theta_{k-1} + R_k^-1 g_k        (StepSpace::Linear, default)      (GN)
///     u_k     = u_{k-1} + R^u_k^-1 (theta o g_k) (StepSpace::Log, u = log theta)
///
/// Both are applied in u = log theta with |Delta u_i| <= max_step and u inside bounds around
/// log theta0, so theta > 0 and Q(theta) PSD (Q0, Phi_i PSD) by construction. The sensitivities
/// and the filter are evaluated at the running estimate (the RPEM approximation); by the usual
/// RPEM argument (Ljung & Soderstrom 1983, ch. 4) the estimate has the asymptotic covariance of
/// the off-line ML estimate, i.e. it reaches the Cramer-Rao bound (docs/math.md, "Whittle
/// Fisher information and the Cramer-Rao bound").
///
/// Why StepSpace::Linear is the default: where S is close to affine in theta (the seed: the
/// innovation covariance is dominated by R and the Q_a term), the one-step Gauss-Newton
/// pseudo-observation theta_{k-1} + g_k / J_k is conditionally unbiased for theta in theta, and
/// theta_k is their information-weighted mean; in u = log theta the same pseudo-observation is
/// biased by (u_{k-1} - u*)^2 / 2 and exp() adds Var(u) / 2, which matters while the estimate
/// is still far from the truth (the first minutes of the seed scenario, started at 2 x S_v).
///
/// Uncertainty: sd(u_i) = sqrt((R^u_k)^-1)_ii, R^u_k = r0 I + sum_j D_j J_j D_j with
/// D_j = diag(theta_{j-1}), the accumulated expected information in u = log theta
/// (NoiseEstimate::theta_sd). Conservative option: the filter is given
/// theta_used = theta_hat o exp(c sd(u)), an upper confidence value while the estimate
/// converges (c = conservative_sigmas; 0 = the ML estimate itself).
#include <Eigen/Cholesky>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "cmkf/det_math.hpp"
#include "cmkf/noise_estimator.hpp"

namespace cmkf {

/// Coordinates of the Gauss-Newton step (both are applied in u = log theta with bounds).
enum class MlStepSpace {
  Linear,  ///< theta += R^-1 g, R the information in theta (see the file comment: less bias)
  Log,     ///< u += (R^u)^-1 (theta o g), R^u the information in u = log theta
};

struct MlEstimatorOptions {
  MlStepSpace step_space = MlStepSpace::Linear;
  /// Prior information r0 on u = log theta (R^u_0 = r0 I; prior sd of u = 1 / sqrt(r0)). In
  /// theta coordinates R_0 = r0 diag(1/theta0^2).
  double prior_information = 1.0;
  /// Bound on every |Delta u_i| per step (a trust region while R_k is small).
  double max_step = 0.5;
  /// u_i = log theta_i stays in [log theta0_i - log_bound, log theta0_i + log_bound].
  double log_bound = 9.210340371976184;  // ln(1e4)
  /// Forgetting of early information (Ljung & Soderstrom 1983, sect. 5.6 style schedule):
  /// lambda_k = 1 - f_k, f_k = forgetting_initial * forgetting_rate^(k-1). 0 = none.
  double forgetting_initial = 0.0;
  double forgetting_rate = 0.99;
  /// theta in force = theta_hat o exp(c sd(u)); 0 gives the ML estimate to the filter.
  double conservative_sigmas = 0.0;
  /// false: theta stays at theta0 (likelihood and score evaluation, tests).
  bool adapt = true;
  /// Accumulate the log-likelihood (L) (one log per step; off on the fast path).
  bool track_log_likelihood = false;
};

namespace detail {
/// Throws unless the options are finite and in range.
void validate(const MlEstimatorOptions& o);
}  // namespace detail

/// Generic RPEM estimator of theta for any LtiModel<N, M, U> with p parameters.
/// The internal filter starts from x_0 = G z_0 with covariance P0 (given, independent of theta).
template <int N, int M, int U>
class MlEstimator final : public NoiseEstimator<N, M, U> {
 public:
  CMKF_NOISE_ESTIMATOR_TYPES(N, M, U);

  /// @pre theta0 has model.parameters() positive finite entries; G is n x m and finite; P0
  ///      symmetric PSD n x n; options valid. @throws cmkf::Error.
  MlEstimator(const Model& model, const VectorX& theta0, Matrix<N, M> G, StateCovariance P0,
              const MlEstimatorOptions& options = {})
      : model_(model), opt_(options), G_(std::move(G)), P0_(std::move(P0)) {
    detail::validate(options);
    const int n = model.states(), p = model.parameters();
    CMKF_ENSURE(theta0.size() == p, "initial theta has {} entries, the model has {} parameters",
                theta0.size(), p);
    CMKF_ENSURE(theta0.allFinite() && (theta0.array() > 0).all(),
                "initial theta must be positive and finite");
    CMKF_ENSURE(G_.rows() == n && G_.cols() == model.measurements() && G_.allFinite(),
                "G must be {}x{} and finite, got {}x{}", n, model.measurements(), G_.rows(),
                G_.cols());
    CMKF_ENSURE(P0_.rows() == n && P0_.cols() == n, "P0 must be {}x{}", n, n);
    detail::ensure_symmetric_psd(P0_, "P0", false);
    theta_ = theta0;
    lo_.resize(p);
    hi_.resize(p);
    for (int i = 0; i < p; ++i) {
      lo_(i) = theta0(i) * det::exp(-opt_.log_bound);
      hi_(i) = theta0(i) * det::exp(opt_.log_bound);
    }
    Ru_ = MatrixX::Identity(p, p) * opt_.prior_information;
    forget_ = opt_.forgetting_initial;
    step_lo_ = det::expm1(-opt_.max_step);
    step_hi_ = det::expm1(opt_.max_step);
    score_ = VectorX::Zero(p);
    g_ = VectorX::Zero(p);
    J_ = MatrixX::Zero(p, p);
    x_ = StateVector::Zero(n);
    P_ = P0_;
    dx_.assign(static_cast<std::size_t>(p), StateVector::Zero(n));
    dP_.assign(static_cast<std::size_t>(p), StateCovariance::Zero(n, n));
    const int m = model.measurements();
    dS_.assign(static_cast<std::size_t>(p), Covariance<M>::Zero(m, m));
    SidS_ = dS_;
    dnu_.assign(static_cast<std::size_t>(p), Vector<M>::Zero(m));
    Sidnu_ = dnu_;
    Q_ = model.Q0();
    eye_ = MatrixX::Identity(p, p);
    Rinv_ = eye_;
    tg_ = r_ = VectorX::Zero(p);
    ldlt_.compute(Ru_);
    est_.theta_latest = theta_;
    est_.theta_sd = VectorX::Constant(p, 1.0 / std::sqrt(opt_.prior_information));
    publish();
  }

  std::string_view name() const override { return "ml"; }

  void start(const MeasurementVector& z0) override {
    CMKF_ENSURE(!started_, "start() called twice");
    detail::ensure_fix(z0, model_.measurements());
    restart(z0);
    started_ = true;
  }

  void update(const InputVector& u_prev, const MeasurementVector& z) override {
    CMKF_ENSURE(started_, "update() before start()");
    detail::ensure_input(u_prev, model_.inputs());
    detail::ensure_fix(z, model_.measurements());
    predict(u_prev);
    if (!absorb(model_.H(), model_.R(), z, dS_, SidS_, dnu_, Sidnu_)) {
      restart(z);  // the internal filter overflowed (adversarial data): start it again
      ++restarts_;
    }
    publish();
  }

  bool handles_partial_measurements() const override { return true; }
  /// A partial measurement's term of (L): (S2)-(S5), (G) and (J) with H_s = H(rows, :),
  /// R_s = R(rows, rows) and z_s = z(rows) (docs/math.md, "Partial measurements").
  void update_rows(const InputVector& u_prev, const MeasurementVector& z,
                   const MeasurementRows& rows) override {
    CMKF_ENSURE(started_, "update_rows() before start()");
    detail::ensure_input(u_prev, model_.inputs());
    detail::ensure_rows(rows, model_.measurements());
    CMKF_ENSURE(z.size() == model_.measurements(), "measurement must have {} entries, got {}",
                model_.measurements(), z.size());
    const auto r = static_cast<Eigen::Index>(rows.size());
    for (Eigen::Index i = 0; i < r; ++i)
      CMKF_ENSURE(std::isfinite(z(rows[static_cast<std::size_t>(i)])),
                  "measurement component {} is not finite", rows[static_cast<std::size_t>(i)]);
    predict(u_prev);
    const MatrixX Hs = model_.H()(rows, Eigen::all);
    const MatrixX Rs = model_.R()(rows, rows);
    const VectorX zs = z(rows);
    const auto pz = static_cast<std::size_t>(model_.parameters());
    partial_dS_.resize(pz);
    partial_SidS_.resize(pz);
    partial_dnu_.resize(pz);
    partial_Sidnu_.resize(pz);
    // A restart needs a complete measurement (x = G z): a partial one cannot give it.
    CMKF_ENSURE(absorb(Hs, Rs, zs, partial_dS_, partial_SidS_, partial_dnu_, partial_Sidnu_),
                "the internal filter overflowed at a partial measurement");
    publish();
  }

  const NoiseEstimate& estimate() const override { return est_; }

  bool handles_missing_measurements() const override { return true; }
  /// An epoch without a measurement adds no term to (L): the internal filter and its
  /// sensitivities only predict ((S1)); the score, the information and theta are unchanged.
  void skip(const InputVector& u_prev) override {
    CMKF_ENSURE(started_, "skip() before start()");
    detail::ensure_input(u_prev, model_.inputs());
    predict(u_prev);
    bool finite = x_.allFinite() && P_.allFinite();
    for (std::size_t i = 0; i < dx_.size(); ++i)
      finite = finite && dx_[i].allFinite() && dP_[i].allFinite();
    CMKF_ENSURE(finite,
                "the internal filter overflowed while predicting over a missing "
                "measurement");
  }

  /// ML point estimate theta_hat (the filter is given estimate().theta).
  const VectorX& theta_hat() const { return theta_; }
  /// sum_k g_k (G): with adapt = false, the gradient of (L) at theta0.
  const VectorX& score() const { return score_; }
  /// (L) at the running estimates (needs track_log_likelihood).
  double log_likelihood() const { return loglik_; }
  /// R^u_k, the accumulated information in u = log theta.
  const MatrixX& information_log() const { return Ru_; }
  /// The last step's score (G) and information increment (J), in theta.
  const VectorX& last_score() const { return g_; }
  const MatrixX& last_information() const { return J_; }
  const StateVector& x() const { return x_; }
  const StateCovariance& P() const { return P_; }
  const std::vector<StateVector>& state_sensitivity() const { return dx_; }
  const std::vector<StateCovariance>& covariance_sensitivity() const { return dP_; }
  std::int64_t restarts() const { return restarts_; }

 private:
  // Prediction at the running estimate, and (S1).
  void predict(const InputVector& u_prev) {
    const auto& F = model_.F();
    const auto pz = static_cast<std::size_t>(model_.parameters());
    x_ = F * x_ + model_.B() * u_prev;
    Q_ = model_.Q0();
    for (std::size_t i = 0; i < pz; ++i) Q_ += theta_(static_cast<int>(i)) * model_.Phi()[i];
    P_ = F * P_ * F.transpose() + Q_;
    P_ = 0.5 * (P_ + P_.transpose()).eval();
    for (std::size_t i = 0; i < pz; ++i) {
      dx_[i] = F * dx_[i];
      dP_[i] = F * dP_[i] * F.transpose() + model_.Phi()[i];
      dP_[i] = 0.5 * (dP_[i] + dP_[i].transpose()).eval();
    }
  }

  // The measurement update of the internal filter with (H, R, z) and its term of (L): the
  // innovation and (S2), (G), (J), then (S3)-(S5) at theta_{k-1}, and the step (GN). H is the
  // model's (full measurement) or its rows (partial: dynamic sizes), the scratch vectors of the
  // same measurement size. Returns false if the filter or its sensitivities overflowed.
  template <class HMatrix, class RMatrix, class ZVector, class CovS, class VecS>
  bool absorb(const HMatrix& H, const RMatrix& R, const ZVector& z, std::vector<CovS>& dS,
              std::vector<CovS>& SidS, std::vector<VecS>& dnu, std::vector<VecS>& Sidnu) {
    constexpr int Ms = VecS::RowsAtCompileTime;
    const int n = model_.states();
    const auto pz = static_cast<std::size_t>(model_.parameters());
    // Innovation and (S2).
    const Matrix<N, Ms> PHt = P_ * H.transpose();
    const CovS S = H * PHt + R;
    const Eigen::LLT<CovS> llt(S);
    CMKF_ENSURE(llt.info() == Eigen::Success, "innovation covariance S is not positive definite");
    const VecS nu = z - H * x_;
    const VecS a = llt.solve(nu);
    for (std::size_t i = 0; i < pz; ++i) {
      dS[i] = H * dP_[i] * H.transpose();
      dnu[i] = -(H * dx_[i]);
      SidS[i] = llt.solve(dS[i]);
      Sidnu[i] = llt.solve(dnu[i]);
    }
    // (G) and (J).
    for (std::size_t i = 0; i < pz; ++i) {
      const auto ii = static_cast<int>(i);
      g_(ii) = -0.5 * (SidS[i].trace() - a.dot(dS[i] * a)) - dnu[i].dot(a);
      for (std::size_t j = 0; j <= i; ++j) {
        const auto jj = static_cast<int>(j);
        J_(ii, jj) = dnu[i].dot(Sidnu[j]) + 0.5 * (SidS[i] * SidS[j]).trace();
        J_(jj, ii) = J_(ii, jj);
      }
    }
    if (opt_.track_log_likelihood) {
      const auto L = llt.matrixL();
      double logdet = 0.0;
      for (Eigen::Index r = 0; r < S.rows(); ++r) logdet += 2.0 * std::log(L(r, r));
      loglik_ += -0.5 * (logdet + nu.dot(a));
    }
    // Measurement update of the filter and (S3)-(S5), still at theta_{k-1}.
    const Matrix<N, Ms> K = llt.solve(PHt.transpose()).transpose();
    const StateCovariance IKH = StateCovariance::Identity(n, n) - K * H;
    for (std::size_t i = 0; i < pz; ++i) {
      const Matrix<N, Ms> dW = dP_[i] * H.transpose() - K * dS[i];
      const Matrix<N, Ms> dK = llt.solve(dW.transpose()).transpose();
      dx_[i] += dK * nu + K * dnu[i];
      dP_[i] = IKH * dP_[i] * IKH.transpose();
      dP_[i] = 0.5 * (dP_[i] + dP_[i].transpose()).eval();
    }
    x_ += K * nu;
    P_ = IKH * P_ * IKH.transpose() + K * R * K.transpose();
    P_ = 0.5 * (P_ + P_.transpose()).eval();
    ++samples_;
    if (g_.allFinite() && J_.allFinite()) {
      score_ += g_;
      step();
    } else {
      ++refused_;
    }
    bool finite = x_.allFinite() && P_.allFinite();
    for (std::size_t i = 0; i < pz; ++i)
      finite = finite && dx_[i].allFinite() && dP_[i].allFinite();
    return finite;
  }

  void restart(const MeasurementVector& z) {
    x_ = G_ * z;
    P_ = P0_;
    for (auto& d : dx_) d.setZero();
    for (auto& d : dP_) d.setZero();
  }

  // (GN) with the trust region in u; Ru_ always accumulates the information in u.
  void step() {
    const int p = model_.parameters();
    const double lambda = 1.0 - forget_;
    forget_ *= opt_.forgetting_rate;
    for (int i = 0; i < p; ++i)
      for (int j = 0; j < p; ++j) Ru_(i, j) = lambda * Ru_(i, j) + theta_(i) * J_(i, j) * theta_(j);
    ldlt_.compute(Ru_);
    if (!opt_.adapt) return;
    // Gauss-Newton increment of u = log theta: r = (R^u_k)^-1 (theta o g_k).
    tg_ = theta_.cwiseProduct(g_);
    r_ = ldlt_.solve(tg_);
    const VectorX& r = r_;
    for (int i = 0; i < p; ++i) {
      if (opt_.step_space == MlStepSpace::Log) {
        const double d = std::clamp(r(i), -opt_.max_step, opt_.max_step);
        theta_(i) = std::clamp(theta_(i) * det::exp(d), lo_(i), hi_(i));
      } else {
        const double d = std::clamp(r(i), step_lo_, step_hi_);
        theta_(i) = std::clamp(theta_(i) * (1.0 + d), lo_(i), hi_(i));
      }
    }
  }

  void publish() {
    const int p = model_.parameters();
    est_.theta_latest = theta_;
    if (p == 1) {
      est_.theta_sd(0) = 1.0 / std::sqrt(Ru_(0, 0));
    } else {
      if (samples_ == 0) ldlt_.compute(Ru_);
      Rinv_ = ldlt_.solve(eye_);
      est_.theta_sd = Rinv_.diagonal().cwiseSqrt();
    }
    est_.theta = theta_;
    if (opt_.conservative_sigmas != 0.0)
      for (int i = 0; i < p; ++i)
        est_.theta(i) = theta_(i) * det::exp(opt_.conservative_sigmas * est_.theta_sd(i));
    est_.samples = samples_;
    est_.admissible = samples_ > 0;
    est_.inadmissible_steps = refused_;
  }

  Model model_;
  MlEstimatorOptions opt_;
  Matrix<N, M> G_;
  StateCovariance P0_;
  bool started_ = false;
  StateVector x_;
  StateCovariance P_;
  std::vector<StateVector> dx_;
  std::vector<StateCovariance> dP_;
  VectorX theta_, lo_, hi_, score_, g_;
  MatrixX Ru_, J_, Rinv_, eye_;
  Eigen::LDLT<MatrixX> ldlt_;
  VectorX tg_, r_;
  StateCovariance Q_;
  std::vector<Covariance<M>> dS_, SidS_;
  std::vector<Vector<M>> dnu_, Sidnu_;
  std::vector<MatrixX> partial_dS_, partial_SidS_;  // update_rows' scratch (its sizes vary)
  std::vector<VectorX> partial_dnu_, partial_Sidnu_;
  double forget_ = 0.0, step_lo_ = 0.0, step_hi_ = 0.0;
  double loglik_ = 0.0;
  std::int64_t samples_ = 0, refused_ = 0, restarts_ = 0;
  NoiseEstimate est_;
};

CMKF_ESTIMATOR_INSTANCES(extern, MlEstimator);

}  // namespace cmkf
