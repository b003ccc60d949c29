#include "cmkf/seed_ml_estimator.hpp"

#include <algorithm>
#include <cmath>

namespace cmkf {

namespace seed {

namespace {

using ml_detail::sym;

Covariance<3> to_matrix(const double* s) {
  Covariance<3> m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m(i, j) = s[sym(i, j)];
  return m;
}

void from_matrix(const Covariance<3>& m, double* s) {
  for (int i = 0; i < 3; ++i)
    for (int j = i; j < 3; ++j) s[sym(i, j)] = 0.5 * (m(i, j) + m(j, i));
}

Matrix<kStates, kMeasurements> fix_to_state() {
  Matrix<kStates, kMeasurements> G = Matrix<kStates, kMeasurements>::Zero();
  G(0, 0) = G(1, 1) = G(3, 2) = G(4, 3) = 1.0;
  return G;
}

}  // namespace

MlEstimator<kStates, kMeasurements, kInputs> make_ml_estimator(const FilterParameters& p,
                                                               const VectorX& theta0,
                                                               const MlEstimatorOptions& options) {
  const InitialState init = initial_state_from_fix(p, Vector<4>::Zero());
  return MlEstimator<kStates, kMeasurements, kInputs>(make_model(p), theta0, fix_to_state(), init.P,
                                                      options);
}

MlAxisEstimator::MlAxisEstimator(const AxisModel& model, double theta0, const Covariance<3>& P0,
                                 const MlEstimatorOptions& options)
    : opt_(options) {
  detail::validate(options);
  MeasurementMatrix<2, 3> H;
  H << 1, 0, 0, 0, 1, 0;
  CMKF_ENSURE(model.H() == H, "the per-axis path needs H = [I_2 0]");
  CMKF_ENSURE(std::isfinite(theta0) && theta0 > 0.0, "initial theta must be positive, got {}",
              theta0);
  CMKF_ENSURE(P0.allFinite(), "P0 has a non-finite entry");
  detail::ensure_symmetric_psd(P0, "P0", false);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) m_.f[3 * i + j] = model.F()(i, j);
    m_.b[i] = model.B()(i, 0);
  }
  from_matrix(model.Q0(), m_.q0);
  from_matrix(model.Phi()[0], m_.phi);
  from_matrix(P0, p0_);
  m_.r00 = model.R()(0, 0);
  m_.r01 = 0.5 * (model.R()(0, 1) + model.R()(1, 0));
  m_.r11 = model.R()(1, 1);
  sc_.theta = sc_.theta_used = theta0;
  bounds_.lo = theta0 * det::exp(-opt_.log_bound);
  bounds_.hi = theta0 * det::exp(opt_.log_bound);
  sc_.Ru = opt_.prior_information;
  sc_.forget = opt_.forgetting_initial;
  bounds_.step_lo = det::expm1(-opt_.max_step);
  bounds_.step_hi = det::expm1(opt_.max_step);
  if (opt_.conservative_sigmas != 0.0)
    sc_.theta_used = ml_conservative_value(opt_.conservative_sigmas, sc_.theta, sc_.Ru);
  std::copy(p0_, p0_ + 6, s_.p);
}

void MlAxisEstimator::restart(double z_r, double z_v) { ml_axis_restart(s_, p0_, z_r, z_v); }

void MlAxisEstimator::start(double z_r, double z_v) {
  CMKF_ENSURE(!started_, "start() called twice");
  CMKF_ENSURE(std::isfinite(z_r) && std::isfinite(z_v), "fix must be finite");
  restart(z_r, z_v);
  started_ = true;
}

Covariance<3> MlAxisEstimator::P() const { return to_matrix(s_.p); }
Covariance<3> MlAxisEstimator::covariance_sensitivity() const { return to_matrix(s_.dp); }

