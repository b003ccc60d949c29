#include "cmkf/ml_estimator.hpp"

#include <algorithm>
#include <cmath>

namespace cmkf {

namespace detail {

void validate(const MlEstimatorOptions& o) {
  CMKF_ENSURE(std::isfinite(o.prior_information) && o.prior_information > 0.0,
              "prior_information must be positive and finite, got {}", o.prior_information);
  CMKF_ENSURE(std::isfinite(o.max_step) && o.max_step > 0.0 && o.max_step <= 5.0,
              "max_step must be in (0, 5], got {}", o.max_step);
  CMKF_ENSURE(std::isfinite(o.log_bound) && o.log_bound > 0.0 && o.log_bound <= 300.0,
              "log_bound must be in (0, 300], got {}", o.log_bound);
  CMKF_ENSURE(std::isfinite(o.forgetting_initial) && o.forgetting_initial >= 0.0 &&
                  o.forgetting_initial < 1.0,
              "forgetting_initial must be in [0, 1), got {}", o.forgetting_initial);
  CMKF_ENSURE(
      std::isfinite(o.forgetting_rate) && o.forgetting_rate >= 0.0 && o.forgetting_rate < 1.0,
      "forgetting_rate must be in [0, 1), got {}", o.forgetting_rate);
  CMKF_ENSURE(std::isfinite(o.conservative_sigmas) && std::abs(o.conservative_sigmas) <= 10.0,
              "conservative_sigmas must be in [-10, 10], got {}", o.conservative_sigmas);
}

}  // namespace detail

namespace seed {

namespace {

// Symmetric 3x3 storage [00 01 02 11 12 22]; index of (i, j).
constexpr int sym(int i, int j) {
  const int a = i < j ? i : j, b = i < j ? j : i;
  return a == 0 ? b : (a == 1 ? 2 + b : 5);
}

// out = F P F^T (upper triangle) for row-major F and symmetric P.
inline void fpft(const double* f, const double* p, double* out) {
  double a[9];  // A = F P
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      a[3 * i + j] =
          f[3 * i] * p[sym(0, j)] + f[3 * i + 1] * p[sym(1, j)] + f[3 * i + 2] * p[sym(2, j)];
  for (int i = 0; i < 3; ++i)
    for (int j = i; j < 3; ++j)
      out[sym(i, j)] =
          a[3 * i] * f[3 * j] + a[3 * i + 1] * f[3 * j + 1] + a[3 * i + 2] * f[3 * j + 2];
}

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
    for (int j = 0; j < 3; ++j) f_[3 * i + j] = model.F()(i, j);
    b_[i] = model.B()(i, 0);
  }
  from_matrix(model.Q0(), q0_);
  from_matrix(model.Phi()[0], phi_);
  from_matrix(P0, p0_);
  r00_ = model.R()(0, 0);
  r01_ = 0.5 * (model.R()(0, 1) + model.R()(1, 0));
  r11_ = model.R()(1, 1);
  theta_ = theta_used_ = theta0;
  lo_ = theta0 * det::exp(-opt_.log_bound);
  hi_ = theta0 * det::exp(opt_.log_bound);
  Ru_ = opt_.prior_information;
  forget_ = opt_.forgetting_initial;
  step_lo_ = det::expm1(-opt_.max_step);
  step_hi_ = det::expm1(opt_.max_step);
  if (opt_.conservative_sigmas != 0.0)
    theta_used_ = theta_ * det::exp(opt_.conservative_sigmas * sd_log());
  std::copy(p0_, p0_ + 6, p_);
}

void MlAxisEstimator::restart(double z_r, double z_v) {
  x_[0] = z_r;
  x_[1] = z_v;
  x_[2] = 0.0;
  std::copy(p0_, p0_ + 6, p_);
  std::fill(dx_, dx_ + 3, 0.0);
  std::fill(dp_, dp_ + 6, 0.0);
}

void MlAxisEstimator::start(double z_r, double z_v) {
  CMKF_ENSURE(!started_, "start() called twice");
  CMKF_ENSURE(std::isfinite(z_r) && std::isfinite(z_v), "fix must be finite");
  restart(z_r, z_v);
  started_ = true;
}

Covariance<3> MlAxisEstimator::P() const { return to_matrix(p_); }
Covariance<3> MlAxisEstimator::covariance_sensitivity() const { return to_matrix(dp_); }

void MlAxisEstimator::update(double u, double z_r, double z_v) {
  CMKF_ENSURE(started_, "update() before start()");
  CMKF_ENSURE(std::isfinite(u) && std::isfinite(z_r) && std::isfinite(z_v),
              "input and fix must be finite");
  const double* f = f_;
  // (S1): prediction at theta_{k-1} and the sensitivities.
  double xp[3], dxp[3], pp[6], dpp[6];
  for (int i = 0; i < 3; ++i) {
    xp[i] = f[3 * i] * x_[0] + f[3 * i + 1] * x_[1] + f[3 * i + 2] * x_[2] + b_[i] * u;
    dxp[i] = f[3 * i] * dx_[0] + f[3 * i + 1] * dx_[1] + f[3 * i + 2] * dx_[2];
  }
  fpft(f, p_, pp);
  fpft(f, dp_, dpp);
  for (int s = 0; s < 6; ++s) {
    pp[s] += q0_[s] + theta_ * phi_[s];
    dpp[s] += phi_[s];
  }
  // (S2): innovation, S = P-_(0:2,0:2) + R, and their sensitivities.
  const double S00 = pp[0] + r00_, S01 = pp[1] + r01_, S11 = pp[3] + r11_;
  const double dS00 = dpp[0], dS01 = dpp[1], dS11 = dpp[3];
  const double nu0 = z_r - xp[0], nu1 = z_v - xp[1];
  const double dn0 = -dxp[0], dn1 = -dxp[1];
  const double det = S00 * S11 - S01 * S01;
  const double id = 1.0 / det;
  const double Si00 = S11 * id, Si01 = -S01 * id, Si11 = S00 * id;
  const double a0 = Si00 * nu0 + Si01 * nu1, a1 = Si01 * nu0 + Si11 * nu1;  // S^-1 nu
  const double c0 = Si00 * dn0 + Si01 * dn1, c1 = Si01 * dn0 + Si11 * dn1;  // S^-1 dnu
  const double M00 = Si00 * dS00 + Si01 * dS01, M01 = Si00 * dS01 + Si01 * dS11;
  const double M10 = Si01 * dS00 + Si11 * dS01, M11 = Si01 * dS01 + Si11 * dS11;
  // (G) and (J).
  const double adSa = a0 * (dS00 * a0 + dS01 * a1) + a1 * (dS01 * a0 + dS11 * a1);
  const double g = -0.5 * ((M00 + M11) - adSa) - (dn0 * a0 + dn1 * a1);
  const double J = (dn0 * c0 + dn1 * c1) + 0.5 * (M00 * M00 + M01 * M10 + M10 * M01 + M11 * M11);
  if (opt_.track_log_likelihood) loglik_ += -0.5 * (std::log(det) + (nu0 * a0 + nu1 * a1));
  // Measurement update at theta_{k-1}: K = W S^-1 with W = P- H^T, and (S3)-(S5).
  const double W[3][2] = {{pp[0], pp[1]}, {pp[1], pp[3]}, {pp[2], pp[4]}};
  const double dW[3][2] = {{dpp[0], dpp[1]}, {dpp[1], dpp[3]}, {dpp[2], dpp[4]}};
  double K[3][2], KD[3][2];
  for (int i = 0; i < 3; ++i) {
    K[i][0] = W[i][0] * Si00 + W[i][1] * Si01;
    K[i][1] = W[i][0] * Si01 + W[i][1] * Si11;
    KD[i][0] = K[i][0] * dS00 + K[i][1] * dS01;  // K dS
    KD[i][1] = K[i][0] * dS01 + K[i][1] * dS11;
    const double e0 = dW[i][0] - KD[i][0], e1 = dW[i][1] - KD[i][1];
    const double dK0 = e0 * Si00 + e1 * Si01, dK1 = e0 * Si01 + e1 * Si11;
    x_[i] = xp[i] + (K[i][0] * nu0 + K[i][1] * nu1);
    dx_[i] = dxp[i] + (dK0 * nu0 + dK1 * nu1) + (K[i][0] * dn0 + K[i][1] * dn1);
  }
  // P = P- - K W^T; dP = dP- - K dW^T - dW K^T + K dS K^T = (I - KH) dP- (I - KH)^T.
  for (int i = 0; i < 3; ++i)
    for (int j = i; j < 3; ++j) {
      const int s = sym(i, j);
      p_[s] = pp[s] - (K[i][0] * W[j][0] + K[i][1] * W[j][1]);
      dp_[s] = dpp[s] - (K[i][0] * dW[j][0] + K[i][1] * dW[j][1]) -
               (dW[i][0] * K[j][0] + dW[i][1] * K[j][1]) +
               (KD[i][0] * K[j][0] + KD[i][1] * K[j][1]);
    }
  ++samples_;
  if (std::isfinite(g) && std::isfinite(J)) {
    score_ += g;
    // (GN) with the trust region in u = log theta.
    const double lambda = 1.0 - forget_;
    forget_ *= opt_.forgetting_rate;
    Ru_ = lambda * Ru_ + theta_ * J * theta_;
    if (opt_.adapt) {
      const double r = theta_ * g / Ru_;
      if (opt_.step_space == MlStepSpace::Log) {
        theta_ =
            std::clamp(theta_ * det::exp(std::clamp(r, -opt_.max_step, opt_.max_step)), lo_, hi_);
      } else {
        theta_ = std::clamp(theta_ * (1.0 + std::clamp(r, step_lo_, step_hi_)), lo_, hi_);
      }
    }
  } else {
    ++refused_;
  }
  theta_used_ = theta_;
  if (opt_.conservative_sigmas != 0.0)
    theta_used_ = theta_ * det::exp(opt_.conservative_sigmas * sd_log());
  bool finite = true;
  for (int i = 0; i < 3; ++i) finite = finite && std::isfinite(x_[i]) && std::isfinite(dx_[i]);
  for (int s = 0; s < 6; ++s) finite = finite && std::isfinite(p_[s]) && std::isfinite(dp_[s]);
  if (!finite) {
    restart(z_r, z_v);  // the internal filter overflowed (adversarial data): start it again
    ++restarts_;
  }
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
