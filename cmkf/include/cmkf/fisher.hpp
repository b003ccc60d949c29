#pragma once
/// @file fisher.hpp
/// Asymptotic Fisher information per sample for the noise parameters theta of an LtiModel, by
/// the Whittle formula, and the Cramer-Rao bound (CRB) it implies after K samples
/// (docs/math.md, "Whittle Fisher information and the Cramer-Rao bound").
///
/// Model (lti_model.hpp): x_{k+1} = F x_k + B u_k + xi_k, z_k = H x_k + eta_k,
/// Cov(xi) = Q(theta) = Q0 + sum_i theta_i Phi_i, Cov(eta) = R known, the inputs u known.
///
///     I_ij = 1/(4 pi) int_{-pi}^{pi} tr( S(w)^-1 S_i(w) S(w)^-1 S_j(w) ) dw          (W1)
///     S(w) = G(w) Q(theta) G(w)^H + R,   G(w) = H (e^{iw} I - F)^-1,                  (W2)
///     S_i(w) = dS/dtheta_i = G(w) Phi_i G(w)^H.                                        (W3)
///
/// @note Whittle (1953) for a stationary Gaussian vector process with spectral density
///       S(w)/(2 pi): the log-likelihood of K samples is, up to o(K),
///       -1/2 sum_{Fourier w_j} [log det S(w_j) + d(w_j)^H S(w_j)^-1 d(w_j)] (d the DFT), whose
///       expected negative Hessian is K/(4 pi) int tr(S^-1 S_i S^-1 S_j) dw, i.e. (W1) per sample.
///       The known inputs only shift the mean of z by a known amount that does not depend on
///       theta, so they carry no information on theta and drop out (B does not enter (W1)).
///
/// ## Eigenvalues of F on the unit circle (the seed: Fh has a double eigenvalue 1)
///
/// Then z is not stationary and S(w) has poles at the eigenvalue angles, but (W1) still gives
/// the asymptotic information per sample:
///
/// 1. A stationary transform exists. Let a_u(q^-1) = prod_{|lambda_j| = 1} (1 - lambda_j q^-1)
///    (q^-1 the delay; lambda_j the unit-circle eigenvalues with multiplicity). By
///    Cayley-Hamilton on F's unit-circle invariant subspace, a_u(q^-1) applied to that part of
///    the state is a finite moving average of xi; applied to the stable part it keeps it
///    stationary. So y_k = D(q^-1) (z_k - known input response), D = a_u(q^-1) I_m, is
///    stationary, with spectrum S_y(w) = D(w) S(w) D(w)^H, D(w) = a_u(e^{-iw}) I_m. Any other
///    filter with this property works too: for the seed, the "differenced
///    position/velocity fixes minus the integrated delta-v", D(q^-1) = I - q^-1 [1 T; 0 1] per
///    axis, gives a finite MA(1) of (xi, eta) plus the (stable) bias process.
/// 2. The integrand is invariant. Wherever D(w) is invertible (all w but the finitely many
///    unit-circle eigenvalue angles), S_y = D S D^H and dS_y/dtheta_i = D S_i D^H, so
///    S_y^-1 dS_y_i = D^-H (S^-1 S_i) D^H: a similarity, and
///    tr(S_y^-1 dS_y_i S_y^-1 dS_y_j) = tr(S^-1 S_i S^-1 S_j) pointwise. The integrals agree,
///    so (W1) with the un-transformed S is the Whittle information of the stationary y.
///    (S_y may be singular at those angles, e.g. |1 - e^{-iw}|^2 R at w = 0; log det S_y has
///    only isolated zeros of finite order there, which are integrable, and S_y^-1 dS_y_i is
///    bounded (point 4): the usual conditions for Whittle's result, e.g. Dzhaparidze 1986.)
/// 3. Nothing is lost per sample. z_1..z_K is in one-to-one correspondence with
///    (z_1..z_d, y_{d+1}..y_K), d = deg a_u, so the record's information is that of y plus the
///    conditional information of d initial vectors, which does not grow with K (it is zero for
///    a diffuse initial state: the diffuse likelihood of de Jong 1991, Ann. Statist. 19, is
///    that of y). Per sample, the limits agree.
/// 4. The integrand stays bounded near the poles. With Q0, Phi_i PSD and theta_i > 0,
///    S >= theta_i S_i, so 0 <= tr((S^-1/2 S_i S^-1/2)^2) <= m / theta_i^2, and by
///    Cauchy-Schwarz |tr(S^-1 S_i S^-1 S_j)| <= m / (theta_i theta_j), uniformly in w. It is
///    evaluated on open quadrature rules whose nodes never hit an eigenvalue angle (where
///    e^{iw} I - F is singular), in particular never w = 0.
///
/// ## Quadrature
///
/// The integrand is real and even in w (S(-w) = conj S(w)), so I = 1/(2 pi) int_0^pi. Its
/// features sit at the angles arg(lambda) of F's eigenvalues, with widths ~ |1 - |lambda||
/// (the seed's bias pole phi = exp(-T/tau): width T/tau = 2.8e-5 rad). The panels start from a
/// uniform partition of [0, pi] plus geometrically graded breakpoints arg(lambda) +- delta
/// r^k, delta = max(|1 - |lambda||, min_feature_width), for every eigenvalue; each panel is
/// integrated by 15-point Gauss-Kronrod (open: no node at a panel end), and the panel with
/// the largest |Kronrod - Gauss| estimate is bisected until the summed estimate, normalised
/// entrywise by sqrt(I_ii I_jj), is below relative_tolerance. |K15 - G7| estimates the error
/// of the 7-point Gauss value; the returned 15-point value is far more accurate, so the
/// reported error_estimate is conservative. Seed scenario: 645 evaluations, estimate 3.5e-11;
/// a refined grid (tolerance 1e-13, 64 base panels, ratio 2) changes I by 4e-16 and an
/// independent graded midpoint rule (Richardson on 2400 and 4800 cells) agrees to 2e-11.
///
/// The points above are checked in fisher_test against the exact information of finite records
/// (finite differences of the exact Gaussian likelihood): random stable systems from their
/// stationary start, and unit-circle systems (random walk, double integrator, rotation, the
/// seed's axis structure) through their stationary transforms.
#include <Eigen/Core>
#include <string>

