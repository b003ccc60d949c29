#include "cmkf/lti_model.hpp"

#include <Eigen/Eigenvalues>

namespace cmkf::detail {

void ensure_symmetric_psd(const MatrixX& m, const std::string& name, bool definite) {
  CMKF_ENSURE(m.rows() == m.cols(), "{} must be square, got {}x{}", name, m.rows(), m.cols());
  CMKF_ENSURE(all_finite(m), "{} has a non-finite entry", name);
  const double scale = m.cwiseAbs().maxCoeff();
  if (scale == 0.0) {
    CMKF_ENSURE(!definite, "{} must be positive definite, but it is zero", name);
    return;
  }
  const double asym = (m - m.transpose()).cwiseAbs().maxCoeff();
  CMKF_ENSURE(asym <= kPsdTolerance * scale, "{} is not symmetric (max |A - A^T| = {:.3g})", name,
              asym);
  const Eigen::SelfAdjointEigenSolver<MatrixX> eig(0.5 * (m + m.transpose()),
                                                   Eigen::EigenvaluesOnly);
  const double lmin = eig.eigenvalues().minCoeff();
  if (definite) {
    CMKF_ENSURE(lmin > kPsdTolerance * scale,
                "{} must be positive definite, smallest eigenvalue is {:.6g}", name, lmin);
  } else {
    CMKF_ENSURE(lmin >= -kPsdTolerance * scale,
                "{} must be positive semidefinite, smallest eigenvalue is {:.6g}", name, lmin);
  }
}

}  // namespace cmkf::detail

namespace cmkf {

std::vector<MatrixX> symmetric_psd_basis(int n) {
  CMKF_ENSURE(n >= 1, "a symmetric basis needs n >= 1, got {}", n);
  const MatrixX I = MatrixX::Identity(n, n);
  std::vector<MatrixX> phi;
  for (int i = 0; i < n; ++i) phi.push_back(I.col(i) * I.col(i).transpose());
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      const VectorX g = I.col(i) + I.col(j);
      phi.push_back(g * g.transpose());
    }
  return phi;
}

}  // namespace cmkf
