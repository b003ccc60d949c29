#pragma once
/// @file als_estimator.hpp
/// Autocovariance least squares (`filter.estimator = "als"`; Odelson, Rajamani, Rawlings,
/// Automatica 42, 2006; Rajamani, Rawlings, Automatica 45, 2009), on-line over a growing
/// window.
///
/// A fixed, stable, suboptimal filter runs on the data: the steady-state Kalman gain K at
/// theta0 (filter form, x+ = x- + K y), predictor x-_{k+1} = F x+_k + B u_k. Its innovations
/// y_k = z_k - H x-_k = H e_k + eta_k, with the prediction error
///
///     e_{k+1} = Abar e_k + xi_k - F K eta_k,   Abar = F (I - K H)  (stable),              (A1)
///
/// are stationary with autocovariances, linear in (Q, R) (Odelson et al. 2006, eqs. 9-13):
///
///     C_0 = H P_e H^T + R,   C_j = H Abar^j P_e H^T - H Abar^(j-1) F K R   (j >= 1),        (A2)
///     P_e = Abar P_e Abar^T + Q + F K R K^T F^T                      (Lyapunov equation).
///
/// With R known and Q = Q0 + sum theta_i Phi_i, the stacked moments (unique entries of C_0,
/// every entry of C_1..C_L) are affine in theta: c = c0 + A theta, A's columns the (A2) of
/// Phi_i with R = 0. The sample autocovariances Chat_j = (1/(K-j)) sum y_k y_{k-j}^T (O(L m^2)
/// per step) are fitted by weighted least squares, each entry (a, b) weighted by
/// 1 / sqrt(C_0,aa C_0,bb) at theta0 (scale-free; the optimal weights of Rajamani & Rawlings
/// 2009 need fourth moments of an infinite-order process and are not used), re-solved every
/// solve_every steps (O(1) amortised):
///
///     theta_u = argmin || W (A theta - (chat - c0)) ||^2                                  (A3)
///
/// and, when Q(theta_u) is not PSD, the semidefinite-constrained solution
///
///     min 1/2 (theta - theta_u)^T A_w^T A_w (theta - theta_u)  s.t.  Q(theta) >= 0        (A4)
///
/// by a log-barrier Newton method (Rajamani & Rawlings 2009, sect. 4) on the range of
/// Q0 + sum Phi_i (so that semidefinite, not only definite, Q(theta) are reachable: the
/// seed's Q is singular for every theta), barrier weight reduced tenfold until the duality gap
/// is below 1e-10 of the objective scale. Identifiability: the rank of A is checked (refused
/// naming it). The innovations, hence (A3), are invariant under a change of state coordinates
/// but for the start (start()), which the stable filter forgets.
/// @note docs/baselines.md, "als: autocovariance least squares".
#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <limits>
#include <optional>
#include <vector>

#include "cmkf/gls_estimator.hpp"
#include "cmkf/noise_basis.hpp"
#include "cmkf/noise_estimator.hpp"

namespace cmkf {

struct AlsOptions {
  int lags = 10;          ///< L: autocovariances C_0..C_L
  int solve_every = 100;  ///< re-solve (A3)/(A4) every this many innovations
  LeastSquaresOptions least_squares;
};

/// The fixed filter and the affine moment model (A2) of its innovations.
struct AlsModel {
  MatrixX gain;                    ///< K (n x m), steady-state filter gain at theta0
  MatrixX predicted_covariance;    ///< the DARE solution P- at theta0
  MatrixX closed_loop;             ///< Abar = F (I - K H)
  double spectral_radius = 0.0;    ///< of Abar (< 1)
  std::vector<LagMoment> moments;  ///< (j, a, b), unique entries at j = 0
  VectorX constant;                ///< c0: (A2) of (Q0, R)
  MatrixX design;                  ///< A: (A2) of (Phi_i, 0)
  VectorX weight;                  ///< W's diagonal
};

/// Steady-state predicted covariance of the Kalman filter for (F, H, Q, R) by the structured
/// doubling algorithm (Chu, Fan, Lin 2005). @throws cmkf::Error if it does not converge to a
/// stabilising solution.
MatrixX steady_state_prediction_covariance(const MatrixX& F, const MatrixX& H, const MatrixX& Q,
                                           const MatrixX& R);
/// P = A P A^T + X for stable A by doubling. @throws cmkf::Error if A is not stable.
MatrixX discrete_lyapunov(const MatrixX& A, const MatrixX& X);
/// The ALS model at theta0. @throws cmkf::Error as above or if theta is not identifiable.
AlsModel als_model(const DynamicModel& model, const VectorX& theta0, int lags);

/// (A4): min 1/2 (t - tu)^T Hq (t - tu) s.t. Q0 + sum t_i Phi_i PSD, from a point where Q is
/// definite on the range of Q0 + sum Phi_i.
class PsdConstrainedQuadratic {
 public:
  PsdConstrainedQuadratic(const DynamicModel& model, MatrixX hessian);
  /// Strictly feasible (definite on the range)?
  bool strictly_feasible(const VectorX& theta) const;
  /// @pre strictly_feasible(start).
  VectorX solve(const VectorX& unconstrained, const VectorX& start) const;

 private:
  MatrixX H_;                 // p x p
  MatrixX q0_;                // restricted to the range, r x r
  std::vector<MatrixX> phi_;  // restricted
};

template <int N, int M, int U>
class AlsEstimator final : public NoiseEstimator<N, M, U> {
 public:
  CMKF_NOISE_ESTIMATOR_TYPES(N, M, U);

