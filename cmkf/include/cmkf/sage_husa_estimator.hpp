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

#include "cmkf/noise_basis.hpp"
#include "cmkf/noise_estimator.hpp"

namespace cmkf {

struct SageHusaOptions {
  double fading = 0.99;  ///< b in (0, 1)
  Admissibility admissibility = Admissibility::PositiveParameters;
};

template <int N, int M, int U>
class SageHusaEstimator final : public NoiseEstimator<N, M, U> {
 public:
  using Model = LtiModel<N, M, U>;
  using typename NoiseEstimator<N, M, U>::MeasurementVector;
  using typename NoiseEstimator<N, M, U>::InputVector;
  using StateCovariance = Covariance<N>;

  /// The internal filter starts at x_0 = G z_0 with covariance P0, and Q_0 = Q(theta0).
  /// @pre theta0 admissible; G n x m finite; P0 symmetric PSD; 0 < fading < 1.
  SageHusaEstimator(const Model& model, const VectorX& theta0, Matrix<N, M> G, StateCovariance P0,
                    const SageHusaOptions& options = {})
      : model_(model),
        dyn_(to_dynamic(model)),
        basis_(dyn_),
        options_(options),
        G_(std::move(G)),
        P_(std::move(P0)) {
    CMKF_ENSURE(std::isfinite(options.fading) && options.fading > 0.0 && options.fading < 1.0,
                "sage_husa fading factor must be in (0, 1), got {}", options.fading);
    detail::ensure_own_filter_start(dyn_, theta0, G_, P_, options.admissibility);
    const int n = model.states();
    Q_ = model.Q(theta0);
    x_ = Vector<N>::Zero(n);
    I_ = StateCovariance::Identity(n, n);
    est_.theta = theta0;
    est_.theta_latest =
        VectorX::Constant(model.parameters(), std::numeric_limits<double>::quiet_NaN());
  }

  std::string_view name() const override { return "sage_husa"; }

  void start(const MeasurementVector& z0) override {
    CMKF_ENSURE(!started_, "start() called twice");
    detail::ensure_fix(z0, model_.measurements());
    x_ = G_ * z0;
    started_ = true;
  }

  void update(const InputVector& u_prev, const MeasurementVector& z) override {
    CMKF_ENSURE(started_, "update() before start()");
    detail::ensure_input(u_prev, model_.inputs());
    detail::ensure_fix(z, model_.measurements());
    const auto& F = model_.F();
    const auto& H = model_.H();
    ++steps_;
    x_ = F * x_ + model_.B() * u_prev;
    const StateCovariance FPF = F * P_ * F.transpose();
    const StateCovariance Pm = FPF + Q_;
    const Matrix<N, M> PHt = Pm * H.transpose();
    const Covariance<M> S = H * PHt + model_.R();
    const Eigen::LLT<Covariance<M>> llt(S);
    if (llt.info() != Eigen::Success || !Pm.allFinite()) {
      P_ = 0.5 * (Pm + Pm.transpose());  // prediction only; Q kept (counted)
      ++filter_failures_;
      return;
    }
    const Vector<M> nu = z - H * x_;
    const Gain<N, M> K = llt.solve(PHt.transpose()).transpose();
    x_ += K * nu;
    const StateCovariance IKH = I_ - K * H;
    P_ = IKH * Pm * IKH.transpose() + K * model_.R() * K.transpose();
    P_ = 0.5 * (P_ + P_.transpose()).eval();
    // (SH1), (SH2) with k = steps_.
    bk_ *= options_.fading;  // b^k
    const double d = (1.0 - options_.fading) / (1.0 - bk_ * options_.fading);
    const Vector<N> Knu = K * nu;
    Q_ = (1.0 - d) * Q_ + d * (Knu * Knu.transpose() + P_ - FPF);
    Q_ = 0.5 * (Q_ + Q_.transpose()).eval();
    if (!is_psd(Q_)) ++indefinite_steps_;
    est_.theta_latest = basis_.theta(Q_);
    ++est_.samples;
    est_.admissible = admissible_theta(dyn_, est_.theta_latest, options_.admissibility);
    if (est_.admissible) {
      est_.theta = est_.theta_latest;
    } else {
      ++est_.inadmissible_steps;
    }
  }

  const NoiseEstimate& estimate() const override { return est_; }

  bool handles_missing_measurements() const override { return true; }
  /// Prediction only with the Q_k in force; (SH1)-(SH2) take no step.
  void skip(const InputVector& u_prev) override {
    CMKF_ENSURE(started_, "skip() before start()");
    detail::ensure_input(u_prev, model_.inputs());
    x_ = model_.F() * x_ + model_.B() * u_prev;
    const StateCovariance Pm = model_.F() * P_ * model_.F().transpose() + Q_;
    P_ = 0.5 * (Pm + Pm.transpose());
  }

  /// Q_k of (SH2), raw (possibly indefinite).
  const StateCovariance& Q_estimate() const { return Q_; }
  /// Steps at which Q_k was not PSD.
  std::int64_t indefinite_steps() const { return indefinite_steps_; }
  /// Steps at which S_k was not positive definite (prediction only).
  std::int64_t filter_failures() const { return filter_failures_; }
  const Vector<N>& x() const { return x_; }
  const StateCovariance& P() const { return P_; }

 private:
  Model model_;
  DynamicModel dyn_;
  NoiseBasisProjection basis_;
  SageHusaOptions options_;
  Matrix<N, M> G_;
  StateCovariance P_, Q_, I_;
  Vector<N> x_;
  bool started_ = false;
  double bk_ = 1.0;
  std::int64_t steps_ = 0, indefinite_steps_ = 0, filter_failures_ = 0;
  NoiseEstimate est_;
};

CMKF_ESTIMATOR_INSTANCES(extern, SageHusaEstimator);

}  // namespace cmkf
