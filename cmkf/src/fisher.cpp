#include "cmkf/fisher.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/QR>
#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <queue>
#include <vector>

#include <fmt/ranges.h>

#include "cmkf/det_math.hpp"

namespace cmkf {

namespace {

using Complex = std::complex<double>;
using ComplexMatrix = Eigen::MatrixXcd;

constexpr double kPi = std::numbers::pi;

/// Diagonal entries of the dimensionless information c_i^2 I_ii (c_i the parameter's scale,
/// see the rank computation below) at or below this times m count as exactly zero (the
/// parameter is invisible in the spectrum). m / 2 is the largest possible value (file comment,
/// point 4), so this is ~100 eps relative to it.
constexpr double kVanishingInformation = 1e-14;

/// The integrand of (W1) with everything that does not depend on w computed once.
///
/// Numerics at one w (cost O(n^3 + p n^2 m)):
///   - e^{iw} - 1 = -2 sin^2(w/2) + i sin w, so e^{iw} I - F = (e^{iw} - 1) I + (I - F) keeps
///     its small entries near an eigenvalue 1 (cos w - 1 would round to 0 for w < 1e-8).
///   - G = H (e^{iw} I - F)^-1 from a partial-pivoting LU solve of (e^{iw} I - F)^T G^T = H^T.
///     LU is backward stable: the computed G is exact for F perturbed by O(eps |F|), which
///     moves an eigenvalue on the circle by at most ~eps^(1/d) (d its multiplicity) and so
///     changes the integrand only on |w| < ~1e-8; by the bound of point 4 that region's share
///     of I is below m 1e-8 / (2 pi theta_i^2 I_ii) (8e-8 for the seed, whose integrand there
///     is in fact 2e-8 of its peak). Checked for the seed against a direct 80-bit long double
///     evaluation: relative difference <= 6e-15 for 1e-8 <= w <= pi.
///   - Square-root form: S = A A^H, A = [G Lq, Lr] (Q = Lq Lq^T, R = Lr Lr^T). A Householder QR
///     A^H = U T gives S = T^H T without forming S, so the error grows with cond(A) =
///     cond(S)^(1/2), not cond(S) (S is ill-conditioned near an eigenvalue 1: its entries span
///     1/w^4 (position) to R).
///   - K = T^-H G by a triangular solve, then T^-H S_i T^-1 = W_i = K Phi_i K^H and
///     f_ij = tr(S^-1 S_i S^-1 S_j) = tr(W_i W_j) = Re sum_ab W_i(a,b) conj(W_j(a,b)), which is
///     symmetric in (i, j) by construction.
class Integrand {
 public:
  Integrand(const DynamicModel& model, const VectorX& theta)
      : n_(model.states()),
        m_(model.measurements()),
        p_(model.parameters()),
        I_minus_F_(MatrixX::Identity(n_, n_) - model.F()),
        Ht_(model.H().transpose().cast<Complex>()) {
    CMKF_ENSURE(theta.size() == p_, "theta has {} entries, the model {} parameters", theta.size(),
                p_);
    CMKF_ENSURE(theta.allFinite(), "theta has a non-finite entry");
    const MatrixX Q = model.Q(theta);
    detail::ensure_symmetric_psd(Q, "Q(theta)", false);
    // Q = Lq Lq^T from the eigendecomposition (Q may be singular: the seed's Q_a has rank 1);
    // directions below kPsdTolerance of the largest eigenvalue are dropped.
    const Eigen::SelfAdjointEigenSolver<MatrixX> eq(0.5 * (Q + Q.transpose()));
    const double qmax = std::max(eq.eigenvalues().maxCoeff(), 0.0);
    std::vector<int> keep;
    for (int i = 0; i < n_; ++i)
      if (eq.eigenvalues()(i) > detail::kPsdTolerance * qmax) keep.push_back(i);
    MatrixX Lq(n_, static_cast<Eigen::Index>(keep.size()));
    for (std::size_t c = 0; c < keep.size(); ++c)
      Lq.col(static_cast<Eigen::Index>(c)) =
          eq.eigenvectors().col(keep[c]) * std::sqrt(eq.eigenvalues()(keep[c]));
    Lq_ = Lq.cast<Complex>();
    const Eigen::LLT<MatrixX> lr(model.R());
    CMKF_ENSURE(lr.info() == Eigen::Success, "R is not positive definite");
    LrH_ = MatrixX(lr.matrixL()).transpose().cast<Complex>();
    for (const MatrixX& phi : model.Phi()) Phi_.push_back(phi.cast<Complex>());
  }

