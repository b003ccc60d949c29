// Properties of the Kalman filter (paper eqs. (17), (23)-(27); Bar-Shalom, Li, Kirubarajan
// 2001, ch. 5): covariance invariants, Joseph vs standard update, invariance of NEES and NIS
// under state similarity, and statistical consistency with the true covariances.
#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <boost/math/distributions/chi_squared.hpp>
#include <string>

#include "cmkf/kalman_filter.hpp"
#include "generators.hpp"
#include "support.hpp"

namespace cmkf::property {
namespace {

using Filter = KalmanFilter<Dynamic, Dynamic, Dynamic>;

Record simulate(const FilterCase& c, std::uint64_t seed) {
  const DynamicModel m = c.lti.model();
  return property::simulate(m.F(), m.B(), m.H(), c.lti.Q(), m.R(), c.x0, c.P0.M, c.steps, seed);
}

/// The filter of case c with the true covariances, started from the true prior, run over steps
/// 1..K of rec: after each step's predict, `at_step(k, kf)` inspects the prediction and makes
/// the update. Returns the filter after step K.
template <typename AtStep>
Filter run_true_filter(const FilterCase& c, const Record& rec, int K, AtStep&& at_step) {
  const MatrixX Q = c.lti.Q();
  Filter kf(c.lti.model(), c.x0, c.P0.M);
  for (int k = 1; k <= K; ++k) {
    const auto kk = static_cast<std::size_t>(k);
    kf.predict(rec.u[kk - 1], Q);
    at_step(kk, kf);
  }
  return kf;
}

/// Two-sided chi-square region of a sum of `dof` unit-variance squared Gaussians at
/// false-alarm rate alpha.
std::pair<double, double> chi2_region(double dof, double alpha) {
  const boost::math::chi_squared chi2(dof);
  return {boost::math::quantile(chi2, alpha / 2), boost::math::quantile(chi2, 1 - alpha / 2)};
}

/// The per-case false-alarm rate of the statistical properties: 1e-6, so that the CI's 100
/// cases alarm with probability <= 1e-4 and a nightly run of 10 000 with <= 1e-2.
constexpr double kAlpha = 1e-6;

// ---------------------------------------------------------------------------------------------

// Over any sequence, the Joseph-form covariance stays exactly symmetric (the filter
// symmetrises) and positive semidefinite to rounding: lambda_min(P) >= -8 (n+m) eps |P|, both
// after predict and after update; the update never increases it (P- - P+ = K S K^T >= 0 to the
// rounding of the Joseph form, 8 (n+m) eps |P-| (1 + |KH|)^2 with |KH| <= |P-| |H|^2 |S^-1|);
// NIS >= 0.
RC_GTEST_PROP(KalmanFilterProperty, CovarianceStaysSymmetricPsdAndShrinksOnUpdate, ()) {
  const auto c = *filter_case(12, 50);
  const DynamicModel m = c.lti.model();
  const Record rec = simulate(c, c.seed);
  const double nm = static_cast<double>(c.lti.system.n + c.lti.system.m);
  const double h2 = norm2(m.H()) * norm2(m.H());
  run_true_filter(c, rec, c.steps, [&](std::size_t k, Filter& kf) {
    const MatrixX prior = kf.P();
    RC_ASSERT(prior == prior.transpose());
    const double pn = norm2(prior);
    RC_ASSERT(min_eigenvalue(prior) >= -8.0 * nm * kEps * pn);
    const Innovation<Dynamic>& inn = kf.update(rec.z[k]);
    RC_ASSERT(inn.nis >= 0.0);
    const MatrixX& post = kf.P();
    RC_ASSERT(post == post.transpose());
    const double lmin = min_eigenvalue(post);
    report_margin("P+ psd", -lmin / (8.0 * nm * kEps * pn));
    if (lmin < -8.0 * nm * kEps * pn)
      RC_FAIL("P+ not PSD at k = " + std::to_string(k) + ": lambda_min = " + format_double(lmin) +
              "\nP- = " + format_matrix(prior) + "\nP+ = " + format_matrix(post));
    const double kh = pn * h2 / singular_values(inn.S).minCoeff();
    const double tol = 8.0 * nm * kEps * pn * (1.0 + kh) * (1.0 + kh);
    const double shrink = min_eigenvalue(prior - post);
    report_margin("P- - P+ psd", -shrink / tol);
    if (shrink < -tol)
      RC_FAIL("update increased P at k = " + std::to_string(k) +
              ": lambda_min(P- - P+) = " + format_double(shrink) + " < -" + format_double(tol) +
              "\nP- = " + format_matrix(prior) + "\nP+ = " + format_matrix(post));
  });
}

// At the optimal gain the Joseph and the standard update give the same posterior: from the
// same prior, x+ agree to (n+m) eps |K| |nu| cond(S), P+ to the first-order sensitivity of
// the standard form to the gain's rounding, 16 (n+m) eps [cond(S) |K| |HP| + |P| (1+|KH|)^2].
RC_GTEST_PROP(KalmanFilterProperty, JosephAndStandardAgreeAtOptimalGain, ()) {
  const auto c = *lti_case(SystemSpec{1, 12, 0, 100.0, 10.0});
  const int n = c.system.n;
  const auto P = *spd_matrix(n, 1e6, 1e-3, 1e3);
  const VectorX x = *matrix_entries(n, 1);
  const VectorX z = *matrix_entries(c.system.m, 1);
  const DynamicModel m = c.model();
  Filter joseph(m, x, P.M, {UpdateForm::Joseph});
  Filter standard(m, x, P.M, {UpdateForm::Standard});
  const Innovation<Dynamic> a = joseph.update(z);
  const Innovation<Dynamic> b = standard.update(z);
  const MatrixX S = m.H() * P.M * m.H().transpose() + m.R();
  const double kappa_s = condition_number(S);
  const MatrixX K = P.M * m.H().transpose() * S.inverse();
  const double nm = static_cast<double>(n + c.system.m);
  const double kh = norm2(K * m.H());
  require_close("x+ Joseph vs standard", joseph.x(), standard.x(),
                16.0 * nm * kEps * (kappa_s * norm2(K) * a.nu.norm() + x.norm()),
                "16 (n+m) eps (cond(S) |K| |nu| + |x|)");
  require_close(
      "P+ Joseph vs standard", joseph.P(), standard.P(),
      16.0 * nm * kEps * (kappa_s * norm2(K) * norm2(m.H() * P.M) + P.scale * (1 + kh) * (1 + kh)),
      "16 (n+m) eps [cond(S) |K| |HP| + |P| (1 + |KH|)^2]");
  RC_ASSERT(a.nis == b.nis);
}

// NEES and NIS are invariant under a state similarity x = T x' (F' = T^-1 F T, B' = T^-1 B,
// H' = H T, Q' = T^-1 Q T^-T, x0' = T^-1 x0, P0' = T^-1 P0 T^-T, truth x' = T^-1 x): run both
// filters on the same fixes and inputs.
// Rounding bound: a filter working in coordinates x = T_tot x0 of the well-scaled canonical
// form (|F0| <= 1) carries relative errors ~ (n+m) eps cond(T_tot)^2 of its magnitudes (one
// product with T_tot, one with its inverse); T_tot is the generator's similarity for one filter
// and that times T for the other. For e^T P^-1 e the error is then delta = cond(P) NEES +
// 2 sqrt(NEES) |P^-1/2| X, X bounding the magnitudes that cancel in e = x^ - x (|x|, |x^|,
// |K| |z| with K = P H^T R^-1; a running maximum, since errors propagate through the stable
// (I - KH) F); for nu^T S^-1 nu likewise with cond(S), |S^-1/2| and |z| + |H| X. Tolerance
// 64 (n+m) eps (cond(T_gen) cond(T))^2 delta.
RC_GTEST_PROP(KalmanFilterProperty, NeesAndNisInvariantUnderSimilarity, ()) {
  // cond(T_tot) <= 10 x 10 keeps most cases inside the range where the bound is informative.
  const auto c = *filter_case(8, 40, 10.0);
  const auto T = *conditioned_matrix(c.lti.system.n, 10.0);
  const DynamicModel m = c.lti.model();
  const Record rec = simulate(c, c.seed);
  const MatrixX Ti = T.inverse, TiT = T.inverse.transpose();
  auto sym = [](const MatrixX& a) { return MatrixX(0.5 * (a + a.transpose())); };
  const MatrixX Q = c.lti.Q();
  const MatrixX Q2 = sym(Ti * Q * TiT);
  std::vector<MatrixX> phi2;
  for (const auto& p : c.lti.basis.Phi) phi2.push_back(sym(Ti * p * TiT));
  const DynamicModel m2(Ti * m.F() * T.M, Ti * m.B(), m.H() * T.M, sym(Ti * m.Q0() * TiT), phi2,
                        m.R());
  Filter a(m, c.x0, c.P0.M);
  Filter b(m2, Ti * c.x0, sym(Ti * c.P0.M * TiT));
  const double nm = static_cast<double>(c.lti.system.n + c.lti.system.m);
  // Both filters work in coordinates reached from the well-scaled canonical form: the
  // original through the generator's similarity, the other through both.
  const double t2 = std::pow(c.lti.system.T.condition * T.condition, 2);
  const MatrixX Rinv = m.R().inverse();
  const double hn = norm2(m.H());
  double X = c.x0.norm();
  for (int k = 1; k <= c.steps; ++k) {
    const auto kk = static_cast<std::size_t>(k);
    a.predict(rec.u[kk - 1], Q);
    b.predict(rec.u[kk - 1], Q2);
    X = std::max(X, a.x().norm());
    const double nis_a = a.update(rec.z[kk]).nis;
    const double nis_b = b.update(rec.z[kk]).nis;
    const MatrixX& P = a.P();
    const MatrixX& S = a.last_innovation().S;
    // The claim has content while the relative tolerance is small: once cond(P) or cond(S)
    // reaches 1 / (64 (n+m) eps cond(T_tot)^2) / 100, the rounding of the transformed filter
    // may legitimately make its P or S indefinite, and the remaining steps are not checked.
    const double kappa_p = condition_number(P), kappa_s = condition_number(S);
    if (64.0 * nm * kEps * t2 * std::max(kappa_p, kappa_s) > 1e-2) {
      RC_TAG("stopped early: cond(P) or cond(S) beyond the rounding bound");
      break;
    }
    const double gain = norm2(P * m.H().transpose() * Rinv);
    X = std::max({X, a.x().norm(), rec.x[kk].norm(), gain * rec.z[kk].norm()});
    const double s_nis = kappa_s * nis_a + 2.0 * std::sqrt(nis_a) / std::sqrt(min_eigenvalue(S)) *
                                               (rec.z[kk].norm() + hn * X);
    require_near("NIS vs NIS' at k = " + std::to_string(k), nis_a, nis_b,
                 64.0 * nm * kEps * t2 * s_nis,
                 "64 (n+m) eps cond(T_tot)^2 (cond(S) NIS + 2 sqrt(NIS) |S^-1/2| (|z| + |H| X))");
    const double nees_a = a.nees(rec.x[kk]);
    const double nees_b = b.nees(Ti * rec.x[kk]);
    const double s_nees =
        kappa_p * nees_a + 2.0 * std::sqrt(nees_a) / std::sqrt(min_eigenvalue(P)) * X;
    require_near("NEES vs NEES' at k = " + std::to_string(k), nees_a, nees_b,
                 64.0 * nm * kEps * t2 * s_nees,
                 "64 (n+m) eps cond(T_tot)^2 (cond(P) NEES + 2 sqrt(NEES) |P^-1/2| X)");
  }
}

// A filter with the true covariances, started from the true prior, has independent
// innovations nu_k ~ N(0, S_k), so sum_{k=1..K} NIS_k ~ chi2(K m) exactly (no asymptotics):
// two-sided test at false-alarm rate 1e-6.
RC_GTEST_PROP(KalmanFilterProperty, TrueCovariancesGiveChiSquareNis, ()) {
  const auto c = *filter_case(12, 200);
  const Record rec = simulate(c, c.seed);
  double sum = 0.0;
  run_true_filter(c, rec, c.steps,
                  [&](std::size_t k, Filter& kf) { sum += kf.update(rec.z[k]).nis; });
  const double dof = static_cast<double>(c.steps * c.lti.system.m);
  const auto [lo, hi] = chi2_region(dof, kAlpha);
  RC_LOG() << "sum NIS = " << sum << ", chi2(" << dof << ") region [" << lo << ", " << hi << "]\n";
  RC_ASSERT(sum >= lo);
  RC_ASSERT(sum <= hi);
}

// Monte Carlo NEES: over N = 16 independent runs of the same system with the true
// covariances, the sum of NEES at a given step is chi2(N n) (the runs are independent, each
// NEES is chi2(n) at every step): two-sided test at false-alarm rate 1e-6.
RC_GTEST_PROP(KalmanFilterProperty, TrueCovariancesGiveChiSquareMonteCarloNees, ()) {
  const auto c = *filter_case(12, 60);
  const int step = *uniform_int(1, c.steps);
  constexpr int kRuns = 16;
  double sum = 0.0;
  for (int r = 0; r < kRuns; ++r) {
    // Distinct Philox keys give independent streams.
    const Record rec = simulate(c, c.seed + static_cast<std::uint64_t>(r) * 0x9E3779B97F4A7C15ULL);
    const Filter kf =
        run_true_filter(c, rec, step, [&](std::size_t k, Filter& f) { f.update(rec.z[k]); });
    sum += kf.nees(rec.x[static_cast<std::size_t>(step)]);
  }
  const double dof = static_cast<double>(kRuns * c.lti.system.n);
  const auto [lo, hi] = chi2_region(dof, kAlpha);
  RC_LOG() << "sum NEES at step " << step << " = " << sum << ", chi2(" << dof << ") region [" << lo
           << ", " << hi << "]\n";
  RC_ASSERT(sum >= lo);
  RC_ASSERT(sum <= hi);
}

}  // namespace
}  // namespace cmkf::property
