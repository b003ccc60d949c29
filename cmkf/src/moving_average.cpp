#include "cmkf/moving_average.hpp"

#include <Eigen/QR>

namespace cmkf {

MovingAverageForm moving_average_form(const DynamicModel& model,
                                      const ObservabilityOptions& options) {
  const MatrixX& F = model.F();
  const MatrixX& H = model.H();
  const MatrixX& B = model.B();
  MovingAverageForm ma;
  ma.observability = analyze_observability(F, H, options);
  ensure_observable(ma.observability);
  const int l = ma.observability.index;
  const int n = model.states(), m = model.measurements(), u = model.inputs();
  ma.window = l;
  ma.states = n;
  ma.measurements = m;
  ma.inputs = u;

  const MatrixX& O = ma.observability.O;
  // O has full column rank, so the least-squares solve of O X = I gives O^+ = (O^T O)^-1 O^T.
  Eigen::ColPivHouseholderQR<MatrixX> qr(O);
  ma.pseudo_inverse = qr.solve(MatrixX::Identity(O.rows(), O.rows()));

  // H F^p for p = 0..l-2, shared by the input map and the process-noise map.
  std::vector<MatrixX> HFp;
  MatrixX acc = H;
  for (int p = 0; p + 1 < l; ++p) {
    HFp.push_back(acc);
    acc = acc * F;
  }
  const int nblk = std::max(l - 1, 0);
  ma.input_map = MatrixX::Zero(l * m, nblk * u);
  MatrixX Gxi = MatrixX::Zero(l * m, nblk * n);  // same shape with B replaced by I
  for (int j = 0; j < l; ++j) {
    for (int i = 0; i < j; ++i) {
      const MatrixX& hf = HFp[static_cast<std::size_t>(j - 1 - i)];
      // No block of a model without inputs: Eigen would offset the empty map's null data.
      if (u > 0) ma.input_map.block(j * m, i * u, m, u) = hf * B;
      Gxi.block(j * m, i * n, m, n) = hf;
    }
  }

  // Z_k = xi_{k-l} + P Gxi Xi_k - F P Gxi Xi_{k-1} + P E_k - F P E_{k-1}; block i of Xi_k is
  // xi_{k-l+1+i} (lag l-1-i), of Xi_{k-1} xi_{k-l+i} (lag l-i); likewise for E.
  const MatrixX& P = ma.pseudo_inverse;
  ma.A.assign(static_cast<std::size_t>(l + 1), MatrixX::Zero(n, n));
  ma.C.assign(static_cast<std::size_t>(l + 1), MatrixX::Zero(n, m));
  ma.A[static_cast<std::size_t>(l)] += MatrixX::Identity(n, n);
  const MatrixX PG = P * Gxi;
  for (int i = 0; i < nblk; ++i) {
    const MatrixX blk = PG.middleCols(i * n, n);
    ma.A[static_cast<std::size_t>(l - 1 - i)] += blk;
    ma.A[static_cast<std::size_t>(l - i)] -= F * blk;
  }
  for (int i = 0; i < l; ++i) {
    const MatrixX blk = P.middleCols(i * m, m);
    ma.C[static_cast<std::size_t>(l - 1 - i)] += blk;
    ma.C[static_cast<std::size_t>(l - i)] -= F * blk;
  }
  return ma;
}

MatrixX autocovariance(const MovingAverageForm& ma, const MatrixX& Q, const MatrixX& R, int h) {
  CMKF_ENSURE(h >= 0, "autocovariance lag must be >= 0, got {} (use Gamma(h)^T)", h);
  CMKF_ENSURE(Q.rows() == ma.states && Q.cols() == ma.states, "Q must be {}x{}", ma.states,
              ma.states);
  CMKF_ENSURE(R.rows() == ma.measurements && R.cols() == ma.measurements, "R must be {}x{}",
              ma.measurements, ma.measurements);
  MatrixX g = MatrixX::Zero(ma.states, ma.states);
  for (int j = 0; j + h <= ma.order(); ++j) {
    const auto jj = static_cast<std::size_t>(j), jh = static_cast<std::size_t>(j + h);
    g += ma.A[jh] * Q * ma.A[jj].transpose() + ma.C[jh] * R * ma.C[jj].transpose();
  }
  return g;
}

MomentModel lag0_moment_model(const MovingAverageForm& ma, const DynamicModel& model) {
  const int n = ma.states;
  MomentModel mm;
  mm.K0 = autocovariance(ma, model.Q0(), model.R(), 0);
  const MatrixX zeroR = MatrixX::Zero(ma.measurements, ma.measurements);
  mm.design.resize(n * n, model.parameters());
  for (int i = 0; i < model.parameters(); ++i) {
    mm.D.push_back(autocovariance(ma, model.Phi()[static_cast<std::size_t>(i)], zeroR, 0));
    mm.design.col(i) = mm.D.back().reshaped();
  }
  return mm;
}

MatrixX moment_covariance(const MovingAverageForm& ma, const MatrixX& Q, const MatrixX& R) {
  const int n = ma.states, L = ma.order();
  std::vector<MatrixX> G;  // G[h] = Gamma(h), h = 0..L
  for (int h = 0; h <= L; ++h) G.push_back(autocovariance(ma, Q, R, h));
  // g(a, c, h) = E[Z_a(t) Z_c(t+h)] = Gamma(h)_{ca}; for h < 0 it is Gamma(-h)_{ac}.
  auto g = [&](int a, int c, int h) {
    return h >= 0 ? G[static_cast<std::size_t>(h)](c, a) : G[static_cast<std::size_t>(-h)](a, c);
  };
  MatrixX omega = MatrixX::Zero(n * n, n * n);
  for (int b = 0; b < n; ++b)
    for (int a = 0; a < n; ++a)
      for (int d = 0; d < n; ++d)
        for (int c = 0; c < n; ++c) {
          double s = 0.0;
          for (int h = -L; h <= L; ++h) s += g(a, c, h) * g(b, d, h) + g(a, d, h) * g(b, c, h);
          omega(a + n * b, c + n * d) = s;
        }
  return omega;
}

MatrixX asymptotic_theta_covariance(const MatrixX& design_pinv, const MatrixX& omega,
                                    double samples) {
  CMKF_ENSURE(samples > 0.0, "sample count must be positive, got {}", samples);
  CMKF_ENSURE(design_pinv.cols() == omega.rows() && omega.rows() == omega.cols(),
              "pseudo-inverse ({}x{}) and Omega ({}x{}) do not conform", design_pinv.rows(),
              design_pinv.cols(), omega.rows(), omega.cols());
  return design_pinv * omega * design_pinv.transpose() / samples;
}

}  // namespace cmkf