#include "cmkf/lti_model.hpp"

namespace cmkf {

struct WhittleOptions {
  /// Target for the summed quadrature error estimate, entrywise relative to sqrt(I_ii I_jj)
  /// (a scale-free measure: theta may mix units).
  double relative_tolerance = 1e-10;
  /// Integrand evaluations allowed (15 per panel); the seed model needs ~650. The bisection
  /// also stops, unconverged, once 20 000 evaluations in a row have not halved the error
  /// estimate (a feature it cannot resolve).
  int max_evaluations = 400000;
  /// Uniform panels on [0, pi] before grading and adaptive bisection.
  int base_panels = 8;
  /// Ratio r > 1 of the geometric breakpoints graded toward each eigenvalue angle.
  double grading_ratio = 4.0;
  /// Smallest grading width (rad), used for eigenvalues on (or numerically at) the unit
  /// circle, where |1 - |lambda|| is zero.
  double min_feature_width = 1e-10;
  /// Eigenvalues with |lambda| > 1 + this are refused (explosive: no stationary transform).
  /// Generous because a defective eigenvalue 1 of multiplicity d is computed only to
  /// ~eps^(1/d) (1.5e-8 for d = 2).
  double unit_circle_tolerance = 1e-6;
  /// Eigenvalues of the normalised information J = diag(I)^-1/2 I diag(I)^-1/2 (trace p)
  /// below rank_tolerance * max count as zero. The integrand is accurate to ~1e-12 and the
  /// quadrature to relative_tolerance, so an exactly singular I shows eigenvalues ~1e-11 or
  /// less; genuinely weak but identifiable directions of the models met here sit far above.
  double rank_tolerance = 1e-8;
  /// Throw when the quadrature does not reach relative_tolerance within max_evaluations;
  /// otherwise return the result with converged = false.
  bool require_convergence = true;
};

/// Per-sample Fisher information for theta, with the diagnostics of the computation.
struct FisherInformation {
  MatrixX information;             ///< I (p x p), per sample, symmetric PSD; (W1)
  VectorX theta;                   ///< where it was evaluated
  int parameters = 0;              ///< p
  int rank = 0;                    ///< numerical rank of I (see WhittleOptions::rank_tolerance)
  bool identifiable = false;       ///< rank == p
  double condition_number = 0.0;   ///< of the normalised information J (inf if singular)
  VectorX normalised_eigenvalues;  ///< of J, ascending (sum p)
  VectorX weakest_direction;       ///< unit eigenvector of J, smallest eigenvalue
  // Quadrature diagnostics.
  bool converged = false;     ///< error_estimate <= relative_tolerance
  double error_estimate = 0;  ///< max_ij |error_ij| / sqrt(I_ii I_jj), conservative
  int evaluations = 0;        ///< integrand evaluations
  int panels = 0;             ///< Gauss-Kronrod panels in the final partition
  double smallest_panel = 0;  ///< width of the narrowest panel (rad)
  // Model diagnostics.
  Eigen::VectorXcd eigenvalues;     ///< of F
  double spectral_radius = 0.0;     ///< max |lambda|
  int unit_circle_eigenvalues = 0;  ///< |1 - |lambda|| <= unit_circle_tolerance
  std::string message;              ///< one line, for logs
};

/// The Whittle Fisher information per sample (W1) at theta. Works for stable F and for F with
/// eigenvalues on the unit circle (see the file comment); R must be positive definite (the
/// model guarantees it).
/// @pre theta.size() == model.parameters(), theta finite, Q(theta) symmetric PSD.
/// @throws cmkf::Error if F has an eigenvalue outside the unit circle (beyond
///         unit_circle_tolerance), if the options are invalid, or (require_convergence) if the
///         quadrature does not converge.
FisherInformation whittle_fisher_information(const DynamicModel& model, const VectorX& theta,
                                             const WhittleOptions& options = {});

/// Fixed-size models (e.g. seed::Model, theta = (S_vx, S_vy)) through their dynamic copy.
template <int N, int M, int U>
FisherInformation whittle_fisher_information(const LtiModel<N, M, U>& model, const VectorX& theta,
                                             const WhittleOptions& options = {}) {
  return whittle_fisher_information(to_dynamic(model), theta, options);
}

/// The integrand of (W1) at one frequency w (not divided by 4 pi): the p x p matrix
/// f_ij(w) = tr(S^-1 S_i S^-1 S_j). For tests and plots; w must not be an eigenvalue angle of
/// a unit-circle eigenvalue. @pre as whittle_fisher_information.
MatrixX whittle_integrand(const DynamicModel& model, const VectorX& theta, double w);

/// Cramer-Rao bound after K samples: Cov(theta_hat) >= (K I)^-1.
struct CramerRaoBound {
  double samples = 0.0;  ///< K
  MatrixX covariance;    ///< (K I)^-1
  VectorX std_dev;       ///< sqrt of its diagonal
  VectorX relative_std;  ///< std_dev_i / |theta_i| (inf where theta_i == 0)
};

/// @pre samples > 0. @throws cmkf::Error if the information is singular (unidentifiable
///      parameters), naming its rank and the weakest direction.
CramerRaoBound cramer_rao_bound(const FisherInformation& fisher, double samples);

}  // namespace cmkf