  int parameters() const { return p_; }

  /// f(w) (p x p), the integrand of (W1) without the 1/(4 pi).
  MatrixX operator()(double w) const {
    double s_half = 0.0, c_half = 0.0, s = 0.0, c = 0.0;
    det::sincos(0.5 * w, s_half, c_half);
    det::sincos(w, s, c);
    const Complex z_minus_1(-2.0 * s_half * s_half, s);
    ComplexMatrix E = I_minus_F_.cast<Complex>();
    E.diagonal().array() += z_minus_1;
    // G^T = (e^{iw} I - F)^-T H^T.
    const Eigen::PartialPivLU<ComplexMatrix> lu(E.transpose());
    const ComplexMatrix G = lu.solve(Ht_).transpose();
    const Eigen::Index r = Lq_.cols();
    ComplexMatrix AH(r + m_, m_);
    AH.topRows(r) = (G * Lq_).adjoint();
    AH.bottomRows(m_) = LrH_;
    const Eigen::HouseholderQR<ComplexMatrix> qr(AH);
    const ComplexMatrix T = qr.matrixQR().topRows(m_).triangularView<Eigen::Upper>();
    const ComplexMatrix K = T.adjoint().triangularView<Eigen::Lower>().solve(G);
    std::vector<ComplexMatrix> W;
    W.reserve(Phi_.size());
    for (const ComplexMatrix& phi : Phi_) W.push_back(K * phi * K.adjoint());
    MatrixX f(p_, p_);
    for (int i = 0; i < p_; ++i)
      for (int j = 0; j <= i; ++j) {
        const auto ii = static_cast<std::size_t>(i), jj = static_cast<std::size_t>(j);
        f(i, j) = (W[ii].array() * W[jj].array().conjugate()).sum().real();
        f(j, i) = f(i, j);
      }
    return f;
  }

