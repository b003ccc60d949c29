#pragma once
/// @file gls_estimator.hpp
/// Multi-lag covariance matching with generalised-least-squares weights
/// (`filter.estimator = "gls"`).
///
/// Z_k (pseudo_state_residual.hpp) is a Gaussian MA(l) sequence, so every autocovariance
/// Gamma(h) = E[Z_{k+h} Z_k^T] is affine in theta (zero for h > l):
///
///     vec Gamma(h) = vec K_h + sum_i theta_i vec D_{h,i},                              (M1)
///     K_h = sum_j A_{j+h} Q0 A_j^T + C_{j+h} R C_j^T,  D_{h,i} = sum_j A_{j+h} Phi_i A_j^T.
///
/// The moment vector m stacks vec Ghat(h), Ghat(h) = (1/(K-h)) sum_k Z_k Z_{k-h}^T, for
/// h = 0..L. Z lives in a subspace when Gamma(0) is singular (it is for the seed: the velocity
/// components of Z vanish identically), so the weights are formed in whitened coordinates
/// Z_w = W Z, W = Lambda_r^-1/2 V_r^T from the eigenvectors of Gamma(0) with eigenvalues
/// above rank_tolerance * the largest: Ghat_w(h) = W Ghat(h) W^T, the unique (lower-triangle)
/// entries of Ghat_w(0) and every entry of Ghat_w(h), h >= 1. Their asymptotic covariance
/// lim K Cov = Omega follows from Isserlis' theorem: for the moments r = (h, a, b) and
/// s = (h', c, d), with g_xy(t) = E[Z_x(s) Z_y(s + t)],
///
///     Omega_rs = sum_t g_ac(t + h' - h) g_bd(t) + g_ad(t - h) g_bc(t + h'),           (M2)
///
/// where only |t| <= l + L contributes (MA(l): g vanishes beyond lag l). For h = h' = 0 this
/// is moment_covariance() of moving_average.hpp. The GLS estimate is
///
///     theta = (D_w^T Omega^-1 D_w)^-1 D_w^T Omega^-1 (m_w - k_w),                       (M3)
///     Cov(theta) ~ (D_w^T Omega^-1 D_w)^-1 / K,
///
/// with W and Omega evaluated at the estimate in force (at theta0 until the first
/// re-evaluation). Re-evaluations happen after reweight_first samples and then at doubling
/// sample counts, at most reweight_every apart, so the O(rows^3) weight work is O(1) amortised
/// per step; between them a step costs the L+1 outer products and one p x (L+1) n^2 product
/// (the whitening is folded into the gain).
/// Numerics: Omega is normalised to unit diagonal and factorised by LDLT with a relative
/// diagonal loading `ridge` (lag moments of an MA process can still be exactly dependent);
/// where rounding leaves it indefinite even so, its eigenvalues are floored at `ridge`
/// instead. (M3) is solved by LDLT, never an explicit inverse.
/// GLS is invariant under any invertible linear map of the moment vector, and the whitening is
/// covariant, hence the estimate is invariant (up to rounding and the ridge) under a change of
/// state coordinates, unlike the seed's unweighted lag-0 fit.
/// @note docs/baselines.md, "gls: multi-lag covariance matching with GLS weights".
#include <Eigen/Cholesky>
#include <algorithm>
#include <limits>
#include <vector>

#include "cmkf/noise_basis.hpp"
#include "cmkf/pseudo_state_residual.hpp"

