#pragma once
/// @file sized_kalman_filter.hpp
/// A Kalman filter on dynamic-size data (VectorX, MatrixX: any model file) whose arithmetic
/// runs with fixed-size Eigen types when the model's (states, measurements) is in the table
/// of sizes compiled in (sized_kalman_sizes()), and with dynamic types otherwise.
///
/// Same equations, same Joseph form and Cholesky solves as KalmanFilter (it IS a
/// KalmanFilter<N, M, Dynamic> inside): only the storage differs. Fixed sizes remove every
/// heap allocation and let Eigen unroll the small products, which is most of the generic
/// path's cost per step (docs/architecture.md, "Speed of the generic path"). The result can
/// differ from KalmanFilter<Dynamic, ...> in the last bits (Eigen orders some sums
/// differently for fixed and dynamic sizes); it is the same bits for the same model on every
/// run, thread, shard and machine of a campaign.
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "cmkf/kalman_filter.hpp"
#include "cmkf/lti_model.hpp"

namespace cmkf {

namespace detail {

/// The type-erased filter: one implementation per (N, M) of the table, plus (Dynamic, Dynamic).
/// The mirrors x, P and last hold the filter's state in dynamic storage after every call.
class SizedKalmanCore {
 public:
  virtual ~SizedKalmanCore() = default;
  virtual std::unique_ptr<SizedKalmanCore> clone() const = 0;
  virtual void reset(const VectorX& x0, const MatrixX& P0) = 0;
  virtual void predict(const VectorX& u, const MatrixX& Q) = 0;
  virtual void update(const VectorX& z) = 0;
  virtual void update_rows(const VectorX& z, const MeasurementRows& rows) = 0;
  virtual bool fixed_size() const = 0;

  VectorX x;
  MatrixX P;
  Innovation<Dynamic> last;
};

}  // namespace detail

/// (states, measurements) pairs that run at fixed sizes, in table order.
const std::vector<std::pair<int, int>>& sized_kalman_sizes();

/// y = L^-1 e for the Cholesky factor L of P = L L^T (so e^T P^-1 e = |y|^2; no inverse), at
/// fixed size when P is at most kSizedMaxWhiten x kSizedMaxWhiten, dynamic otherwise: the
/// NEES, NIS and whitened innovations of every step of a campaign.
/// @pre e.size() == P.rows() == P.cols().
/// @return false (y unspecified) if P is not positive definite.
inline constexpr int kSizedMaxWhiten = 9;
bool sized_whiten(const VectorX& e, const MatrixX& P, VectorX& y);

class SizedKalmanFilter {
 public:
  /// @pre model valid (LtiModel checks it); x0 has model.states() finite entries; P0 symmetric
  ///      positive definite of that size.
  /// @throws cmkf::Error otherwise.
  SizedKalmanFilter(const DynamicModel& model, const VectorX& x0, const MatrixX& P0,
                    const KalmanFilterOptions& options = {});
  SizedKalmanFilter(const SizedKalmanFilter& other) : core_(other.core_->clone()) {}
  SizedKalmanFilter& operator=(const SizedKalmanFilter& other) {
    if (this != &other) core_ = other.core_->clone();
    return *this;
  }
  SizedKalmanFilter(SizedKalmanFilter&&) noexcept = default;
  SizedKalmanFilter& operator=(SizedKalmanFilter&&) noexcept = default;
  ~SizedKalmanFilter() = default;

  /// Restart at (x0, P0) without rebuilding the model. @pre as for the constructor.
  void reset(const VectorX& x0, const MatrixX& P0) { core_->reset(x0, P0); }
  /// x^- = F x + B u, P^- = F P F^T + Q. @note Paper eqs. (17), (23).
  void predict(const VectorX& u, const MatrixX& Q) { core_->predict(u, Q); }
  /// Joseph-form update with z. @note Paper eqs. (24)-(27).
  /// @throws cmkf::Error if S is not positive definite.
  const Innovation<Dynamic>& update(const VectorX& z) {
    core_->update(z);
    return core_->last;
  }

  /// Update with the components `rows` of z only (KalmanFilter::update_rows): the innovation
  /// returned (and last_innovation() after it) has rows.size() entries.
  /// @throws cmkf::Error if S is not positive definite or rows are invalid.
  const Innovation<Dynamic>& update_rows(const VectorX& z, const MeasurementRows& rows) {
    core_->update_rows(z, rows);
    return core_->last;
  }

  const VectorX& x() const { return core_->x; }
  const MatrixX& P() const { return core_->P; }
  const Innovation<Dynamic>& last_innovation() const { return core_->last; }
  /// True when the model's size is in sized_kalman_sizes().
  bool fixed_size() const { return core_->fixed_size(); }

 private:
  std::unique_ptr<detail::SizedKalmanCore> core_;
};

}  // namespace cmkf
