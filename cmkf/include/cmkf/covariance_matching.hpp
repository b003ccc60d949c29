#pragma once
/// @file covariance_matching.hpp
/// The seed's covariance-matching estimator of the process-noise parameters theta, on-line with
/// O(1) work per step.
///
/// Per step: the pseudo-state xbar_{k-l+1} = O_l^+ (Y_k - Gu U_k), the residual
/// Z_k = xbar_{k-l+1} - F xbar_{k-l} - B u_{k-l}, the running second moment
/// C_k = (1/k) sum Z Z^T (about zero: Z has zero mean by construction), and the least-squares
/// solution of vec(C_k - K0) = [vec D_1 ... vec D_p] theta over all n^2 entries.
/// @note docs/math.md, "The lag-0 moment model and covariance-matching least squares" and
///       "Admissibility"; the seed's eqs. (29)-(35) as corrected in "Corrections to the paper".
/// The first Z is formed as soon as the window and one step are filled (z_0 .. z_l, u_0 ..
/// u_{l-1}); every later step adds one. This exact convention is the estimator called "cm"
/// (covariance matching; "seed" before, docs/cli.md, "Estimator names").
/// A missing measurement (skip) breaks the window: the pseudo-state needs l consecutive fixes
/// and Z_k two consecutive pseudo-states, so after a gap the next Z is formed once l + 1
/// consecutive fixes are in again. Every Z formed has the distribution it has without gaps, so
/// C_k still matches K0 + sum theta_i D_i (docs/math.md, "Missing and edited measurements").
#include <Eigen/Eigenvalues>
#include <limits>
#include <vector>

#include "cmkf/least_squares.hpp"
#include "cmkf/moving_average.hpp"
#include "cmkf/noise_estimator.hpp"

namespace cmkf {

/// Which raw estimates may be used by the filter.
enum class Admissibility {
  /// The seed's rule: every theta_i > 0 (with PSD Q0, Phi_i this makes Q(theta) PSD; for the
  /// seed, S_v > 0 on both axes, i.e. a positive definite Q_a block).
  PositiveParameters,
  /// Q(theta) = Q0 + sum theta_i Phi_i positive semidefinite (for bases with signed entries).
  PsdCovariance,
};

struct CovarianceMatchingOptions {
  Admissibility admissibility = Admissibility::PositiveParameters;
  LeastSquaresOptions least_squares;
  ObservabilityOptions observability;
};

template <int N, int M, int U>
class CovarianceMatchingEstimator final : public NoiseEstimator<N, M, U> {
 public:
  CMKF_NOISE_ESTIMATOR_TYPES(N, M, U);
  static constexpr int kVecSize = size_product(N, N);

  /// @pre theta0 has model.parameters() entries and is admissible under options.
  /// @throws cmkf::Error if the model is unobservable or theta is not identifiable.
  CovarianceMatchingEstimator(const Model& model, const VectorX& theta0,
                              const CovarianceMatchingOptions& options = {})
      : model_(model), options_(options) {
    CMKF_ENSURE(theta0.size() == model.parameters(),
                "initial theta has {} entries, the model has {} parameters", theta0.size(),
                model.parameters());
    CMKF_ENSURE(theta0.allFinite(), "initial theta must be finite");
    const DynamicModel dyn = to_dynamic(model);
    ma_ = moving_average_form(dyn, options.observability);
    moments_ = lag0_moment_model(ma_, dyn);
    const LinearLeastSquares ls(moments_.design, options.least_squares);
    ls_summary_ = ls.summary();
    pinv_ = ls.pseudo_inverse();
    pinv_t_ = pinv_.transpose();
    offset_ = pinv_ * moments_.K0.reshaped();
    const int l = ma_.window, m = model.measurements(), u = model.inputs(), n = model.states();
    for (int j = 0; j < l; ++j) Pz_.emplace_back(ma_.pseudo_inverse.middleCols(j * m, m));
    // W_i = sum_j P_j Gu_(j,i): the input correction of the pseudo-state, per past input.
    // (A model without inputs has an empty input map: no column block of its null data.)
    for (int i = 0; i + 1 < l; ++i)
      Wu_.emplace_back(u > 0 ? Matrix<N, U>(ma_.pseudo_inverse * ma_.input_map.middleCols(i * u, u))
                             : Matrix<N, U>(Matrix<N, U>::Zero(n, u)));
    z_.assign(static_cast<std::size_t>(l), MeasurementVector::Zero(m));
    u_.assign(static_cast<std::size_t>(l), InputVector::Zero(u));
    S_ = Covariance<N>::Zero(n, n);
    xbar_prev_ = Vector<N>::Zero(n);
    Z_last_ = Vector<N>::Zero(n);
    detail::start_estimate(est_, theta0);
    CMKF_ENSURE(admissible(theta0), "initial theta is not admissible");
  }

