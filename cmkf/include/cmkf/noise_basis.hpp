#pragma once
/// @file noise_basis.hpp
/// What the baseline estimators (gls, als, sage_husa, vb) share about the affine noise model
/// Q(theta) = Q0 + sum_i theta_i Phi_i: the admissibility of a raw theta, and the least-squares
/// projection of a full covariance estimate on the Phi basis (Sage-Husa and VB estimate a whole
/// matrix; theta is its best fit in the model's parameterisation).
#include <vector>

#include "cmkf/covariance_matching.hpp"
#include "cmkf/lti_model.hpp"

namespace cmkf {

/// Whether a symmetric matrix is positive semidefinite to the relative tolerance
/// detail::kPsdTolerance of its largest absolute entry (a zero matrix is).
bool is_psd(const MatrixX& q);

/// Admissibility of a raw theta under the rule (see Admissibility): finite, and theta > 0 or
/// Q(theta) PSD. Since the model validates Q0 and every Phi_i as PSD, theta >= 0 already makes
/// Q(theta) PSD; the eigenvalue check is only made when some theta_i < 0.
bool admissible_theta(const DynamicModel& model, const VectorX& theta, Admissibility rule);

/// theta = argmin || vec(Q - Q0) - [vec Phi_1 ... vec Phi_p] theta || (all n^2 entries,
/// unweighted). Exact for Q = Q(theta); otherwise the orthogonal projection in the Frobenius
/// norm, which is not invariant under a change of state coordinates (only its exact case is).
namespace detail {
/// The preconditions of an estimator that runs its own filter from x_0 = G z_0 with covariance
/// P0 (Sage-Husa, VB): theta0 has the model's parameter count and is admissible under `rule`,
/// G is n x m and finite, P0 n x n symmetric PSD. @throws cmkf::Error naming the first failure.
void ensure_own_filter_start(const DynamicModel& model, const VectorX& theta0, const MatrixX& G,
                             const MatrixX& P0, Admissibility rule);
/// Takes the raw est.theta_latest (already stored) into est: admissible under `rule`, it becomes
/// the estimate in force; otherwise the one in force is kept and the refusal counted
/// (NoiseEstimate; docs/baselines.md).
void record_raw_theta(NoiseEstimate& est, const DynamicModel& model, Admissibility rule);
}  // namespace detail

class NoiseBasisProjection {
 public:
  /// @throws cmkf::Error if the Phi_i are linearly dependent (theta not identifiable from Q).
  explicit NoiseBasisProjection(const DynamicModel& model, const LeastSquaresOptions& options = {});
  template <typename Derived>
  VectorX theta(const Eigen::MatrixBase<Derived>& q) const {
    return pinv_ * (MatrixX(q) - q0_).reshaped();
  }
  const MatrixX& pseudo_inverse() const { return pinv_; }

 private:
  MatrixX q0_;
  MatrixX pinv_;  // p x n^2
};

}  // namespace cmkf
