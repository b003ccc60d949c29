#include "cmkf/gls_estimator.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>

namespace cmkf {

namespace detail {
void validate(const GlsOptions& o) {
  CMKF_ENSURE(o.lags >= 0 && o.lags <= kMaxGlsLags, "gls lags must be in [0, {}], got {}",
              kMaxGlsLags, o.lags);
  CMKF_ENSURE(o.reweight_first >= 1, "gls reweight_first must be >= 1, got {}", o.reweight_first);
  CMKF_ENSURE(o.reweight_every >= 1, "gls reweight_every must be >= 1, got {}", o.reweight_every);
  CMKF_ENSURE(std::isfinite(o.ridge) && o.ridge >= 0.0 && o.ridge < 1.0,
              "gls ridge must be in [0, 1), got {}", o.ridge);
  CMKF_ENSURE(std::isfinite(o.rank_tolerance) && o.rank_tolerance > 0.0 && o.rank_tolerance < 1.0,
              "gls rank_tolerance must be in (0, 1), got {}", o.rank_tolerance);
}
}  // namespace detail

std::vector<LagMoment> lag_moment_list(int dim, int lags, bool unique_lag0) {
  std::vector<LagMoment> list;
  for (int h = 0; h <= lags; ++h)
    for (int b = 0; b < dim; ++b)
      for (int a = (h == 0 && unique_lag0 ? b : 0); a < dim; ++a) list.push_back({h, a, b});
  return list;
}

VectorX lag_moments(const MovingAverageForm& ma, int lags, const MatrixX& Q, const MatrixX& R) {
  const int n = ma.states;
  VectorX m = VectorX::Zero((lags + 1) * n * n);
  for (int h = 0; h <= std::min(lags, ma.order()); ++h)
    m.segment(h * n * n, n * n) = autocovariance(ma, Q, R, h).reshaped();
  return m;
}

LagMomentModel lag_moment_model(const MovingAverageForm& ma, const DynamicModel& model, int lags) {
  CMKF_ENSURE(lags >= 0, "lags must be >= 0, got {}", lags);
  LagMomentModel mm;
  mm.lags = lags;
  mm.constant = lag_moments(ma, lags, model.Q0(), model.R());
  mm.design.resize(mm.constant.size(), model.parameters());
  const MatrixX zeroR = MatrixX::Zero(ma.measurements, ma.measurements);
  for (int i = 0; i < model.parameters(); ++i)
    mm.design.col(i) = lag_moments(ma, lags, model.Phi()[static_cast<std::size_t>(i)], zeroR);
  return mm;
}

MatrixX lag_moment_covariance(const std::vector<MatrixX>& gamma,
                              const std::vector<LagMoment>& moments) {
  const int order = static_cast<int>(gamma.size()) - 1;
  CMKF_ENSURE(order >= 0, "at least Gamma(0) is needed");
  // g_xy(t) = E[Z_x(s) Z_y(s + t)] = Gamma(t)_yx for t >= 0, Gamma(-t)_xy for t < 0.
  auto g = [&](int x, int y, int t) {
    if (t > order || t < -order) return 0.0;
    return t >= 0 ? gamma[static_cast<std::size_t>(t)](y, x)
                  : gamma[static_cast<std::size_t>(-t)](x, y);
  };
  int lags = 0;
  for (const auto& m : moments) lags = std::max(lags, m.lag);
  const int span = order + lags;
  const auto rows = static_cast<Eigen::Index>(moments.size());
  MatrixX omega(rows, rows);
  for (Eigen::Index r = 0; r < rows; ++r) {
    const LagMoment& x = moments[static_cast<std::size_t>(r)];
    for (Eigen::Index s = 0; s <= r; ++s) {
      const LagMoment& y = moments[static_cast<std::size_t>(s)];
      // (M2) with (h, a, b) = x and (h', c, d) = y.
      const int h = x.lag, hp = y.lag, a = x.row, b = x.col, c = y.row, d = y.col;
      double sum = 0.0;
      for (int t = -span; t <= span; ++t)
        sum += g(a, c, t + hp - h) * g(b, d, t) + g(a, d, t - h) * g(b, c, t + hp);
      omega(r, s) = sum;
      omega(s, r) = sum;
    }
  }
  return omega;
}

GlsWeights gls_weights(const MovingAverageForm& ma, const LagMomentModel& mm, const MatrixX& Q,
                       const MatrixX& R, const GlsOptions& options) {
  const int n = ma.states, L = mm.lags, order = ma.order();
  std::vector<MatrixX> gamma;
  for (int h = 0; h <= order; ++h) gamma.push_back(autocovariance(ma, Q, R, h));
  // Whitening W = Lambda_r^-1/2 V_r^T on the directions Z lives in.
  const Eigen::SelfAdjointEigenSolver<MatrixX> eig(0.5 * (gamma[0] + gamma[0].transpose()));
  const VectorX& lam = eig.eigenvalues();  // ascending
  const double top = lam(n - 1);
  CMKF_ENSURE(top > 0.0 && std::isfinite(top), "Gamma(0) is zero or not finite");
  int first = 0;
  while (first < n && !(lam(first) > options.rank_tolerance * top)) ++first;
  const int r = n - first;
  const MatrixX W = lam.tail(r).cwiseSqrt().cwiseInverse().asDiagonal() *
                    eig.eigenvectors().rightCols(r).transpose();
  std::vector<MatrixX> gw;
  for (const auto& g : gamma) gw.push_back(W * g * W.transpose());
  const auto list = lag_moment_list(r, L, true);
  const auto rows = static_cast<Eigen::Index>(list.size());
  // Map from the stacked original moments to the whitened ones:
  // Ghat_w(h)_ab = sum_cd W_ac Ghat(h)_cd W_bd.
  MatrixX map = MatrixX::Zero(rows, (L + 1) * n * n);
  for (Eigen::Index i = 0; i < rows; ++i) {
    const LagMoment& mo = list[static_cast<std::size_t>(i)];
    for (int d = 0; d < n; ++d)
      for (int c = 0; c < n; ++c) map(i, mo.lag * n * n + c + n * d) = W(mo.row, c) * W(mo.col, d);
  }
  const MatrixX omega = lag_moment_covariance(gw, list);
  VectorX s = omega.diagonal().cwiseMax(0.0).cwiseSqrt();
  for (Eigen::Index i = 0; i < rows; ++i)
    if (!(s(i) > 0.0)) s(i) = 1.0;
  const VectorX inv_s = s.cwiseInverse();
  MatrixX on = inv_s.asDiagonal() * omega * inv_s.asDiagonal();
  GlsWeights w;
  w.whitened_dimension = r;
  w.whitened_design = inv_s.asDiagonal() * (map * mm.design);
  w.least_squares = LinearLeastSquares(w.whitened_design, options.least_squares).summary();
  // Omega_n^-1 D_n. Omega is PSD in exact arithmetic but can have exactly dependent rows
  // (rounding then leaves eigenvalues of either sign near zero): LDLT with the diagonal
  // loading first; where its pivots are not all positive, the spectral form with every
  // eigenvalue floored at the same loading (the loading's effect on a PSD matrix, applied to
  // the rounding that made it indefinite).
  on.diagonal().array() += options.ridge;
  MatrixX x;
  const Eigen::LDLT<MatrixX> ldlt(on);
  if (ldlt.info() == Eigen::Success && ldlt.isPositive() && (ldlt.vectorD().array() > 0.0).all()) {
    x = ldlt.solve(w.whitened_design);
    w.omega_condition = ldlt.vectorD().maxCoeff() / ldlt.vectorD().minCoeff();
  } else {
    w.omega_condition = std::numeric_limits<double>::infinity();
    const Eigen::SelfAdjointEigenSolver<MatrixX> eo(0.5 * (on + on.transpose()));
    CMKF_ENSURE(eo.info() == Eigen::Success,
                "the moment covariance Omega has no eigen-decomposition");
    const double floor = std::max(options.ridge, std::numeric_limits<double>::min());
    const VectorX inv_lam = eo.eigenvalues().cwiseMax(floor).cwiseInverse();
    x = eo.eigenvectors() *
        (inv_lam.asDiagonal() * (eo.eigenvectors().transpose() * w.whitened_design));
  }
  w.information = w.whitened_design.transpose() * x;
  w.information = 0.5 * (w.information + w.information.transpose()).eval();
  const Eigen::LDLT<MatrixX> normal(w.information);
  CMKF_ENSURE(normal.info() == Eigen::Success && normal.isPositive() &&
                  (normal.vectorD().array() > 0.0).all(),
              "the GLS normal matrix D^T Omega^-1 D is not positive definite");
  // theta = A^-1 X^T S^-1 map (m - k), A = D_n^T X: solves, no inverse.
  w.gain = normal.solve(MatrixX(x.transpose())) * inv_s.asDiagonal() * map;
  w.covariance = normal.solve(MatrixX::Identity(w.information.rows(), w.information.cols()));
  return w;
}

}  // namespace cmkf
