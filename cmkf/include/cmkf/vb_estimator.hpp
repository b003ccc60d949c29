#pragma once
/// @file vb_estimator.hpp
/// The variational-Bayes adaptive Kalman filter of Huang, Zhang, Wu and Chambers ("A novel
/// adaptive Kalman filter with inaccurate process and measurement noise covariance matrices",
/// IEEE TAC 63(2), 2018, Algorithm 1) as a theta estimator (`filter.estimator = "vb"`;
/// docs/baselines.md, "vb").
///
/// Its own filter runs with a nominal Q~ = Q(theta0) and places inverse-Wishart priors on the
/// predicted covariance P_{k|k-1} and on R. Per step, with the prior P~ = F P_{k-1} F^T + Q~:
///
///     t_k = n + tau + 2,  T_prior = tau P~,                                              (V1)
///     u_k = rho (u_{k-1} - m - 1) + m + 2,  U_prior = rho U_{k-1},
///
/// then `iterations` fixed-point passes from x^(0) = x~ = F x_{k-1} + B u, P^(0) = P~:
///
///     T = T_prior + P^(i) + (x^(i) - x~)(x^(i) - x~)^T,   P_k|k-1 = T / (t_k - n - 1),     (V2)
///     U = U_prior + (z - H x^(i))(z - H x^(i))^T + H P^(i) H^T,   R_k = U / (u_k - m - 1),
///     K = P_k|k-1 H^T (H P_k|k-1 H^T + R_k)^-1,  x^(i+1) = x~ + K (z - H x~),
///     P^(i+1) = (I - K H) P_k|k-1 (I - K H)^T + K R_k K^T   (Joseph form; the paper's
///               P - K H P at this gain),
///
/// and x_k, P_k, U_k are the last pass's. The defaults are the paper's: tau = 3,
/// rho = 1 - exp(-4), 10 passes; u_0 = m + 1 + tau and U_0 = tau R (the prior mean of R is the
/// model's R with the same strength as P's).
///
/// theta: the method estimates P_{k|k-1}, not Q. Q is recovered as the step's
/// Qhat_k = P_k|k-1 - F P_{k-1} F^T = Q~ + (P^(i) + d d^T - P~) / (tau + 1) (from (V2)),
/// averaged over all steps so far, and theta_latest is the least-squares fit of that mean on
/// the Phi basis (noise_basis.hpp); the seed's admissibility rule decides what is used. Nothing
/// makes that fixed point the true Q: the correction is the step's excess of the posterior
/// spread over the prior, divided by tau + 1. With P and R both adapting, a large innovation
/// can be explained by either, and on models where H does not separate them (a measured random
/// walk, the seed's position and velocity fixes) the R estimate drifts toward zero while the
/// state follows the measurements (measured in vb_estimator_test and docs/baselines.md). That
/// is the method's behaviour, reported as it is. R_k and its running mean are exposed
/// (NoiseEstimate::R).
/// @note docs/baselines.md, "vb: the variational-Bayes adaptive filter".
#include <Eigen/Cholesky>
#include <cmath>
#include <limits>

#include "cmkf/own_filter_estimator.hpp"

namespace cmkf {

struct VbOptions {
  double tau = 3.0;                   ///< tuning of the prior on P_{k|k-1} (> 0)
  double rho = 1.0 - std::exp(-4.0);  ///< forgetting of the R posterior, in (0, 1]
  int iterations = 10;                ///< fixed-point passes per step, >= 1
  Admissibility admissibility = Admissibility::PositiveParameters;
};

namespace detail {
void validate(const VbOptions& o);
}  // namespace detail

template <int N, int M, int U>
class VbEstimator final : public detail::OwnFilterEstimator<N, M, U> {
  using Base = detail::OwnFilterEstimator<N, M, U>;

 public:
  CMKF_NOISE_ESTIMATOR_TYPES(N, M, U);

