// Properties of the covariance-matching machinery: the MA(l) form of Z, the lag-0 moment
// model, the estimator's identities, identifiability, the least-squares backends and model
// validation (docs/math.md, from "The pseudo-state and the MA form of Z_k" to "Admissibility").
#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <string>

#include "cmkf/covariance_matching.hpp"
#include "cmkf/error.hpp"
#include "cmkf/least_squares.hpp"
#include "cmkf/moving_average.hpp"
#include "generators.hpp"
#include "support.hpp"

namespace cmkf::property {
namespace {

using Estimator = CovarianceMatchingEstimator<Dynamic, Dynamic, Dynamic>;

/// Entrywise |A|.
MatrixX absm(const MatrixX& a) { return a.cwiseAbs(); }

/// sum_j |A_j| |Q| |A_j|^T + |C_j| |R| |C_j|^T: the entrywise magnitude that bounds the rounding
/// of Gamma(0) (each entry is a sum of products, error <= gamma_k times this, gamma_k ~ k eps).
MatrixX gamma0_magnitude(const MovingAverageForm& ma, const MatrixX& Q, const MatrixX& R) {
  MatrixX g = MatrixX::Zero(ma.states, ma.states);
  for (int j = 0; j <= ma.order(); ++j) {
    const auto jj = static_cast<std::size_t>(j);
    g += absm(ma.A[jj]) * absm(Q) * absm(ma.A[jj]).transpose() +
         absm(ma.C[jj]) * absm(R) * absm(ma.C[jj]).transpose();
  }
  return g;
}

/// Rounding bound for Z_k computed on-line against the MA formula, both from the same record.
/// On-line: xbar = sum P_j z - sum W_i u carries (l m) eps |P| (|z| + |Gu| |u|); the state
/// cancels only to |P O - I| |x| <= (l m + n) eps cond(O) |x|, once per pseudo-state, and
/// F xbar_prev multiplies both by (1 + |F|). Formula: (l + 1) n eps (|A| |xi| + |C| |eta|).
double residual_tolerance(const MovingAverageForm& ma, const DynamicModel& model,
                          const Record& rec) {
  const int l = ma.window, m = ma.measurements, n = ma.states;
  const double lm = static_cast<double>(l * m);
  const double kappa = ma.observability.condition_number;
  const double f = 1.0 + norm_inf(model.F());
  const double online = f * (lm * norm_inf(ma.pseudo_inverse) *
                                 (max_abs(rec.z) + norm_inf(ma.input_map) * max_abs(rec.u)) +
                             (lm + n) * kappa * max_abs(rec.x)) +
                        n * norm_inf(model.B()) * max_abs(rec.u);
  double a = 0.0, c = 0.0;
  for (int j = 0; j <= l; ++j) {
    a = std::max(a, norm_inf(ma.A[static_cast<std::size_t>(j)]));
    c = std::max(c, norm_inf(ma.C[static_cast<std::size_t>(j)]));
  }
  const double formula = (l + 1) * n * (a * max_abs(rec.xi) + c * max_abs(rec.eta));
  return 8.0 * kEps * (online + formula);
}

/// sum_{j=1..l} A_j xi_{k-j} + sum_{j=0..l} C_j eta_{k-j}.
VectorX ma_residual(const MovingAverageForm& ma, const Record& rec, std::size_t k) {
  VectorX z = VectorX::Zero(ma.states);
  for (int j = 0; j <= ma.window; ++j) {
    const auto jj = static_cast<std::size_t>(j);
    if (j >= 1) z += ma.A[jj] * rec.xi[k - jj];
    z += ma.C[jj] * rec.eta[k - jj];
  }
  return z;
}

/// The design's SVD condition number, and its smallest singular value.
struct DesignConditioning {
  double condition = kInf;
  double sigma_min = 0.0;
};

DesignConditioning conditioning(const MatrixX& design) {
  const VectorX s = singular_values(design);
  DesignConditioning d;
  d.sigma_min = s(s.size() - 1);
  d.condition = d.sigma_min > 0.0 ? s(0) / d.sigma_min : kInf;
  return d;
}

/// The generic identifiable family is full rank with probability one but not by
/// construction; cases whose design is this ill-conditioned (or worse) are discarded and counted.
constexpr double kMaxDesignCondition = 1e8;

/// A random LTI case with its MA(l) form, lag-0 moment model and design conditioning; a case
/// whose design is worse conditioned than kMaxDesignCondition is discarded and counted.
struct MomentCase {
  LtiCase c;
  DynamicModel model;
  MovingAverageForm ma;
  MomentModel mm;
  DesignConditioning dc;
};

MomentCase conditioned_moment_case() {
  LtiCase c = *lti_case();
  DynamicModel model = c.model();
  MovingAverageForm ma = moving_average_form(model);
  MomentModel mm = lag0_moment_model(ma, model);
  const DesignConditioning dc = conditioning(mm.design);
  RC_CLASSIFY(dc.condition > kMaxDesignCondition, "discarded: cond(D) > 1e8");
  RC_PRE(dc.condition <= kMaxDesignCondition);
  return {std::move(c), std::move(model), std::move(ma), std::move(mm), dc};
}

// ---------------------------------------------------------------------------------------------
// MA(l) form of Z
// ---------------------------------------------------------------------------------------------

// Z_k formed on-line from a simulated record equals the MA formula applied to the same noise
// draws, for l = 1, 2, 3 (l = 1 alone would hide stacking-order bugs), every k >= l, to
// rounding; the first Z comes at k = l.
RC_GTEST_PROP(MovingAverageProperty, OnlineResidualEqualsMaOfSameDraws, ()) {
  SystemSpec spec;
  spec.index = *rc::gen::element(1, 2, 3);
  spec.max_states = 8;
  NoiseSpec noise;
  noise.max_params = 1;
  const auto c = *lti_case(spec, noise);
  const int K = *uniform_int(spec.index + 1, 40);
  const auto seed = *stream_seed();
  RC_TAG(spec.index);
  const DynamicModel model = c.model();
  Estimator est(model, c.theta);
  const MovingAverageForm& ma = est.moving_average();
  RC_ASSERT(ma.window == spec.index);
  const Record rec =
      simulate(model.F(), model.B(), model.H(), c.Q(), model.R(), VectorX::Zero(c.system.n),
               MatrixX::Identity(c.system.n, c.system.n), K, seed);
  const double tol = residual_tolerance(ma, model, rec);
  est.start(rec.z[0]);
  for (std::size_t k = 1; k < rec.z.size(); ++k) {
    est.update(rec.u[k - 1], rec.z[k]);
    const auto expected_samples = static_cast<std::int64_t>(k) - ma.window + 1;
    RC_ASSERT(est.estimate().samples == std::max<std::int64_t>(expected_samples, 0));
    if (expected_samples <= 0) continue;
    require_close("Z_k on-line vs MA of the same draws, k = " + std::to_string(k),
                  ma_residual(ma, rec, k), est.last_residual(), tol,
                  "8 eps [(1+|F|)((l m)|P|(|z|+|Gu||u|) + (l m+n) cond(O)|x|) + n|B||u| + "
                  "(l+1) n (|A||xi| + |C||eta|)]");
  }
}

// Without noise, Z_k = 0 to rounding for any initial state and any known input sequence:
// the pseudo-state and the input correction cancel the dynamics exactly (any index l).
RC_GTEST_PROP(MovingAverageProperty, NoiseFreeResidualIsZero, ()) {
  SystemSpec spec;
  spec.max_states = 8;
  const auto c = *lti_case(spec, NoiseSpec{1, true, false, 1e3});
  const int K = *uniform_int(c.system.index + 1, 30);
  const auto seed = *stream_seed();
  const double x_scale = *log_uniform(1e-3, 1e3);
  const double u_scale = *log_uniform(1e-3, 1e3);
  const DynamicModel model = c.model();
  Estimator est(model, c.theta);
  const MovingAverageForm& ma = est.moving_average();
  const auto n = c.system.n;
  const Record rec = simulate(model.F(), model.B(), model.H(), MatrixX::Zero(n, n),
                              MatrixX::Zero(c.system.m, c.system.m), VectorX::Zero(n),
                              x_scale * x_scale * MatrixX::Identity(n, n), K, seed, u_scale);
  const double tol = residual_tolerance(ma, model, rec);
  est.start(rec.z[0]);
  for (std::size_t k = 1; k < rec.z.size(); ++k) {
    est.update(rec.u[k - 1], rec.z[k]);
    if (est.estimate().samples == 0) continue;
    require_close("noise-free Z_k, k = " + std::to_string(k), VectorX::Zero(n), est.last_residual(),
                  tol, "as OnlineResidualEqualsMaOfSameDraws");
  }
}

// The lag-0 moment model is covariant under a state similarity x = T x': with F' = T^-1 F T,
// B' = T^-1 B, H' = H T, Q0' = T^-1 Q0 T^-T, Phi_i' = T^-1 Phi_i T^-T, the residual is
// Z' = T^-1 Z, so K0' = T^-1 K0 T^-T and D_i' = T^-1 D_i T^-T (compared as T K0' T^T = K0).
RC_GTEST_PROP(MovingAverageProperty, MomentModelCovariantUnderSimilarity, ()) {
  SystemSpec spec;
  spec.max_states = 8;
  const auto c = *lti_case(spec);
  const auto T = *conditioned_matrix(c.system.n, 30.0);
  const DynamicModel model = c.model();
  const MatrixX Ti = T.inverse, TiT = T.inverse.transpose();
  std::vector<MatrixX> phi2;
  for (const auto& p : c.basis.Phi) {
    const MatrixX q = Ti * p * TiT;
    phi2.push_back(0.5 * (q + q.transpose()));
  }
  const MatrixX q02 = Ti * c.Q0.M * TiT;
  const DynamicModel model2(Ti * model.F() * T.M, Ti * model.B(), model.H() * T.M,
                            0.5 * (q02 + q02.transpose()), phi2, model.R());
  const MovingAverageForm ma = moving_average_form(model);
  const MovingAverageForm ma2 = moving_average_form(model2);
  RC_ASSERT(ma.window == ma2.window);
  const MomentModel mm = lag0_moment_model(ma, model);
  const MomentModel mm2 = lag0_moment_model(ma2, model2);
  // Rounding of each moment matrix: (l+1)(n+m) eps cond(O) times its entrywise magnitude
  // (the coefficients A_j, C_j carry the relative error of O^+); the comparison maps the
  // transformed one back with |T|^2.
  const double nm = static_cast<double>((ma.window + 1) * (c.system.n + c.system.m));
  auto bound = [&](const MovingAverageForm& f, const MatrixX& Q, const MatrixX& R) {
    return nm * kEps * f.observability.condition_number * gamma0_magnitude(f, Q, R).norm();
  };
  const double t2 = norm2(T.M) * norm2(T.M);
  const MatrixX zero_r = MatrixX::Zero(c.system.m, c.system.m);
  require_close("T K0' T^T vs K0", mm.K0, T.M * mm2.K0 * T.M.transpose(),
                8.0 * (bound(ma, c.Q0.M, c.R.M) + t2 * bound(ma2, model2.Q0(), c.R.M)),
                "8 (l+1)(n+m) eps [cond(O) |Gamma_mag| + |T|^2 cond(O') |Gamma'_mag|]");
  for (std::size_t i = 0; i < c.basis.Phi.size(); ++i) {
    require_close("T D_i' T^T vs D_i, i = " + std::to_string(i), mm.D[i],
                  T.M * mm2.D[i] * T.M.transpose(),
                  8.0 * (bound(ma, c.basis.Phi[i], zero_r) + t2 * bound(ma2, phi2[i], zero_r)),
                  "8 (l+1)(n+m) eps [cond(O) |D_mag| + |T|^2 cond(O') |D'_mag|]");
  }
}

// ---------------------------------------------------------------------------------------------
// The estimator
// ---------------------------------------------------------------------------------------------

// Exact-moment identity: feeding the exact Gamma(0) of a random observable system with random
// admissible theta to the least-squares step returns theta. Error bound: the rounding of
// vec Gamma(0) (gamma_k |Gamma_mag|) and of the pseudo-inverse (eps cond(D) |D^+| |b|),
// mapped through |D^+| = 1 / sigma_min(D).
RC_GTEST_PROP(CovarianceMatchingProperty, ExactMomentsReturnTheta, ()) {
  const auto [c, model, ma, mm, dc] = conditioned_moment_case();
  RC_TAG(ma.window);
  const Estimator est(model, c.theta);
  const MatrixX gamma0 = autocovariance(ma, c.Q(), c.R.M, 0);
  const VectorX theta = est.theta_from_moment(gamma0);
  const double k = static_cast<double>((ma.window + 1) * (c.system.n + c.system.m) +
                                       static_cast<int>(c.theta.size()));
  const double b = gamma0.norm() + mm.K0.norm();
  const double tol =
      8.0 * kEps / dc.sigma_min *
      (k * ma.observability.condition_number * gamma0_magnitude(ma, c.Q(), c.R.M).norm() +
       dc.condition * b);
  RC_LOG() << "cond(D) = " << dc.condition << ", cond(O) = " << ma.observability.condition_number
           << "\n";
  require_close("theta from exact Gamma(0)", c.theta, theta, tol,
                "8 eps / sigma_min(D) [k cond(O) |Gamma_mag|_F + cond(D) (|Gamma0|_F + |K0|_F)]");
}

// Both least-squares backends give the same theta from the same moment, exact or perturbed:
// the difference is bounded by twice the LS forward error,
// eps (cond(D) + cond(D)^2 |r| / (|D| |theta|)) |theta| (Golub & Van Loan, thm 5.3.1).
RC_GTEST_PROP(CovarianceMatchingProperty, DenseAndSparseBackendsAgree, ()) {
  const auto [c, model, ma, mm, dc] = conditioned_moment_case();
  CovarianceMatchingOptions dense, sparse;
  dense.least_squares.backend = LeastSquaresBackend::Dense;
  sparse.least_squares.backend = LeastSquaresBackend::SparseQR;
  const Estimator a(model, c.theta, dense), b(model, c.theta, sparse);
  RC_ASSERT(a.least_squares_summary().backend == LeastSquaresBackend::Dense);
  RC_ASSERT(b.least_squares_summary().backend == LeastSquaresBackend::SparseQR);
  MatrixX C = autocovariance(ma, c.Q(), c.R.M, 0);
  // Half of the cases: a sample-like moment, off the model's range (non-zero LS residual).
  const double rel = *rc::gen::element(0.0, 0.1);
  const MatrixX E = *matrix_entries(c.system.n, c.system.n);
  C += rel * C.norm() * 0.5 * (E + E.transpose());
  const VectorX ta = a.theta_from_moment(C), tb = b.theta_from_moment(C);
  const VectorX rhs = C.reshaped() - mm.K0.reshaped();
  const double residual = (mm.design * ta - rhs).norm();
  const double dn = norm2(mm.design);
  const double size = std::max(ta.norm(), rhs.norm() / dn);
  const double forward = dc.condition + dc.condition * dc.condition * residual / (dn * size);
  const double rows = static_cast<double>(mm.design.rows());
  require_close("theta dense vs SuiteSparseQR", ta, tb, 2.0 * 8.0 * rows * kEps * forward * size,
                "2 * 8 rows eps (cond(D) + cond(D)^2 |r| / (|D| |theta|)) |theta|");
}

/// `construct` (an estimator's construction) throws an Error saying "not identifiable" and
/// `expected`; `accepted` is the failure when it throws nothing.
template <typename Construct>
void require_refused_as_unidentifiable(Construct construct, const std::string& expected,
                                       const std::string& accepted) {
  try {
    construct();
    RC_FAIL(accepted);
  } catch (const Error& e) {
    const std::string what = e.what();
    RC_LOG() << what << "\n";
    require(what.find("not identifiable") != std::string::npos &&
                what.find(expected) != std::string::npos,
            "refusal does not say \"not identifiable ... " + expected + "\": " + what);
  }
}

// A basis with a dependent member (duplicated, proportional or a positive combination) is
// refused by the estimator, by both backends, as not identifiable with a message naming the
// rank; the rank is at most the number of independent members and equals the rank analyze()
// reports. With more members than the design's n^2 rows (n = 1, two members) no rank is
// computed: the refusal names the bound, rank at most n^2.
RC_GTEST_PROP(CovarianceMatchingProperty, UnidentifiableBasisRefusedNamingRank, ()) {
  NoiseSpec noise;
  noise.identifiable = false;
  const auto c = *lti_case(SystemSpec{}, noise);
  RC_TAG(to_string(c.basis.kind));
  const DynamicModel model = c.model();
  const int p = static_cast<int>(c.basis.Phi.size());
  const int n = c.system.n;
  RC_CLASSIFY(p > n * n, "more members than n^2 rows");
  if (p > n * n) {
    // More unknowns than the n^2 rows of the design (n = 1 with two members): refused before
    // any rank is computed, by the row-count check, in the words of the rank check.
    const std::string expected = fmt::format("rank at most {} of {} unknowns", n * n, p);
    require_refused_as_unidentifiable([&] { const Estimator est(model, c.theta); }, expected,
                                      "an estimator with more parameters than n^2 was accepted");
    return;
  }
  for (const auto backend : {LeastSquaresBackend::Dense, LeastSquaresBackend::SparseQR}) {
    CovarianceMatchingOptions o;
    o.least_squares.backend = backend;
    const MatrixX design = lag0_moment_model(moving_average_form(model), model).design;
    const LeastSquaresSummary s = LinearLeastSquares::analyze(design, o.least_squares);
    const std::string name = backend == LeastSquaresBackend::Dense ? "dense" : "SuiteSparseQR";
    RC_LOG() << name << ": " << s.message << "\n";
    RC_ASSERT(!s.full_rank);
    RC_ASSERT(s.rank <= c.basis.independent);
    const std::string expected = fmt::format("rank {} of {} unknowns", s.rank, p);
    require_refused_as_unidentifiable(
        [&] { const Estimator est(model, c.theta, o); }, expected,
        name + " backend accepted an unidentifiable basis; expected \"" + expected + "\"");
  }
}

// The example of docs/math.md, "Identifiability" (F = [.8 .2 0; .3 .5 0; .1 .9 .7],
// H = [1 0 1; 0 1 0], full symmetric Q unknown) has a lag-0 design of rank 4 of 6 whatever
// coordinates it is written in: under any similarity and output transform the estimator refuses
// it naming rank 4 of 6.
RC_GTEST_PROP(CovarianceMatchingProperty, NoteExampleRank4Of6InAnyCoordinates, ()) {
  const auto T = *conditioned_matrix(3, 30.0);
  const auto S = *conditioned_matrix(2, 10.0);
  const auto R = *spd_matrix(2, 100.0, 1e-3, 1.0);
  const auto backend = *rc::gen::element(LeastSquaresBackend::Dense, LeastSquaresBackend::SparseQR);
  MatrixX F(3, 3), H(2, 3);
  F << .8, .2, 0, .3, .5, 0, .1, .9, .7;
  H << 1, 0, 1, 0, 1, 0;
  // PSD members spanning all symmetric 3x3 matrices: e_i e_i^T and (e_i + e_j)(e_i + e_j)^T.
  std::vector<MatrixX> phi = cmkf::symmetric_psd_basis(3);
  for (auto& p : phi) {
    const MatrixX q = T.inverse * p * T.inverse.transpose();
    p = 0.5 * (q + q.transpose());
  }
  const DynamicModel model(T.inverse * F * T.M, MatrixX::Zero(3, 1), S.M * H * T.M,
                           MatrixX::Zero(3, 3), phi, R.M);
  CovarianceMatchingOptions o;
  o.least_squares.backend = backend;
  try {
    const Estimator est(model, VectorX::Ones(6), o);
    RC_FAIL("the unidentifiable example (docs/math.md) was accepted");
  } catch (const Error& e) {
    const std::string what = e.what();
    RC_LOG() << what << "\n";
    RC_ASSERT(what.find("rank 4 of 6 unknowns") != std::string::npos);
  }
}

// Book-keeping of the on-line estimator over a simulated record: C_k = (1/k) sum Z Z^T of the
// residuals it reported, theta_latest = theta_from_moment(C_k), the theta in force is always
// admissible, equals theta_latest whenever that is admissible, and the refusals are counted.
RC_GTEST_PROP(CovarianceMatchingProperty, OnlineStateConsistent, ()) {
  SystemSpec spec;
  spec.max_states = 6;
  const auto c = *lti_case(spec);
  const DynamicModel model = c.model();
  const MomentModel mm = lag0_moment_model(moving_average_form(model), model);
  const DesignConditioning dc = conditioning(mm.design);
  RC_PRE(dc.condition <= kMaxDesignCondition);
  const int K = *uniform_int(c.system.index + 1, 60);
  const auto seed = *stream_seed();
  CovarianceMatchingOptions o;
  o.admissibility =
      *rc::gen::element(Admissibility::PositiveParameters, Admissibility::PsdCovariance);
  Estimator est(model, c.theta, o);
  const Record rec =
      simulate(model.F(), model.B(), model.H(), c.Q(), model.R(), VectorX::Zero(c.system.n),
               MatrixX::Identity(c.system.n, c.system.n), K, seed);
  MatrixX sum = MatrixX::Zero(c.system.n, c.system.n);
  std::int64_t refused = 0;
  double zmax = 0.0;
  est.start(rec.z[0]);
  for (std::size_t k = 1; k < rec.z.size(); ++k) {
    est.update(rec.u[k - 1], rec.z[k]);
    const NoiseEstimate& e = est.estimate();
    RC_ASSERT(est.admissible(e.theta));
    if (e.samples == 0) continue;
    const VectorX& Z = est.last_residual();
    sum += Z * Z.transpose();
    zmax = std::max(zmax, Z.cwiseAbs().maxCoeff());
    if (!e.admissible) ++refused;
    if (e.admissible) RC_ASSERT(e.theta == e.theta_latest);
    RC_ASSERT(e.inadmissible_steps == refused);
    const double kk = static_cast<double>(e.samples);
    const MatrixX Ck = est.second_moment();
    // A running sum of k outer products: error <= k eps max|Z|^2 entrywise (divided by k).
    require_close("C_k vs mean of reported Z Z^T", sum / kk, Ck, 4.0 * kk * kEps * zmax * zmax,
                  "4 k eps max|Z|^2");
    // theta_latest = G vec(S)/k - G vec(K0) against G vec(S/k) - G vec(K0): rounding of two
    // products with G (n^2 terms each).
    const MatrixX& G = est.design_pseudo_inverse();
    const double gmag = (G.cwiseAbs() * Ck.reshaped().cwiseAbs()).maxCoeff() +
                        (G.cwiseAbs() * mm.K0.reshaped().cwiseAbs()).maxCoeff();
    require_close("theta_latest vs theta_from_moment(C_k)", est.theta_from_moment(Ck),
                  e.theta_latest, 4.0 * c.system.n * c.system.n * kEps * gmag,
                  "4 n^2 eps (|G| |vec C_k| + |G| |vec K0|)");
  }
}

// ---------------------------------------------------------------------------------------------
// Least squares
// ---------------------------------------------------------------------------------------------

// Dense QR and SuiteSparseQR solve the same full-rank problem to within twice the LS forward
// error bound, for consistent and inconsistent right-hand sides.
RC_GTEST_PROP(LeastSquaresProperty, DenseAndSparseAgree, ()) {
  const auto d = *design_case(true);
  const auto x = *matrix_entries(static_cast<int>(d.A.cols()), 1);
  const auto noise = *matrix_entries(static_cast<int>(d.A.rows()), 1);
  const double rel = *rc::gen::element(0.0, 1e-6, 1.0);
  const VectorX b = d.A * x + rel * noise;
  LeastSquaresOptions od, os;
  od.backend = LeastSquaresBackend::Dense;
  os.backend = LeastSquaresBackend::SparseQR;
  const LinearLeastSquares ld(d.A, od), ls(d.A, os);
  const VectorX xd = ld.solve(b), xs = ls.solve(b);
  const double kappa = condition_number(d.A);
  const double size = std::max(xd.norm(), b.norm() / norm2(d.A));
  const double forward = kappa + kappa * kappa * (d.A * xd - b).norm() / (norm2(d.A) * size);
  require_close("x dense vs SuiteSparseQR", xd, xs,
                2.0 * 8.0 * static_cast<double>(d.A.rows()) * kEps * forward * size,
                "2 * 8 rows eps (cond + cond^2 |r| / (|A| |x|)) |x|");
}

// The rank analyze() reports is the constructed rank (both backends); a rank-deficient design
// is refused with a message naming the rank, a full-rank one accepted.
RC_GTEST_PROP(LeastSquaresProperty, RankIsConstructedRankAndDeficiencyRefused, ()) {
  const bool full = *rc::gen::arbitrary<bool>();
  const auto d = *design_case(full);
  const auto backend = *rc::gen::element(LeastSquaresBackend::Dense, LeastSquaresBackend::SparseQR);
  LeastSquaresOptions o;
  o.backend = backend;
  const LeastSquaresSummary s = LinearLeastSquares::analyze(d.A, o);
  RC_LOG() << (backend == LeastSquaresBackend::Dense ? "dense" : "SuiteSparseQR") << ": "
           << s.message << "\n";
  RC_ASSERT(s.rank == d.rank);
  RC_ASSERT(s.full_rank == full);
  const auto p = static_cast<int>(d.A.cols());
  if (full) {
    const LinearLeastSquares ls(d.A, o);
    RC_ASSERT(ls.summary().rank == p);
  } else {
    const std::string expected = fmt::format("rank {} of {} unknowns", d.rank, p);
    try {
      const LinearLeastSquares ls(d.A, o);
      RC_FAIL("rank-deficient design accepted; expected \"" + expected + "\"");
    } catch (const Error& e) {
      RC_ASSERT(std::string(e.what()).find(expected) != std::string::npos);
    }
  }
}

// The pseudo-inverse is a left inverse of a full-rank design (pinv A = I to (rows) eps cond)
// and solve(b) = pinv b (both backends).
RC_GTEST_PROP(LeastSquaresProperty, PseudoInverseIsLeftInverse, ()) {
  const auto d = *design_case(true);
  const auto backend = *rc::gen::element(LeastSquaresBackend::Dense, LeastSquaresBackend::SparseQR);
  LeastSquaresOptions o;
  o.backend = backend;
  const LinearLeastSquares ls(d.A, o);
  const MatrixX G = ls.pseudo_inverse();
  const double kappa = condition_number(d.A);
  const auto p = static_cast<int>(d.A.cols());
  const double rows = static_cast<double>(d.A.rows());
  require_close("pinv(A) A", MatrixX::Identity(p, p), G * d.A, 8.0 * rows * kEps * kappa,
                "8 rows eps cond(A)");
  const VectorX b = *matrix_entries(static_cast<int>(d.A.rows()), 1);
  require_close("solve(b) vs pinv b", G * b, ls.solve(b),
                8.0 * rows * kEps * kappa * norm2(G) * b.norm(), "8 rows eps cond(A) |A^+| |b|");
}

// ---------------------------------------------------------------------------------------------
// Model validation
// ---------------------------------------------------------------------------------------------

// LtiModel accepts PSD parameter matrices and an SPD R, and refuses (naming the matrix) a Phi_i
// with an eigenvalue below -1e-8 |Phi_i| (four decades past its 1e-12 tolerance) and an R that
// is only semidefinite.
RC_GTEST_PROP(LtiModelProperty, ValidatesPsdAndDefiniteness, ()) {
  const auto c = *lti_case(SystemSpec{1, 8, 0, 100.0, 10.0});
  const int n = c.system.n, m = c.system.m;
  const DynamicModel ok = c.model();  // must not throw
  RC_ASSERT(ok.parameters() == static_cast<int>(c.basis.Phi.size()));
  const int which = *uniform_int(0, static_cast<int>(c.basis.Phi.size()) - 1);
  const double depth = *log_uniform(1e-8, 1.0);
  const auto U = *orthogonal(n);
  // Indefinite: the PSD member plus a negative eigen-direction of size depth * |Phi|.
  std::vector<MatrixX> bad = c.basis.Phi;
  const auto wi = static_cast<std::size_t>(which);
  const double scale = std::max(bad[wi].cwiseAbs().maxCoeff(), 1e-3);
  const VectorX v = U.col(0);
  MatrixX q = bad[wi] - (depth * scale + v.dot(bad[wi] * v)) * v * v.transpose();
  bad[wi] = 0.5 * (q + q.transpose());
  RC_LOG() << "min eig of Phi_" << which << " = " << min_eigenvalue(bad[wi]) << "\n";
  try {
    const DynamicModel m1(c.system.F, c.B, c.system.H, c.Q0.M, bad, c.R.M);
    RC_FAIL("indefinite Phi_" + std::to_string(which) + " accepted");
  } catch (const Error& e) {
    const std::string expected = "Phi_" + std::to_string(which) + " must be positive semidefinite";
    RC_ASSERT(std::string(e.what()).rfind(expected, 0) == 0);
  }
  const auto Rs = *psd_matrix(m, m - 1, 10.0, 1e-3, 1.0);
  try {
    const DynamicModel m2(c.system.F, c.B, c.system.H, c.Q0.M, c.basis.Phi, Rs.M);
    RC_FAIL("semidefinite R accepted");
  } catch (const Error& e) {
    RC_ASSERT(std::string(e.what()).rfind("R must be positive definite", 0) == 0);
  }
}

}  // namespace
}  // namespace cmkf::property
