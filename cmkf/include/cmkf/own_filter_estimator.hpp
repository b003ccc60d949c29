#pragma once
/// @file own_filter_estimator.hpp
/// What the two baselines that run a Kalman filter of their own share (sage_husa_estimator.hpp,
/// vb_estimator.hpp; docs/baselines.md): the filter started at x_0 = G z_0 with covariance P0,
/// its prediction with the Q in force when an epoch has no measurement, the data preconditions
/// and the estimate. Each estimator adds its update() (its own recursion for Q or P_{k|k-1}).
#include <cstdint>

#include "cmkf/noise_basis.hpp"
#include "cmkf/noise_estimator.hpp"

namespace cmkf::detail {

template <int N, int M, int U>
class OwnFilterEstimator : public NoiseEstimator<N, M, U> {
 public:
  CMKF_NOISE_ESTIMATOR_TYPES(N, M, U);

  const Vector<N>& x() const { return x_; }
  const StateCovariance& P() const { return P_; }
  /// Steps at which the innovation covariance was not positive definite (prediction only).
  std::int64_t filter_failures() const { return filter_failures_; }

  void start(const MeasurementVector& z0) final {
    CMKF_ENSURE(!started_, "start() called twice");
    ensure_fix(z0, model_.measurements());
    x_ = G_ * z0;
    started_ = true;
  }

  /// Checks the data and counts the step; the estimator's own recursion is step().
  void update(const InputVector& u_prev, const MeasurementVector& z) final {
    CMKF_ENSURE(started_, "update() before start()");
    ensure_input(u_prev, model_.inputs());
    ensure_fix(z, model_.measurements());
    ++steps_;
    step(u_prev, z);
  }

  const NoiseEstimate& estimate() const final { return est_; }

  bool handles_missing_measurements() const final { return true; }
  /// Prediction only, with the Q in force (Sage-Husa's Q_k, VB's nominal Q~), as when the
  /// innovation covariance is not positive definite: the estimator's recursion takes no step.
  void skip(const InputVector& u_prev) final {
    CMKF_ENSURE(started_, "skip() before start()");
    ensure_input(u_prev, model_.inputs());
    x_ = model_.F() * x_ + model_.B() * u_prev;
    const StateCovariance Pm = model_.F() * P_ * model_.F().transpose() + Q_;
    P_ = 0.5 * (Pm + Pm.transpose());
  }

 protected:
  /// The members only: the estimator checks its options first, then calls start_filter().
  OwnFilterEstimator(const Model& model, Matrix<N, M> G, StateCovariance P0)
      : model_(model), dyn_(to_dynamic(model)), basis_(dyn_), G_(std::move(G)), P_(std::move(P0)) {}

  /// Q_0 = Q(theta0), the estimate theta0 (no raw value yet).
  /// @pre theta0 admissible under `rule`; G n x m finite; P0 symmetric PSD. @throws cmkf::Error.
  void start_filter(const VectorX& theta0, Admissibility rule) {
    ensure_own_filter_start(dyn_, theta0, G_, P_, rule);
    const int n = model_.states();
    Q_ = model_.Q(theta0);
    x_ = Vector<N>::Zero(n);
    I_ = StateCovariance::Identity(n, n);
    start_estimate(est_, theta0);
  }

  /// update(u_{k-1}, z_k) after its data checks.
  virtual void step(const InputVector& u_prev, const MeasurementVector& z) = 0;

  Model model_;
  DynamicModel dyn_;
  NoiseBasisProjection basis_;
  Matrix<N, M> G_;
  /// Q_: what the filter predicts with (Sage-Husa's running Q_k, VB's nominal Q~ = Q(theta0)).
  StateCovariance P_, Q_, I_;
  Vector<N> x_;
  bool started_ = false;
  std::int64_t steps_ = 0, filter_failures_ = 0;
  NoiseEstimate est_;
};

}  // namespace cmkf::detail