  /// @pre theta0 has model.parameters() entries, Q(theta0) definite on the range of
  ///      Q0 + sum Phi_i (theta0 > 0 suffices). @throws cmkf::Error.
  AlsEstimator(const Model& model, const VectorX& theta0, const AlsOptions& options = {})
      : model_(model), dyn_(to_dynamic(model)), options_(options) {
    CMKF_ENSURE(options.lags >= 0 && options.lags <= 256, "als lags must be in [0, 256], got {}",
                options.lags);
    CMKF_ENSURE(options.solve_every >= 1, "als solve_every must be >= 1, got {}",
                options.solve_every);
    CMKF_ENSURE(theta0.size() == model.parameters() && theta0.allFinite(),
                "initial theta must have {} finite entries", model.parameters());
    als_ = als_model(dyn_, theta0, options.lags);
    const MatrixX aw = als_.weight.asDiagonal() * als_.design;
    const LinearLeastSquares ls(aw, options.least_squares);
    ls_summary_ = ls.summary();
    pinv_ = ls.pseudo_inverse() * als_.weight.asDiagonal();
    offset_ = pinv_ * als_.constant;
    constraint_.emplace(dyn_, MatrixX(aw.transpose() * aw));
    CMKF_ENSURE(constraint_->strictly_feasible(theta0),
                "initial theta must make Q(theta) definite on the range of Q0 + sum Phi_i");
    theta0_ = theta0;
    K_ = als_.gain;
    const int m = model.measurements();
    lag_sums_ = detail::LagProductSums<M>(options.lags, m);
    chat_ = VectorX::Zero(static_cast<Eigen::Index>(als_.moments.size()));
    detail::start_estimate(est_, theta0);
    unconstrained_ = est_.theta_latest;
  }

  std::string_view name() const override { return "als"; }

  void start(const MeasurementVector& z0) override {
    CMKF_ENSURE(!started_, "start() called twice");
    detail::ensure_fix(z0, model_.measurements());
    // x+_0: the minimum-norm state reproducing z_0 (the fixed stable filter forgets it). It
    // is the one step that depends on the state coordinates; from z_0 = 0 it is 0 in all.
    x_ = model_.H().completeOrthogonalDecomposition().solve(z0);
    started_ = true;
  }

  void update(const InputVector& u_prev, const MeasurementVector& z) override {
    CMKF_ENSURE(started_, "update() before start()");
    detail::ensure_input(u_prev, model_.inputs());
    detail::ensure_fix(z, model_.measurements());
    Vector<N> xp = model_.F() * x_;
    xp.noalias() += model_.B() * u_prev;
    const Vector<M> y = z - model_.H() * xp;
    x_ = xp;
    x_.noalias() += K_ * y;
    const int L = options_.lags;
    lag_sums_.add(y);
    ++innovations_;
    est_.samples = innovations_;
    if (innovations_ > L && innovations_ % options_.solve_every == 0) solve();
  }

  const NoiseEstimate& estimate() const override { return est_; }

  /// Re-solves (A3)/(A4) now (also done every solve_every innovations). @pre samples > lags.
  void solve() {
    CMKF_ENSURE(innovations_ > options_.lags, "ALS needs more than {} innovations", options_.lags);
    for (std::size_t r = 0; r < als_.moments.size(); ++r) {
      const LagMoment& mo = als_.moments[r];
      chat_(static_cast<Eigen::Index>(r)) =
          lag_sums_.sum(mo.lag)(mo.row, mo.col) / static_cast<double>(innovations_ - mo.lag);
    }
    unconstrained_ = pinv_ * chat_ - offset_;
    VectorX theta = unconstrained_;
    if (!admissible_theta(dyn_, theta, Admissibility::PsdCovariance)) {
      theta = constraint_->solve(unconstrained_, theta0_);
      ++constrained_solves_;
    }
    est_.theta_latest = theta;
    detail::record_raw_theta(est_, dyn_, Admissibility::PsdCovariance);
  }

  /// (A3) at the last solve (NaN before it).
  const VectorX& unconstrained_theta() const { return unconstrained_; }
  /// Solves where (A3) was not PSD and (A4) was used.
  std::int64_t constrained_solves() const { return constrained_solves_; }
  /// The stacked sample autocovariances at the last solve.
  const VectorX& sample_moments() const { return chat_; }
  const AlsModel& als_model_data() const { return als_; }
  /// (A3) applied to a given stacked moment vector (exact-moment checks).
  VectorX theta_from_moments(const VectorX& c) const { return pinv_ * c - offset_; }
  const LeastSquaresSummary& least_squares_summary() const { return ls_summary_; }

 private:
  Model model_;
  DynamicModel dyn_;
  AlsOptions options_;
  AlsModel als_;
  LeastSquaresSummary ls_summary_;
  MatrixX pinv_;
  VectorX offset_, theta0_, chat_, unconstrained_;
  std::optional<PsdConstrainedQuadratic> constraint_;
  Gain<N, M> K_;
  Vector<N> x_;
  bool started_ = false;
  detail::LagProductSums<M> lag_sums_;
  std::int64_t innovations_ = 0, constrained_solves_ = 0;
  NoiseEstimate est_;
};

CMKF_ESTIMATOR_INSTANCES(extern, AlsEstimator);

}  // namespace cmkf