  std::string_view name() const override { return "cm"; }

  void start(const MeasurementVector& z0) override {
    CMKF_ENSURE(fixes_ == 0, "start() called twice");
    push_fix(z0);
    advance_window();
  }

  void update(const InputVector& u_prev, const MeasurementVector& z) override {
    CMKF_ENSURE(fixes_ > 0, "update() before start()");
    push_input(u_prev);
    push_fix(z);
    advance_window();
  }

  const NoiseEstimate& estimate() const override { return est_; }
  bool handles_missing_measurements() const override { return true; }
  /// The input is kept (the pseudo-states after the gap need it); the fix slot is taken by a
  /// placeholder that no window uses, since the run of consecutive fixes restarts at zero.
  void skip(const InputVector& u_prev) override {
    CMKF_ENSURE(fixes_ > 0, "skip() before start()");
    push_input(u_prev);
    z_[static_cast<std::size_t>(z_head_)].setZero();
    z_head_ = wrap(z_head_ + 1);
    run_ = 0;
  }

  /// The newest residual Z_k (valid once samples > 0).
  const Vector<N>& last_residual() const { return Z_last_; }
  /// C_k, the running second moment of Z (zero before the first sample).
  Covariance<N> second_moment() const {
    return est_.samples > 0 ? Covariance<N>(S_ / static_cast<double>(est_.samples)) : S_;
  }
  /// Least-squares theta for a given second moment C (the step used on-line).
  VectorX theta_from_moment(const Covariance<N>& C) const { return pinv_ * C.reshaped() - offset_; }
  const MovingAverageForm& moving_average() const { return ma_; }
  const MomentModel& moment_model() const { return moments_; }
  const Matrix<Dynamic, kVecSize>& design_pseudo_inverse() const { return pinv_; }
  const LeastSquaresSummary& least_squares_summary() const { return ls_summary_; }

  bool admissible(const VectorX& theta) const {
    if (!theta.allFinite()) return false;
    if (options_.admissibility == Admissibility::PositiveParameters)
      return (theta.array() > 0).all();
    const MatrixX q = model_.Q(theta);
    const double scale = q.cwiseAbs().maxCoeff();
    const Eigen::SelfAdjointEigenSolver<MatrixX> eig(q, Eigen::EigenvaluesOnly);
    return eig.eigenvalues().minCoeff() >= -detail::kPsdTolerance * scale;
  }

