// Properties of the baseline estimators (docs/baselines.md): the exact-moment identities of
// "gls" and "als", their invariance under a change of state coordinates, the semidefinite
// constraint of "als" and the bookkeeping of "sage_husa" (its indefiniteness is counted, never
// repaired).
//
// Tolerances: the exact-moment checks are identities of linear algebra evaluated in floating
// point on cases whose lag-0 design is well conditioned (a precondition), allowed 1e-6
// relative. The invariance checks compare two runs whose arithmetic differs by the coordinate
// map (condition number up to 10): the whitening's eigen-decomposition, the unit-diagonal
// normalisation and the 1e-10 diagonal loading of GLS's Omega, and the Riccati iteration of
// ALS's gain, are not coordinate-free to rounding, and the estimate amplifies the difference
// by the conditioning of its normal matrix on records of 30-200 steps; they are allowed 1e-4
// relative (observed at most 1e-9 for GLS and 7e-7 for ALS over 300 cases).
// CMKF_PROPERTY_MARGINS prints the margins. A wrong moment, lag, weight or
// coordinate map makes an O(1) error.
#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <string>

#include "cmkf/als_estimator.hpp"
#include "cmkf/gls_estimator.hpp"
#include "cmkf/moving_average.hpp"
#include "cmkf/sage_husa_estimator.hpp"
#include "cmkf/vb_estimator.hpp"
#include "generators.hpp"
#include "support.hpp"