namespace cmkf {

/// The most lags GlsOptions accepts.
inline constexpr int kMaxGlsLags = 64;

struct GlsOptions {
  int lags = 2;               ///< L: moments Ghat(0..L)
  int reweight_first = 64;    ///< first re-evaluation of the weights at the estimate (samples)
  int reweight_every = 4096;  ///< largest spacing of later re-evaluations (samples)
  double ridge = 1e-10;       ///< diagonal loading of the unit-diagonal Omega
  /// Directions of Gamma(0) with eigenvalue <= rank_tolerance * the largest are not part of Z
  /// (structurally zero; their computed values are rounding). The seed's weakest genuine
  /// direction (the bias) sits at 7e-8 of the largest, rounding at ~1e-16.
  double rank_tolerance = 1e-12;
  Admissibility admissibility = Admissibility::PositiveParameters;
  LeastSquaresOptions least_squares;  ///< rank check of the whitened design
  ObservabilityOptions observability;
};

/// One stacked moment: lag h, entry (a, b) of Ghat(h).
struct LagMoment {
  int lag = 0, row = 0, col = 0;
};
/// The moments of a d-dimensional sequence for lags 0..L, lag h, column-major within a lag;
/// lag 0 either all d^2 entries or the unique ones (a >= b).
std::vector<LagMoment> lag_moment_list(int dim, int lags, bool unique_lag0);

/// The stacked affine moment model (M1) in the original coordinates, all n^2 entries per lag:
/// [vec Gamma(0); ...; vec Gamma(L)] = constant + design * theta.
struct LagMomentModel {
  int lags = 0;
  VectorX constant;  ///< (L+1) n^2
  MatrixX design;    ///< (L+1) n^2 x p
};
/// @throws cmkf::Error if lags < 0.
LagMomentModel lag_moment_model(const MovingAverageForm& ma, const DynamicModel& model, int lags);
/// [vec Gamma(0); ...; vec Gamma(L)] for given Q, R (zero blocks beyond the MA order).
VectorX lag_moments(const MovingAverageForm& ma, int lags, const MatrixX& Q, const MatrixX& R);
/// Omega (M2) of the listed moments of a sequence with autocovariances gamma[h], h = 0..order.
MatrixX lag_moment_covariance(const std::vector<MatrixX>& gamma,
                              const std::vector<LagMoment>& moments);

/// The GLS solution operator of (M3) at one (Q, R): theta = gain (m - constant) with m the
/// stacked [vec Ghat(0); ...; vec Ghat(L)] in the original coordinates.
struct GlsWeights {
  MatrixX gain;              ///< p x (L+1) n^2 (whitening folded in)
  MatrixX information;       ///< D_w^T Omega^-1 D_w, per sample, p x p
  MatrixX covariance;        ///< information^-1 (per sample), by an LDLT solve
  MatrixX whitened_design;   ///< D_w scaled to unit moment variance (rank checks)
  int whitened_dimension = 0;  ///< r, the dimension Z lives in
  /// Largest over smallest LDLT pivot of the loaded unit-diagonal Omega, an estimate of its
  /// condition number (infinite where rounding left it indefinite): where it is large the
  /// loading, not the data, decides the weights of the dependent moments (a diagnostic).
  double omega_condition = 0.0;
  LeastSquaresSummary least_squares;  ///< rank of the whitened design
};
/// @throws cmkf::Error if Gamma(0) is zero, if the whitened design is rank-deficient (theta
///         not identifiable from lags 0..L; the message names the rank) or the weighted normal
///         matrix is not positive definite.
GlsWeights gls_weights(const MovingAverageForm& ma, const LagMomentModel& mm, const MatrixX& Q,
                       const MatrixX& R, const GlsOptions& options);

namespace detail {
void validate(const GlsOptions& o);

/// Running lag products S_h = sum_k v_k v_{k-h}^T, h = 0..L, of a vector sequence (each from
/// the (h + 1)-th vector on), with a ring of the last L vectors: the sums behind the sample
/// moments Ghat(h) of gls (of the Z_k) and Chat_j of als (of the innovations y_k,
/// als_estimator.hpp).
template <int K>
class LagProductSums {
 public:
  LagProductSums() = default;
  /// L = lags >= 0 lags of vectors of `size` entries.
  LagProductSums(int lags, int size)
      : lags_(lags),
        sums_(static_cast<std::size_t>(lags + 1), Covariance<K>::Zero(size, size)),
        history_(static_cast<std::size_t>(std::max(lags, 1)), Vector<K>::Zero(size)) {}

  void add(const Vector<K>& v) {
    const std::int64_t k = count_;  // vectors before this one
    sums_[0].noalias() += v * v.transpose();
    for (int h = 1; h <= lags_ && h <= k; ++h)
      sums_[static_cast<std::size_t>(h)].noalias() +=
          v * history_[static_cast<std::size_t>((k - h) % lags_)].transpose();
    if (lags_ > 0) history_[static_cast<std::size_t>(k % lags_)] = v;
    ++count_;
  }
  /// S_h, the sum of count() - h products. @pre 0 <= h <= L.
  const Covariance<K>& sum(int h) const { return sums_[static_cast<std::size_t>(h)]; }
  std::int64_t count() const { return count_; }