 private:
  // Forms the newest pseudo-state once l consecutive fixes are in, and Z_k once two consecutive
  // pseudo-states exist (for l = 1 the first pseudo-state comes from z_0 alone).
  void advance_window() {
    const int l = ma_.window;
    if (run_ < l) return;
    // xbar_{k-l+1} = sum_j P_j z_{k-l+1+j} - sum_i W_i u_{k-l+1+i}.
    // Members, not locals: no allocation per step for dynamic sizes. The products are small:
    // coefficient-based (lazyProduct, what Eigen picks for small fixed sizes anyway) rather
    // than a matrix-vector kernel call per product for dynamic sizes.
    xbar_.setZero(model_.states());
    for (int j = 0; j < l; ++j)
      xbar_.noalias() += Pz_[static_cast<std::size_t>(j)].lazyProduct(fix(j));
    for (int i = 0; i + 1 < l; ++i)
      xbar_.noalias() -= Wu_[static_cast<std::size_t>(i)].lazyProduct(input(i + 1));
    if (run_ > l) {
      // Z_k = xbar_{k-l+1} - F xbar_{k-l} - B u_{k-l}; input(0) is u_{k-l}.
      Z_last_ = xbar_;
      Z_last_.noalias() -= model_.F().lazyProduct(xbar_prev_);
      Z_last_.noalias() -= model_.B().lazyProduct(input(0));
      S_.noalias() += Z_last_ * Z_last_.transpose();
      ++est_.samples;
      solve();
    }
    xbar_prev_ = xbar_;
  }

  void solve() {
    // theta = G vec(S / k) - G vec(K0): O(p n^2), independent of k. One dot product per
    // parameter (rows of G as columns of G^T) over contiguous memory: a vectorised reduction
    // with several partial sums, where the matrix-vector form is one serial chain of n^2
    // additions.
    const double inv_k = 1.0 / static_cast<double>(est_.samples);
    const Eigen::Map<const VectorX> vec_s(S_.data(), S_.size());
    for (Eigen::Index i = 0; i < est_.theta_latest.size(); ++i)
      est_.theta_latest(i) = pinv_t_.col(i).dot(vec_s);
    est_.theta_latest *= inv_k;
    est_.theta_latest -= offset_;
    est_.admissible = admissible(est_.theta_latest);
    if (est_.admissible) {
      est_.theta = est_.theta_latest;
    } else {
      ++est_.inadmissible_steps;
    }
  }
  // Ring buffers of length l: fix(j) is z_{k-l+1+j} for the newest k (j = 0 oldest); input(i)
  // is u_{k-l+i}. The heads are the counts modulo l, kept by wrapping (no division per step).
  void push_fix(const MeasurementVector& z) {
    detail::ensure_fix(z, model_.measurements());
    z_[static_cast<std::size_t>(z_head_)] = z;
    z_head_ = wrap(z_head_ + 1);
    ++fixes_;
    ++run_;
  }
  void push_input(const InputVector& u) {
    detail::ensure_input(u, model_.inputs());
    u_[static_cast<std::size_t>(u_head_)] = u;
    u_head_ = wrap(u_head_ + 1);
    ++inputs_;
  }
  // Valid once l fixes (inputs) are in: the oldest of the last l sits at the head.
  const MeasurementVector& fix(int j) const {
    return z_[static_cast<std::size_t>(wrap(z_head_ + j))];
  }
  const InputVector& input(int i) const { return u_[static_cast<std::size_t>(wrap(u_head_ + i))]; }
  int wrap(int slot) const { return slot >= ma_.window ? slot - ma_.window : slot; }

  Model model_;
  CovarianceMatchingOptions options_;
  MovingAverageForm ma_;
  MomentModel moments_;
  LeastSquaresSummary ls_summary_;
  Matrix<Dynamic, kVecSize> pinv_;
  Matrix<kVecSize, Dynamic> pinv_t_;  ///< pinv_^T: its columns are the rows used per step
  VectorX offset_;
  std::vector<Matrix<N, M>> Pz_;
  std::vector<Matrix<N, U>> Wu_;
  std::vector<MeasurementVector> z_;
  std::vector<InputVector> u_;
  std::int64_t fixes_ = 0;
  std::int64_t inputs_ = 0;
  std::int64_t run_ = 0;         ///< consecutive fixes since the last skip (fixes_ without one)
  int z_head_ = 0, u_head_ = 0;  ///< epochs and inputs_ modulo l
  Covariance<N> S_;
  Vector<N> xbar_, xbar_prev_;
  Vector<N> Z_last_;
  NoiseEstimate est_;
};

CMKF_ESTIMATOR_INSTANCES(extern, CovarianceMatchingEstimator);

}  // namespace cmkf
