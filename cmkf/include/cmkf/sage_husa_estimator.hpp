#pragma once
/// @file sage_husa_estimator.hpp
/// The Sage-Husa adaptive filter's process-noise estimate as a theta estimator
/// (`filter.estimator = "sage_husa"`; Sage & Husa 1969, in its usual fading-memory form), a
/// baseline reported as it is: its loss of positive semidefiniteness and its bias are counted
/// and exposed, never repaired.
///
/// Its own Kalman filter runs with the running estimate Q_{k-1} (Joseph update):
///
///     P-_k = F P_{k-1} F^T + Q_{k-1},  nu_k = z_k - H x-_k,  S_k = H P-_k H^T + R,
///     K_k = P-_k H^T S_k^-1,           P_k = (I - K H) P-_k (I - K H)^T + K R K^T,
///     d_k = (1 - b) / (1 - b^(k+1)),                                                   (SH1)
///     Q_k = (1 - d_k) Q_{k-1} + d_k (K_k nu_k nu_k^T K_k^T + P_k - F P_{k-1} F^T)      (SH2)
///
/// (fading factor b; d_k -> 1 - b, an exponential window of about 1 / (1 - b) steps). Since
/// P_k = P-_k - K S K^T at the optimal gain, (SH2) is Q_{k-1} + d_k K (nu nu^T - S) K^T: a
/// rank-m correction that turns Q indefinite whenever nu nu^T < S in the gain's directions.
/// theta_latest = the least-squares fit of Q_k on the Phi basis (noise_basis.hpp), reported
/// raw; admissible / inadmissible_steps under the options' rule; Q_k itself is exposed, with
/// a count of the steps at which it was not PSD. When S_k is not positive definite (possible
/// once Q is indefinite) the step only predicts, Q is kept, and the failure is counted.
/// @note docs/baselines.md, "sage_husa: the Sage-Husa fading-memory estimate of Q".
#include <Eigen/Cholesky>
#include <cmath>
#include <limits>

#include "cmkf/own_filter_estimator.hpp"

namespace cmkf {

struct SageHusaOptions {
  double fading = 0.99;  ///< b in (0, 1)
  Admissibility admissibility = Admissibility::PositiveParameters;
};

template <int N, int M, int U>
class SageHusaEstimator final : public detail::OwnFilterEstimator<N, M, U> {
  using Base = detail::OwnFilterEstimator<N, M, U>;

 public:
  CMKF_NOISE_ESTIMATOR_TYPES(N, M, U);

  /// The internal filter starts at x_0 = G z_0 with covariance P0, and Q_0 = Q(theta0).
  /// @pre theta0 admissible; G n x m finite; P0 symmetric PSD; 0 < fading < 1.
  SageHusaEstimator(const Model& model, const VectorX& theta0, Matrix<N, M> G, StateCovariance P0,
                    const SageHusaOptions& options = {})
      : Base(model, std::move(G), std::move(P0)), options_(options) {
    CMKF_ENSURE(std::isfinite(options.fading) && options.fading > 0.0 && options.fading < 1.0,
                "sage_husa fading factor must be in (0, 1), got {}", options.fading);
    this->start_filter(theta0, options.admissibility);
  }

  std::string_view name() const override { return "sage_husa"; }

  /// Q_k of (SH2), raw (possibly indefinite).
  const StateCovariance& Q_estimate() const { return this->Q_; }
  /// Steps at which Q_k was not PSD.
  std::int64_t indefinite_steps() const { return indefinite_steps_; }

 private:
  void step(const InputVector& u_prev, const MeasurementVector& z) override {
    const auto& F = this->model_.F();
    const auto& H = this->model_.H();
    const auto& R = this->model_.R();
    StateCovariance& P = this->P_;
    StateCovariance& Q = this->Q_;
    Vector<N>& x = this->x_;
    NoiseEstimate& est = this->est_;
    x = F * x + this->model_.B() * u_prev;
    const StateCovariance FPF = F * P * F.transpose();
    const StateCovariance Pm = FPF + Q;
    const Matrix<N, M> PHt = Pm * H.transpose();
    const Covariance<M> S = H * PHt + R;
    const Eigen::LLT<Covariance<M>> llt(S);
    if (llt.info() != Eigen::Success || !Pm.allFinite()) {
      P = 0.5 * (Pm + Pm.transpose());  // prediction only; Q kept (counted)
      ++this->filter_failures_;
      return;
    }
    const Vector<M> nu = z - H * x;
    const Gain<N, M> K = llt.solve(PHt.transpose()).transpose();
    x += K * nu;
    const StateCovariance IKH = this->I_ - K * H;
    P = IKH * Pm * IKH.transpose() + K * R * K.transpose();
    P = 0.5 * (P + P.transpose()).eval();
    // (SH1), (SH2) with k = steps_.
    bk_ *= options_.fading;  // b^k
    const double d = (1.0 - options_.fading) / (1.0 - bk_ * options_.fading);
    const Vector<N> Knu = K * nu;
    Q = (1.0 - d) * Q + d * (Knu * Knu.transpose() + P - FPF);
    Q = 0.5 * (Q + Q.transpose()).eval();
    if (!is_psd(Q)) ++indefinite_steps_;
    est.theta_latest = this->basis_.theta(Q);
    ++est.samples;
    detail::record_raw_theta(est, this->dyn_, options_.admissibility);
  }

  SageHusaOptions options_;
  double bk_ = 1.0;
  std::int64_t indefinite_steps_ = 0;
};

CMKF_ESTIMATOR_INSTANCES(extern, SageHusaEstimator);

}  // namespace cmkf
