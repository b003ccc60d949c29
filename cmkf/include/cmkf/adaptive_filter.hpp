#pragma once
/// @file adaptive_filter.hpp
/// The CMKF: a Kalman filter that propagates with the noise parameters in force from an
/// on-line estimator (paper eq. (23) with Q_a replaced by its current admissible estimate).
#include <memory>

#include "cmkf/kalman_filter.hpp"
#include "cmkf/noise_estimator.hpp"

namespace cmkf {

template <int N, int M, int U>
class AdaptiveKalmanFilter {
 public:
  using Model = LtiModel<N, M, U>;
  using Estimator = NoiseEstimator<N, M, U>;

  /// @pre estimator non-null; x0, P0 as for KalmanFilter. z0 is the fix x0 was built from; it
  ///      starts the estimator (the filter itself has already used it).
  AdaptiveKalmanFilter(const Model& model, std::unique_ptr<Estimator> estimator, Vector<N> x0,
                       Covariance<N> P0, const Vector<M>& z0,
                       const KalmanFilterOptions& options = {})
      : filter_(model, std::move(x0), std::move(P0), options), estimator_(std::move(estimator)) {
    CMKF_ENSURE(estimator_ != nullptr, "an estimator is required");
    estimator_->start(z0);
  }

  /// Propagates with u_{k-1} and the parameters in force (data up to z_{k-1}), updates with
  /// z_k, then lets the estimator take (u_{k-1}, z_k).
  const Innovation<M>& step(const Vector<U>& u_prev, const Vector<M>& z) {
    predict(u_prev);
    return update(u_prev, z);
  }
  /// step() in two halves, for a caller that decides between them (an innovation gate):
  /// predict(u_{k-1}), then update(u_{k-1}, z_k) or, for a measurement edited out, skip(u_{k-1}),
  /// where the estimator carries the input and forms nothing from the epoch
  /// (NoiseEstimator::skip). predict + update are step()'s operations in step()'s order.
  void predict(const Vector<U>& u_prev) {
    filter_.predict(u_prev, filter_.model().Q(estimator_->estimate().theta));
  }
  const Innovation<M>& update(const Vector<U>& u_prev, const Vector<M>& z) {
    const Innovation<M>& inn = filter_.update(z);
    estimator_->update(u_prev, z);
    return inn;
  }
  /// @pre estimator().handles_missing_measurements()
  void skip(const Vector<U>& u_prev) { estimator_->skip(u_prev); }

  const KalmanFilter<N, M, U>& filter() const { return filter_; }
  const Estimator& estimator() const { return *estimator_; }

 private:
  KalmanFilter<N, M, U> filter_;
  std::unique_ptr<Estimator> estimator_;
};

}  // namespace cmkf
