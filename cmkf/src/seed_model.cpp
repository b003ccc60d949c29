#include "cmkf/seed_model.hpp"

#include <cmath>

#include "cmkf/det_math.hpp"

namespace cmkf::seed {

void validate(const FilterParameters& p) {
  CMKF_ENSURE(std::isfinite(p.dt) && p.dt > 0.0, "dt must be positive and finite, got {}", p.dt);
  for (int a = 0; a < 2; ++a) {
    const auto i = static_cast<std::size_t>(a);
    CMKF_ENSURE(std::isfinite(p.tau[i]) && p.tau[i] > 0.0, "tau[{}] must be positive, got {}", a,
                p.tau[i]);
    CMKF_ENSURE(std::isfinite(p.sigma_ss[i]) && p.sigma_ss[i] > 0.0,
                "sigma_ss[{}] must be positive, got {}", a, p.sigma_ss[i]);
  }
  for (std::size_t i = 0; i < 4; ++i)
    CMKF_ENSURE(std::isfinite(p.R_diag[i]) && p.R_diag[i] > 0.0,
                "R_diag[{}] must be positive (R positive definite), got {}", i, p.R_diag[i]);
}

double bias_noise_variance(double dt, double tau, double sigma_ss) {
  CMKF_ENSURE(dt > 0.0 && tau > 0.0, "dt and tau must be positive, got {} and {}", dt, tau);
  // -expm1 avoids the cancellation of 1 - exp(-2T/tau) when T << tau (5.6e-5 for the seed).
  return -det::expm1(-2.0 * dt / tau) * sigma_ss * sigma_ss;
}

Covariance<3> qa_axis_basis(double dt, QaForm form) {
  const double T = dt;
  const double c11 = form == QaForm::Note ? T * T * T / 4.0 : T * T * T / 3.0;
  Covariance<3> q;
  q << c11, T * T / 2.0, 0.0,  //
      T * T / 2.0, T, 0.0,     //
      0.0, 0.0, 0.0;
  return q;
}

Transition<3> filter_axis_transition(double dt, double tau) {
  const double T = dt;
  Transition<3> f;
  f << 1.0, T, -T * T / 2.0,  //
      0.0, 1.0, -T,           //
      0.0, 0.0, det::exp(-T / tau);
  return f;
}

Transition<3> truth_axis_transition(double dt, double tau) {
  Transition<3> f;
  f << 1.0, dt, 0.0,  //
      0.0, 1.0, 0.0,  //
      0.0, 0.0, det::exp(-dt / tau);
  return f;
}

namespace {
InputMatrix<3, 1> axis_input(double dt) { return InputMatrix<3, 1>(dt / 2.0, 1.0, 0.0); }
}  // namespace

AxisModel make_axis_model(double dt, double tau, double sigma_ss, double R_r, double R_v,
                          QaForm form) {
  Covariance<3> Q0 = Covariance<3>::Zero();
  Q0(2, 2) = bias_noise_variance(dt, tau, sigma_ss);
  MeasurementMatrix<2, 3> H;
  H << 1, 0, 0, 0, 1, 0;
  return AxisModel(filter_axis_transition(dt, tau), axis_input(dt), H, Q0,
                   {qa_axis_basis(dt, form)}, Vector<2>(R_r, R_v).asDiagonal());
}

Model make_model(const FilterParameters& p) {
  validate(p);
  Transition<6> F = Transition<6>::Zero();
  InputMatrix<6, 2> B = InputMatrix<6, 2>::Zero();
  MeasurementMatrix<4, 6> H = MeasurementMatrix<4, 6>::Zero();
  Covariance<6> Q0 = Covariance<6>::Zero();
  std::vector<Covariance<6>> Phi(2, Covariance<6>::Zero());
  Covariance<4> R = Covariance<4>::Zero();
  for (int a = 0; a < 2; ++a) {
    const auto i = static_cast<std::size_t>(a);
    const AxisModel axis = make_axis_model(p.dt, p.tau[i], p.sigma_ss[i], p.R_diag[2 * i],
                                           p.R_diag[2 * i + 1], p.qa_form);
    F.block<3, 3>(3 * a, 3 * a) = axis.F();
    B.block<3, 1>(3 * a, a) = axis.B();
    H.block<2, 3>(2 * a, 3 * a) = axis.H();
    Q0.block<3, 3>(3 * a, 3 * a) = axis.Q0();
    Phi[i].block<3, 3>(3 * a, 3 * a) = axis.Phi()[0];
    R.block<2, 2>(2 * a, 2 * a) = axis.R();
  }
  return Model(F, B, H, Q0, std::move(Phi), R);
}

InitialState initial_state_from_fix(const FilterParameters& p, const Vector<4>& z0) {
  validate(p);
  CMKF_ENSURE(z0.allFinite(), "first fix must be finite");
  InitialState s;
  s.x << z0(0), z0(1), 0.0, z0(2), z0(3), 0.0;
  s.P = Covariance<6>::Zero();
  s.P.diagonal() << p.R_diag[0], p.R_diag[1], p.sigma_ss[0] * p.sigma_ss[0], p.R_diag[2],
      p.R_diag[3], p.sigma_ss[1] * p.sigma_ss[1];
  return s;
}

}  // namespace cmkf::seed