void ml_gauss_newton(const MlEstimatorOptions& o, const MlAxisBounds& b, double g, double J,
                     MlAxisScalars& s) {
  ++s.samples;
  if (!ml_gauss_newton_step(o, b, g, J, s.theta, s.Ru, s.forget, s.score,
                            [](double x) { return det::exp(x); }))
    ++s.refused;
  s.theta_used = s.theta;
  if (o.conservative_sigmas != 0.0)
    s.theta_used = ml_conservative_value(o.conservative_sigmas, s.theta, s.Ru);
}

void MlAxisEstimator::update(double u, double z_r, double z_v) {
  CMKF_ENSURE(started_, "update() before start()");
  CMKF_ENSURE(std::isfinite(u) && std::isfinite(z_r) && std::isfinite(z_v),
              "input and fix must be finite");
  const MlAxisStepResult<double> r = ml_axis_step(m_, s_, sc_.theta, u, z_r, z_v);
  if (opt_.track_log_likelihood) loglik_ += -0.5 * (std::log(r.det) + r.quad);
  ml_gauss_newton(opt_, bounds_, r.g, r.J, sc_);
  if (const double bad = ml_axis_nonfinite(s_); bad != bad) {
    restart(z_r, z_v);  // the internal filter overflowed (adversarial data): start it again
    ++sc_.restarts;
  }
}

void MlAxisEstimator::skip(double u) {
  CMKF_ENSURE(started_, "skip() before start()");
  CMKF_ENSURE(std::isfinite(u), "input must be finite");
  // The internal filter predicts at theta_hat, as update's (S1) does.
  ml_axis_skip(m_, s_, sc_.theta, u);
  const double bad = ml_axis_nonfinite(s_);
  CMKF_ENSURE(bad == bad,
              "the internal filter overflowed while predicting over a missing measurement");
}

namespace {

MlAxisEstimator make_axis(const FilterParameters& p, const VectorX& theta0, int a,
                          const MlEstimatorOptions& options) {
  validate(p);
  CMKF_ENSURE(theta0.size() == 2, "the seed model has 2 parameters, theta0 has {}", theta0.size());
  const auto i = static_cast<std::size_t>(a);
  const AxisModel m = make_axis_model(p.dt, p.tau[i], p.sigma_ss[i], p.R_diag[2 * i],
                                      p.R_diag[2 * i + 1], p.qa_form);
  Covariance<3> P0 = Covariance<3>::Zero();
  P0.diagonal() << p.R_diag[2 * i], p.R_diag[2 * i + 1], p.sigma_ss[i] * p.sigma_ss[i];
  return MlAxisEstimator(m, theta0(a), P0, options);
}

}  // namespace

SeedMlEstimator::SeedMlEstimator(const FilterParameters& p, const VectorX& theta0,
                                 const MlEstimatorOptions& options)
    : axes_{make_axis(p, theta0, 0, options), make_axis(p, theta0, 1, options)} {
  est_.theta = VectorX(2);
  est_.theta_latest = VectorX(2);
  est_.theta_sd = VectorX(2);
  publish();
}

void SeedMlEstimator::start(const Vector<4>& z0) {
  axes_[0].start(z0(0), z0(1));
  axes_[1].start(z0(2), z0(3));
}

void SeedMlEstimator::update(const Vector<2>& u_prev, const Vector<4>& z) {
  axes_[0].update(u_prev(0), z(0), z(1));
  axes_[1].update(u_prev(1), z(2), z(3));
  publish();
}

void SeedMlEstimator::skip(const Vector<2>& u_prev) {
  axes_[0].skip(u_prev(0));
  axes_[1].skip(u_prev(1));
  publish();
}

void SeedMlEstimator::publish() {
  for (int a = 0; a < 2; ++a) {
    const MlAxisEstimator& e = axes_[static_cast<std::size_t>(a)];
    est_.theta(a) = e.theta();
    est_.theta_latest(a) = e.theta_hat();
    est_.theta_sd(a) = e.sd_log();
  }
  est_.samples = axes_[0].samples();
  est_.admissible = est_.samples > 0;
  est_.inadmissible_steps = axes_[0].refused() + axes_[1].refused();
}

}  // namespace seed

}  // namespace cmkf