namespace cmkf::property {
namespace {

using Gls = GlsEstimator<Dynamic, Dynamic, Dynamic>;
using Als = AlsEstimator<Dynamic, Dynamic, Dynamic>;
using SageHusa = SageHusaEstimator<Dynamic, Dynamic, Dynamic>;
using Vb = VbEstimator<Dynamic, Dynamic, Dynamic>;

constexpr double kRelative = 1e-6;
constexpr double kInvariance = 1e-4;

// The case's model seen in coordinates x' = T^-1 x: F' = T^-1 F T, B' = T^-1 B, H' = H T,
// Q' = T^-1 Q T^-T (Q0 and every Phi_i), R unchanged. The measurements, hence every
// innovation and moment of z, are the same.
DynamicModel transformed(const LtiCase& c, const ConditionedMatrix& T) {
  const DynamicModel model = c.model();
  const MatrixX Ti = T.inverse, TiT = T.inverse.transpose();
  auto congruent = [&](const MatrixX& q) {
    const MatrixX r = Ti * q * TiT;
    return MatrixX(0.5 * (r + r.transpose()));
  };
  std::vector<MatrixX> phi;
  for (const auto& p : c.basis.Phi) phi.push_back(congruent(p));
  return DynamicModel(Ti * model.F() * T.M, Ti * model.B(), model.H() * T.M, congruent(c.Q0.M), phi,
                      model.R());
}

// A case whose lag-0 design is well conditioned (the identities' rounding is then small).
LtiCase conditioned_case(int max_states) {
  SystemSpec spec;
  spec.max_states = max_states;
  const auto c = *lti_case(spec);
  const DynamicModel model = c.model();
  const MomentModel mm = lag0_moment_model(moving_average_form(model), model);
  const VectorX sv = singular_values(mm.design);
  RC_PRE(sv(sv.size() - 1) > 0.0 && sv(0) <= 1e6 * sv(sv.size() - 1));
  return c;
}

// K steps of the case's own noise and inputs, from x_0 ~ N(0, I).
Record own_record(const LtiCase& c, int K) {
  const DynamicModel model = c.model();
  const int n = c.system.n;
  return simulate(model.F(), model.B(), model.H(), c.Q(), model.R(), VectorX::Zero(n),
                  MatrixX::Identity(n, n), K, *stream_seed());
}

// A conditioned case (up to 5 states) with its model and a record of min_steps..max_steps - 1
// steps of its own noise, drawn in that order.
struct RecordedCase {
  LtiCase c;
  DynamicModel model;
  Record rec;
};

RecordedCase recorded_case(int min_steps, int max_steps) {
  LtiCase c = conditioned_case(5);
  DynamicModel model = c.model();
  const int K = *rc::gen::inRange(min_steps, max_steps);
  Record rec = own_record(c, K);
  return {std::move(c), std::move(model), std::move(rec)};
}

// As recorded_case, with a change of state coordinates T (cond(T) <= 10) drawn after the case.
struct TwoCoordinatesCase {
  LtiCase c;
  ConditionedMatrix T;
  DynamicModel model;
  Record rec;
};

TwoCoordinatesCase two_coordinates_case(int min_steps, int max_steps) {
  LtiCase c = conditioned_case(5);
  ConditionedMatrix T = *conditioned_matrix(c.system.n, 10.0);
  DynamicModel model = c.model();
  const int K = *rc::gen::inRange(min_steps, max_steps);
  Record rec = own_record(c, K);
  return {std::move(c), std::move(T), std::move(model), std::move(rec)};
}

// The same record fed to both estimators, started at z0: after each update `after_step()`.
template <typename Estimator, typename AfterStep>
void feed_both(Estimator& a, Estimator& b, const VectorX& z0, const Record& rec,
               AfterStep&& after_step) {
  a.start(z0);
  b.start(z0);
  for (std::size_t k = 1; k < rec.z.size(); ++k) {
    a.update(rec.u[k - 1], rec.z[k]);
    b.update(rec.u[k - 1], rec.z[k]);
    after_step();
  }
}

double relative_tolerance(const VectorX& theta, double relative = kRelative) {
  return relative * theta.cwiseAbs().maxCoeff();
}

// (M3) applied to the exact stacked moments (M1) of the case's own noise returns its theta:
// the residual is zero, so any positive-definite weighting gives theta.
RC_GTEST_PROP(GlsProperty, ExactMomentsReturnTheta, ()) {
  const LtiCase c = conditioned_case(6);
  GlsOptions o;
  o.lags = *rc::gen::inRange(0, 4);
  RC_TAG(o.lags);
  const Gls est(c.model(), c.theta, o);
  const VectorX m = lag_moments(est.moving_average(), o.lags, c.Q(), c.R.M);
  require_close("theta from the exact moments of lags 0..L", c.theta, est.theta_from_moments(m),
                relative_tolerance(c.theta), "1e-6 relative (rounding)");
}

// The same measurements and inputs through the model in two coordinate systems: the same
// estimate at every step (weights at the same sample counts, from the same estimates).
RC_GTEST_PROP(GlsProperty, EstimateInvariantUnderChangeOfStateCoordinates, ()) {
  const auto [c, T, model, rec] = two_coordinates_case(80, 200);
  GlsOptions o;
  o.lags = *rc::gen::inRange(1, 3);
  o.reweight_first = 32;  // at least one re-evaluation at an estimate within the record
  Gls a(model, c.theta, o), b(transformed(c, T), c.theta, o);
  feed_both(a, b, rec.z[0], rec, [] {});
  RC_ASSERT(a.reweights() == b.reweights());
  RC_ASSERT(a.reweights() >= 2);
  // Invariance is GLS's with independent moments: where Omega is (nearly) singular the
  // diagonal loading, which is not coordinate-free, decides the dependent directions.
  const double cond = std::max(a.weights().omega_condition, b.weights().omega_condition);
  RC_CLASSIFY(!(cond <= 1e6), "discarded: cond(Omega) > 1e6");
  RC_PRE(cond <= 1e6);
  require_close("theta_latest in both coordinates", a.estimate().theta_latest,
                b.estimate().theta_latest,
                relative_tolerance(a.estimate().theta_latest, kInvariance),
                "1e-4 relative (coordinate-dependent rounding, amplified)");
}

// (A3) applied to the exact autocovariances (A2) of the fixed filter's innovations under the
// case's noise returns theta.
RC_GTEST_PROP(AlsProperty, ExactMomentsReturnTheta, ()) {
  const LtiCase c = conditioned_case(5);
  AlsOptions o;
  o.lags = *rc::gen::inRange(1, 8);
  const DynamicModel model = c.model();
  const Als est(model, c.theta, o);
  const AlsModel& am = est.als_model_data();
  const VectorX exact = am.constant + am.design * c.theta;
  require_close("theta from the exact innovation autocovariances", c.theta,
                est.theta_from_moments(exact), relative_tolerance(c.theta),
                "1e-6 relative (rounding)");
}

// The estimate in force always makes Q(theta) PSD (the constrained solve when the
// least-squares one does not), in any coordinates the unconstrained estimate is the same.
RC_GTEST_PROP(AlsProperty, InForceEstimateIsPsdAndCoordinateFree, ()) {
  const auto [c, T, model, rec] = two_coordinates_case(30, 120);
  AlsOptions o;
  o.lags = 3;
  o.solve_every = 10;
  Als a(model, c.theta, o), b(transformed(c, T), c.theta, o);
  // The start is ALS's one coordinate-dependent step (the minimum-norm state reproducing z_0,
  // forgotten by the stable filter only slowly): from z_0 = 0 both start at 0.
  // (A structured binding is captured by an init-capture: C++20 allows it directly, clang 14 not.)
  feed_both(a, b, VectorX::Zero(rec.z[0].size()), rec, [&a, &m = model] {
    RC_ASSERT(admissible_theta(m, a.estimate().theta, Admissibility::PsdCovariance));
  });
  RC_CLASSIFY(a.constrained_solves() > 0, "constrained solve used");
  require_close("unconstrained ALS estimate in both coordinates", a.unconstrained_theta(),
                b.unconstrained_theta(), relative_tolerance(a.unconstrained_theta(), kInvariance),
                "1e-4 relative (coordinate-dependent rounding, amplified)");
}

// Sage-Husa's Q_k stays symmetric; every step is either an update (a sample) or counted as
// prediction-only; the estimate in force is admissible and equals the raw value whenever that
// was admissible; the raw value is the basis fit of Q_k (reported, never repaired).
RC_GTEST_PROP(SageHusaProperty, BookkeepingIsExact, ()) {
  const auto [c, model, rec] = recorded_case(20, 200);
  const int n = c.system.n, m = c.system.m;
  SageHusaOptions o;
  o.fading = *rc::gen::element(0.9, 0.99, 0.999);
  SageHusa est(model, c.theta, MatrixX::Zero(n, m), MatrixX::Identity(n, n), o);
  const NoiseBasisProjection basis(model);
  est.start(rec.z[0]);
  std::int64_t refused = 0;
  for (std::size_t k = 1; k < rec.z.size(); ++k) {
    const std::int64_t before = est.estimate().samples;
    est.update(rec.u[k - 1], rec.z[k]);
    const NoiseEstimate& e = est.estimate();
    RC_ASSERT(est.Q_estimate() == est.Q_estimate().transpose());
    RC_ASSERT(e.samples + est.filter_failures() == static_cast<std::int64_t>(k));
    RC_ASSERT(admissible_theta(model, e.theta, Admissibility::PositiveParameters));
    if (e.samples == before) continue;  // prediction only
    if (e.admissible) {
      RC_ASSERT(e.theta == e.theta_latest);
    } else {
      ++refused;
    }
    RC_ASSERT(e.inadmissible_steps == refused);
    RC_ASSERT(e.theta_latest == basis.theta(est.Q_estimate()));
  }
  RC_CLASSIFY(est.indefinite_steps() > 0, "Q_k indefinite at some step");
}

// VB's covariances stay what they must be: P symmetric PSD (Joseph form), its R estimate
// symmetric positive definite (a sum of the PD prior scale and PSD terms), and theta_latest
// the basis fit of the running mean of Qhat_k.
RC_GTEST_PROP(VbProperty, CovariancesStayPsdAndThetaIsTheFitOfTheMeanQ, ()) {
  const auto [c, model, rec] = recorded_case(5, 100);
  const int n = c.system.n, m = c.system.m;
  VbOptions o;
  o.tau = *rc::gen::element(0.5, 3.0, 30.0);
  o.iterations = *rc::gen::inRange(1, 12);
  Vb est(model, c.theta, MatrixX::Zero(n, m), MatrixX::Identity(n, n), o);
  const NoiseBasisProjection basis(model);
  est.start(rec.z[0]);
  for (std::size_t k = 1; k < rec.z.size(); ++k) {
    est.update(rec.u[k - 1], rec.z[k]);
    RC_ASSERT(est.P() == est.P().transpose());
    RC_ASSERT(min_eigenvalue(est.P()) >= -1e-12 * est.P().cwiseAbs().maxCoeff());
    const MatrixX& R = est.estimate().R;
    RC_ASSERT(R == R.transpose());
    RC_ASSERT(min_eigenvalue(R) > 0.0);
    RC_ASSERT(est.estimate().theta_latest == basis.theta(est.Q_mean()));
  }
  RC_ASSERT(est.filter_failures() == 0);
}

}  // namespace
}  // namespace cmkf::property
