#include "cmkf/noise_basis.hpp"

#include <Eigen/Eigenvalues>

namespace cmkf {

bool is_psd(const MatrixX& q) {
  if (!q.allFinite()) return false;
  const double scale = q.cwiseAbs().maxCoeff();
  if (scale == 0.0) return true;
  const Eigen::SelfAdjointEigenSolver<MatrixX> eig(0.5 * (q + q.transpose()),
                                                   Eigen::EigenvaluesOnly);
  return eig.eigenvalues().minCoeff() >= -detail::kPsdTolerance * scale;
}

bool admissible_theta(const DynamicModel& model, const VectorX& theta, Admissibility rule) {
  if (theta.size() != model.parameters() || !theta.allFinite()) return false;
  if (rule == Admissibility::PositiveParameters) return (theta.array() > 0).all();
  if ((theta.array() >= 0).all()) return true;  // Q0, Phi_i PSD (validated by the model)
  return is_psd(model.Q(theta));
}

NoiseBasisProjection::NoiseBasisProjection(const DynamicModel& model,
                                           const LeastSquaresOptions& options)
    : q0_(model.Q0()) {
  const int n = model.states(), p = model.parameters();
  MatrixX basis(n * n, p);
  for (int i = 0; i < p; ++i) basis.col(i) = model.Phi()[static_cast<std::size_t>(i)].reshaped();
  const LinearLeastSquares ls(basis, options);
  pinv_ = ls.pseudo_inverse();
}

namespace detail {

void ensure_own_filter_start(const DynamicModel& model, const VectorX& theta0, const MatrixX& G,
                             const MatrixX& P0, Admissibility rule) {
  const int n = model.states(), m = model.measurements();
  CMKF_ENSURE(theta0.size() == model.parameters(),
              "initial theta has {} entries, the model has {} parameters", theta0.size(),
              model.parameters());
  CMKF_ENSURE(admissible_theta(model, theta0, rule), "initial theta is not admissible");
  CMKF_ENSURE(G.rows() == n && G.cols() == m && G.allFinite(), "G must be {}x{} and finite", n, m);
  CMKF_ENSURE(P0.rows() == n && P0.cols() == n, "P0 must be {}x{}", n, n);
  ensure_symmetric_psd(P0, "P0", false);
}

void record_raw_theta(NoiseEstimate& est, const DynamicModel& model, Admissibility rule) {
  est.admissible = admissible_theta(model, est.theta_latest, rule);
  if (est.admissible) {
    est.theta = est.theta_latest;
  } else {
    ++est.inadmissible_steps;
  }
}

}  // namespace detail

}  // namespace cmkf