  /// Its filter starts at x_0 = G z_0 with covariance P0.
  /// @pre theta0 admissible; G n x m finite; P0 symmetric PSD. @throws cmkf::Error.
  VbEstimator(const Model& model, const VectorX& theta0, Matrix<N, M> G, StateCovariance P0,
              const VbOptions& options = {})
      : Base(model, std::move(G), std::move(P0)), options_(options) {
    detail::validate(options);
    this->start_filter(theta0, options.admissibility);
    const int n = model.states(), m = model.measurements();
    u_ = static_cast<double>(m) + 1.0 + options.tau;
    U_ = options.tau * model.R();
    Qsum_ = StateCovariance::Zero(n, n);
    Qmean_ = Qsum_;
    Rsum_ = MeasurementCovariance::Zero(m, m);
    this->est_.R = model.R();
  }

  std::string_view name() const override { return "vb"; }

  /// The running mean of Qhat_k (theta_latest is its basis fit).
  const StateCovariance& Q_mean() const { return Qmean_; }
  /// The running mean of R_k over the steps so far.
  MeasurementCovariance R_mean() const {
    return this->est_.samples > 0
               ? MeasurementCovariance(Rsum_ / static_cast<double>(this->est_.samples))
               : MeasurementCovariance(this->model_.R());
  }

 private:
  void step(const InputVector& u_prev, const MeasurementVector& z) override {
    const auto& F = this->model_.F();
    const auto& H = this->model_.H();
    const StateCovariance& Qn = this->Q_;  // the nominal Q~
    NoiseEstimate& est = this->est_;
    const double m = this->model_.measurements();
    const Vector<N> xp = F * this->x_ + this->model_.B() * u_prev;
    const StateCovariance FPF = F * this->P_ * F.transpose();
    const StateCovariance T_prior = options_.tau * (FPF + Qn);
    // (V1): t_k - n - 1 = tau + 1.
    const double t_dof = options_.tau + 1.0;
    const double u_k = options_.rho * (u_ - m - 1.0) + m + 2.0;
    const MeasurementCovariance U_prior = options_.rho * U_;
    Vector<N> xi = xp;
    StateCovariance Pi = FPF + Qn, Pk = Pi;
    MeasurementCovariance Uk = U_prior, Rk = this->model_.R();
    const Vector<M> nu = z - H * xp;
    for (int i = 0; i < options_.iterations; ++i) {
      // (V2)
      const Vector<N> d = xi - xp;
      Pk = (T_prior + Pi + d * d.transpose()) / t_dof;
      const Vector<M> e = z - H * xi;
      Uk = U_prior + e * e.transpose() + H * Pi * H.transpose();
      Rk = Uk / (u_k - m - 1.0);
      const Matrix<N, M> PHt = Pk * H.transpose();
      const MeasurementCovariance S = H * PHt + Rk;
      const Eigen::LLT<MeasurementCovariance> llt(S);
      if (llt.info() != Eigen::Success || !Pk.allFinite() || !Rk.allFinite()) {
        // Prediction only; the posteriors kept (counted).
        this->x_ = xp;
        this->P_ = 0.5 * (FPF + Qn + (FPF + Qn).transpose());
        ++this->filter_failures_;
        return;
      }
      const Gain<N, M> K = llt.solve(PHt.transpose()).transpose();
      xi = xp + K * nu;
      const StateCovariance IKH = this->I_ - K * H;
      Pi = IKH * Pk * IKH.transpose() + K * Rk * K.transpose();
      Pi = 0.5 * (Pi + Pi.transpose()).eval();
    }
    this->x_ = xi;
    this->P_ = Pi;
    u_ = u_k;
    U_ = 0.5 * (Uk + Uk.transpose());
    // theta from the running mean of Qhat_k = P_k|k-1 - F P_{k-1} F^T.
    Qsum_ += Pk - FPF;
    Rsum_ += Rk;
    ++est.samples;
    const double count = static_cast<double>(est.samples);
    Qmean_ = Qsum_ / count;
    Qmean_ = 0.5 * (Qmean_ + Qmean_.transpose()).eval();
    est.R = 0.5 * (Rk + Rk.transpose());
    est.theta_latest = this->basis_.theta(Qmean_);
    detail::record_raw_theta(est, this->dyn_, options_.admissibility);
  }

  VbOptions options_;
  StateCovariance Qsum_, Qmean_;
  MeasurementCovariance U_, Rsum_;
  double u_ = 0.0;
};

CMKF_ESTIMATOR_INSTANCES(extern, VbEstimator);

}  // namespace cmkf