 private:
  int n_, m_, p_;
  MatrixX I_minus_F_;
  ComplexMatrix Ht_;   // H^T
  ComplexMatrix Lq_;   // n x rank(Q)
  ComplexMatrix LrH_;  // Lr^H (m x m)
  std::vector<ComplexMatrix> Phi_;
};

/// 15-point Gauss-Kronrod rule on [-1, 1] (QUADPACK qk15): Kronrod nodes +-x[k], k = 0..7
/// (x[7] = 0); the 7-point Gauss rule uses the odd k.
constexpr std::array<double, 8> kNodes{
    0.991455371120812639206854697526329, 0.949107912342758524526189684047851,
    0.864864423359769072789712788640926, 0.741531185599394439863864773280788,
    0.586087235467691130294144845693013, 0.405845151377397166906606412076961,
    0.207784955007898467600689403773245, 0.000000000000000000000000000000000};
constexpr std::array<double, 8> kKronrodWeights{
    0.022935322010529224963732008058970, 0.063092092629978553290700663189204,
    0.104790010322250183839876322541518, 0.140653259715525918745189590510238,
    0.169004726639267902826583426598550, 0.190350578064785409913256402421014,
    0.204432940075298892414161999234649, 0.209482141084727828012999174891714};
constexpr std::array<double, 4> kGaussWeights{
    // for kNodes[1], [3], [5], [7]
    0.129484966168869693270611432679082, 0.279705391489276667901467771423780,
    0.381830050505118944950369775488975, 0.417959183673469387755102040816327};

struct Panel {
  double a = 0.0, b = 0.0;
  MatrixX value;     ///< Kronrod estimate of int_a^b f
  MatrixX error;     ///< |Kronrod - Gauss|, entrywise
  double key = 0.0;  ///< scalar error used for ordering
};

Panel integrate_panel(const Integrand& f, double a, double b) {
  const double half = 0.5 * (b - a), mid = 0.5 * (a + b);
  const int p = f.parameters();
  MatrixX kronrod = MatrixX::Zero(p, p), gauss = MatrixX::Zero(p, p);
  for (int k = 0; k < 8; ++k) {
    const auto kk = static_cast<std::size_t>(k);
    MatrixX sum = f(mid - half * kNodes[kk]);
    if (k < 7) sum += f(mid + half * kNodes[kk]);
    kronrod += kKronrodWeights[kk] * sum;
    if (k % 2 == 1) gauss += kGaussWeights[kk / 2] * sum;
  }
  Panel panel;
  panel.a = a;
  panel.b = b;
  panel.value = half * kronrod;
  panel.error = (half * (kronrod - gauss)).cwiseAbs();
  return panel;
}

constexpr int kEvaluationsPerPanel = 15;
/// Evaluations after which the bisection gives up if they have not halved the error estimate.
/// An integrable feature (a peak, a |w - alpha|^-1/2 cusp) halves it within a few bisections of
/// the worst panel (30 evaluations each); only a feature the rule cannot resolve (a peak the
/// measurements do not difference away, as at a defective unit-circle eigenvalue) stalls, and
/// the full budget would cost 0.7 s there for a refusal reached in 0.04 s.
constexpr int kStallEvaluations = 20000;

/// max_ij e_ij / (s_i s_j) with s_i = sqrt(I_ii) (zero scales are skipped: such a parameter
/// has no information, and its row is zero up to rounding).
double normalised_max(const MatrixX& e, const VectorX& s) {
  double worst = 0.0;
  for (Eigen::Index i = 0; i < e.rows(); ++i)
    for (Eigen::Index j = 0; j < e.cols(); ++j)
      if (s(i) > 0.0 && s(j) > 0.0) worst = std::max(worst, e(i, j) / (s(i) * s(j)));
  return worst;
}

/// Breakpoints in [0, pi]: uniform panels plus, for each eigenvalue angle alpha with width
/// delta, alpha +- delta r^k for k = 0, 1, ... while delta r^k < pi.
std::vector<double> initial_breakpoints(const Eigen::VectorXcd& eigenvalues,
                                        const WhittleOptions& options) {
  std::vector<double> pts;
  for (int k = 0; k <= options.base_panels; ++k) pts.push_back(kPi * k / options.base_panels);
  for (Eigen::Index e = 0; e < eigenvalues.size(); ++e) {
    const Complex lambda = eigenvalues(e);
    const double alpha = std::abs(std::arg(lambda));  // in [0, pi]; conjugates coincide
    const double delta = std::max(std::abs(1.0 - std::abs(lambda)), options.min_feature_width);
    pts.push_back(alpha);
    for (double d = delta; d < kPi; d *= options.grading_ratio) {
      if (alpha - d > 0.0) pts.push_back(alpha - d);
      if (alpha + d < kPi) pts.push_back(alpha + d);
    }
  }
  std::sort(pts.begin(), pts.end());
  std::vector<double> unique;
  for (double x : pts) {
    x = std::clamp(x, 0.0, kPi);
    // Drop duplicates and breakpoints closer than a few ulps (panels that cannot be split).
    if (unique.empty() || x - unique.back() > 4.0 * std::numeric_limits<double>::epsilon() * x)
      unique.push_back(x);
  }
  if (unique.back() < kPi) unique.push_back(kPi);
  return unique;
}

}  // namespace

MatrixX whittle_integrand(const DynamicModel& model, const VectorX& theta, double w) {
  CMKF_ENSURE(std::isfinite(w), "frequency must be finite, got {}", w);
  return Integrand(model, theta)(w);
}

FisherInformation whittle_fisher_information(const DynamicModel& model, const VectorX& theta,
                                             const WhittleOptions& options) {
  CMKF_ENSURE(options.relative_tolerance > 0.0, "relative_tolerance must be positive, got {}",
              options.relative_tolerance);
  CMKF_ENSURE(options.base_panels >= 1, "base_panels must be >= 1, got {}", options.base_panels);
  CMKF_ENSURE(options.grading_ratio > 1.0, "grading_ratio must exceed 1, got {}",
              options.grading_ratio);
  CMKF_ENSURE(options.min_feature_width > 0.0 && options.min_feature_width < kPi,
              "min_feature_width must be in (0, pi), got {}", options.min_feature_width);
  CMKF_ENSURE(options.unit_circle_tolerance >= 0.0, "unit_circle_tolerance must be >= 0, got {}",
              options.unit_circle_tolerance);
  CMKF_ENSURE(options.rank_tolerance > 0.0 && options.rank_tolerance < 1.0,
              "rank_tolerance must be in (0, 1), got {}", options.rank_tolerance);

  FisherInformation out;
  const int p = model.parameters(), m = model.measurements();
  out.parameters = p;
  out.theta = theta;
  const Integrand f(model, theta);  // validates theta and Q(theta)

  const Eigen::EigenSolver<MatrixX> eig(model.F(), false);
  CMKF_ENSURE(eig.info() == Eigen::Success, "eigenvalues of F did not converge");
  out.eigenvalues = eig.eigenvalues();
  out.spectral_radius = out.eigenvalues.cwiseAbs().maxCoeff();
  for (Eigen::Index e = 0; e < out.eigenvalues.size(); ++e) {
    const double r = std::abs(out.eigenvalues(e));
    CMKF_ENSURE(r <= 1.0 + options.unit_circle_tolerance,
                "F has an eigenvalue of modulus {:.12g} > 1 (explosive): the measurements have "
                "no stationary transform and the Whittle information does not apply",
                r);
    if (std::abs(1.0 - r) <= options.unit_circle_tolerance) ++out.unit_circle_eigenvalues;
  }

  // Initial partition (graded), then adaptive bisection of the worst panel.
  const std::vector<double> pts = initial_breakpoints(out.eigenvalues, options);
  std::vector<Panel> panels;
  for (std::size_t k = 0; k + 1 < pts.size(); ++k)
    panels.push_back(integrate_panel(f, pts[k], pts[k + 1]));
  out.evaluations = static_cast<int>(panels.size()) * kEvaluationsPerPanel;

  auto totals = [&](MatrixX& value, MatrixX& error) {
    value = MatrixX::Zero(p, p);
    error = MatrixX::Zero(p, p);
    for (const Panel& pan : panels) {
      value += pan.value;
      error += pan.error;
    }
  };
  auto scales = [&](const MatrixX& value) {
    VectorX s(p);
    for (int i = 0; i < p; ++i) s(i) = std::sqrt(std::max(value(i, i), 0.0));
    return s;
  };
  MatrixX value, error;
  totals(value, error);
  // Ordering key: panel error normalised by the initial scales (fixed, so the heap stays valid).
  const VectorX key_scale = scales(value);
  auto order = [](const Panel& x, const Panel& y) { return x.key < y.key; };
  for (Panel& pan : panels) pan.key = normalised_max(pan.error, key_scale);
  std::priority_queue<Panel, std::vector<Panel>, decltype(order)> heap(order, std::move(panels));
  panels.clear();

  double achieved = normalised_max(error, scales(value));
  double mark = achieved;  // the error estimate when it last halved, and the evaluations then
  int mark_evaluations = out.evaluations;
  bool stalled = false;
  while (achieved > options.relative_tolerance &&
         out.evaluations + 2 * kEvaluationsPerPanel <= options.max_evaluations) {
    const Panel worst = heap.top();
    heap.pop();
    const double mid = 0.5 * (worst.a + worst.b);
    if (!(mid > worst.a && mid < worst.b)) break;  // cannot split further in double
    Panel left = integrate_panel(f, worst.a, mid), right = integrate_panel(f, mid, worst.b);
    out.evaluations += 2 * kEvaluationsPerPanel;
    value += left.value + right.value - worst.value;
    error += left.error + right.error - worst.error;
    error = error.cwiseMax(0.0);
    left.key = normalised_max(left.error, key_scale);
    right.key = normalised_max(right.error, key_scale);
    heap.push(std::move(left));
    heap.push(std::move(right));
    achieved = normalised_max(error, scales(value));
    if (achieved <= 0.5 * mark) {
      mark = achieved;
      mark_evaluations = out.evaluations;
    } else if (out.evaluations - mark_evaluations >= kStallEvaluations) {
      stalled = true;
      break;
    }
  }
  // Final sums from the panels themselves (no drift from the running updates).
  out.smallest_panel = kPi;
  while (!heap.empty()) {
    out.smallest_panel = std::min(out.smallest_panel, heap.top().b - heap.top().a);
    panels.push_back(heap.top());
    heap.pop();
  }
  out.panels = static_cast<int>(panels.size());
  totals(value, error);
  // I = 1/(4 pi) int_{-pi}^{pi} = 1/(2 pi) int_0^pi (the integrand is even).
  out.information = value / (2.0 * kPi);
  out.error_estimate = normalised_max(error, scales(value));
  out.converged = out.error_estimate <= options.relative_tolerance;
  CMKF_ENSURE(out.converged || !options.require_convergence,
              "Whittle quadrature did not converge: error estimate {:.3g} > tolerance {:.3g} "
              "after {} evaluations ({} panels, narrowest {:.3g} rad){}",
              out.error_estimate, options.relative_tolerance, out.evaluations, out.panels,
              out.smallest_panel,
              stalled ? fmt::format("; the last {} did not halve the error", kStallEvaluations)
                      : std::string());

  // Rank. Parameter scales c_i = |theta_i| (or, at theta_i = 0, the size that makes Phi_i
  // comparable to Q(theta)) make c_i^2 I_ii dimensionless and at most m / 2; a parameter
  // whose value is at rounding level has no information. The others are normalised to
  // J = diag(I)^-1/2 I diag(I)^-1/2 (scale-free), whose eigenvalues give rank and condition.
  const MatrixX Q = model.Q(theta);
  const double qscale = Q.cwiseAbs().maxCoeff();
  VectorX s = VectorX::Zero(p);
  for (int i = 0; i < p; ++i) {
    const double phimax = model.Phi()[static_cast<std::size_t>(i)].cwiseAbs().maxCoeff();
    double c = std::abs(theta(i));
    if (c == 0.0) c = phimax > 0.0 ? (qscale > 0.0 ? qscale / phimax : 1.0 / phimax) : 0.0;
    const double dimensionless = c * c * out.information(i, i);
    if (c > 0.0 && dimensionless > kVanishingInformation * m)
      s(i) = std::sqrt(out.information(i, i));
  }
  MatrixX J = MatrixX::Zero(p, p);
  for (int i = 0; i < p; ++i)
    for (int j = 0; j < p; ++j)
      if (s(i) > 0.0 && s(j) > 0.0) J(i, j) = out.information(i, j) / (s(i) * s(j));
  const Eigen::SelfAdjointEigenSolver<MatrixX> ej(0.5 * (J + J.transpose()));
  out.normalised_eigenvalues = ej.eigenvalues();
  out.weakest_direction = ej.eigenvectors().col(0);
  const double lmax = ej.eigenvalues()(p - 1), lmin = ej.eigenvalues()(0);
  out.rank = 0;
  for (int i = 0; i < p; ++i)
    if (lmax > 0.0 && ej.eigenvalues()(i) > options.rank_tolerance * lmax) ++out.rank;
  out.identifiable = out.rank == p;
  out.condition_number = out.identifiable ? lmax / lmin : std::numeric_limits<double>::infinity();
  out.message = fmt::format(
      "Whittle Fisher information: {} parameters, rank {}, condition {:.3g}; quadrature error "
      "{:.2g} ({} evaluations, {} panels, narrowest {:.2g} rad); spectral radius {:.9g}, {} "
      "unit-circle eigenvalue(s)",
      p, out.rank, out.condition_number, out.error_estimate, out.evaluations, out.panels,
      out.smallest_panel, out.spectral_radius, out.unit_circle_eigenvalues);
  return out;
}

CramerRaoBound cramer_rao_bound(const FisherInformation& fisher, double samples) {
  CMKF_ENSURE(std::isfinite(samples) && samples > 0.0, "sample count must be positive, got {}",
              samples);
  const int p = fisher.parameters;
  CMKF_ENSURE(
      fisher.information.rows() == p && fisher.information.cols() == p && fisher.theta.size() == p,
      "Fisher information is {}x{} with {} theta entries, expected {} parameters",
      fisher.information.rows(), fisher.information.cols(), fisher.theta.size(), p);
  CMKF_ENSURE(fisher.identifiable,
              "Fisher information is singular: rank {} of {} (unidentifiable parameters; weakest "
              "normalised direction [{:.3g}], eigenvalue {:.3g})",
              fisher.rank, p, fmt::join(fisher.weakest_direction, ", "),
              fisher.normalised_eigenvalues.size() ? fisher.normalised_eigenvalues(0) : 0.0);
  CramerRaoBound crb;
  crb.samples = samples;
  const MatrixX KI = samples * fisher.information;
  const Eigen::LDLT<MatrixX> ldlt(0.5 * (KI + KI.transpose()));
  CMKF_ENSURE(ldlt.info() == Eigen::Success && ldlt.isPositive(),
              "Fisher information is not positive definite");
  // The covariance itself is wanted, so solving against the identity is the point here.
  crb.covariance = ldlt.solve(MatrixX::Identity(p, p));
  crb.covariance = 0.5 * (crb.covariance + crb.covariance.transpose());
  crb.std_dev = crb.covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
  crb.relative_std.resize(p);
  for (int i = 0; i < p; ++i)
    crb.relative_std(i) = fisher.theta(i) != 0.0 ? crb.std_dev(i) / std::abs(fisher.theta(i))
                                                 : std::numeric_limits<double>::infinity();
  return crb;
}

}  // namespace cmkf