 private:
  int lags_ = 0;
  std::vector<Covariance<K>> sums_;
  std::vector<Vector<K>> history_;
  std::int64_t count_ = 0;
};

}  // namespace detail

template <int N, int M, int U>
class GlsEstimator final : public NoiseEstimator<N, M, U> {
 public:
  CMKF_NOISE_ESTIMATOR_TYPES(N, M, U);

  /// @pre theta0 has model.parameters() entries and is admissible.
  /// @throws cmkf::Error if the model is unobservable, the stacked design is rank-deficient
  ///         (theta not identifiable from lags 0..L) or the options are invalid.
  GlsEstimator(const Model& model, const VectorX& theta0, const GlsOptions& options = {})
      : dyn_(to_dynamic(model)),
        options_(options),
        ma_(moving_average_form(dyn_, options.observability)),
        residual_(model, ma_) {
    detail::validate(options);
    CMKF_ENSURE(theta0.size() == model.parameters(),
                "initial theta has {} entries, the model has {} parameters", theta0.size(),
                model.parameters());
    CMKF_ENSURE(admissible_theta(dyn_, theta0, options.admissibility),
                "initial theta is not admissible");
    mm_ = lag_moment_model(ma_, dyn_, options.lags);
    reweight(theta0);  // refuses an unidentifiable theta naming the rank
    const int n = model.states();
    lag_sums_ = detail::LagProductSums<N>(options.lags, n);
    mvec_ = VectorX::Zero((options.lags + 1) * n * n);
    detail::start_estimate(est_, theta0);
    next_reweight_ = options.reweight_first;
  }

  std::string_view name() const override { return "gls"; }

  void start(const MeasurementVector& z0) override {
    if (residual_.start(z0)) add(residual_.residual());
  }
  void update(const InputVector& u_prev, const MeasurementVector& z) override {
    if (residual_.update(u_prev, z)) add(residual_.residual());
  }
  const NoiseEstimate& estimate() const override { return est_; }

  /// (M3) applied to a given stacked moment vector with the weights in force.
  VectorX theta_from_moments(const VectorX& m) const { return weights_.gain * (m - mm_.constant); }
  /// The current stacked sample moments [vec Ghat(0); ...] (zero before samples > L).
  const VectorX& sample_moments() const { return mvec_; }
  const LagMomentModel& moment_model() const { return mm_; }
  const MovingAverageForm& moving_average() const { return ma_; }
  const GlsWeights& weights() const { return weights_; }
  const LeastSquaresSummary& least_squares_summary() const { return weights_.least_squares; }
  /// Number of evaluations of Omega so far (the first at theta0).
  int reweights() const { return reweights_; }

 private:
  void add(const Vector<N>& Z) {
    const int L = options_.lags;
    lag_sums_.add(Z);
    ++est_.samples;
    if (est_.samples <= L) return;  // every lag needs one product first
    const auto nn = static_cast<Eigen::Index>(lag_sums_.sum(0).size());
    for (int h = 0; h <= L; ++h)
      mvec_.segment(h * nn, nn) =
          lag_sums_.sum(h).reshaped() / static_cast<double>(est_.samples - h);
    if (est_.samples >= next_reweight_) {
      reweight(est_.theta);
      next_reweight_ = std::min(2 * est_.samples, est_.samples + options_.reweight_every);
    }
    est_.theta_latest.noalias() = weights_.gain * mvec_;
    est_.theta_latest -= offset_;
    detail::record_raw_theta(est_, dyn_, options_.admissibility);
    const double K = static_cast<double>(est_.samples);
    for (int i = 0; i < est_.theta.size(); ++i)
      est_.theta_sd(i) = std::sqrt(weights_.covariance(i, i) / K) / std::abs(est_.theta(i));
  }
  void reweight(const VectorX& theta) {
    weights_ = gls_weights(ma_, mm_, dyn_.Q(theta), dyn_.R(), options_);
    offset_ = weights_.gain * mm_.constant;
    est_.theta_sd = VectorX::Constant(theta.size(), std::numeric_limits<double>::infinity());
    ++reweights_;
  }

  DynamicModel dyn_;
  GlsOptions options_;
  MovingAverageForm ma_;
  PseudoStateResidual<N, M, U> residual_;
  LagMomentModel mm_;
  GlsWeights weights_;
  VectorX offset_, mvec_;
  detail::LagProductSums<N> lag_sums_;
  std::int64_t next_reweight_ = 0;
  int reweights_ = 0;
  NoiseEstimate est_;
};

CMKF_ESTIMATOR_INSTANCES(extern, GlsEstimator);

}  // namespace cmkf
