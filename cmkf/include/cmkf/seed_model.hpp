#pragma once
/// @file seed_model.hpp
/// The seed's two-axis planar accelerometer model, state [r_x v_x b_x r_y v_y b_y], input the
/// measured delta-v [dv_x dv_y], fixes [r_x v_x r_y v_y]. Both axes identical in form and
/// decoupled; theta = (S_vx, S_vy).
/// @note docs/math.md, "The seed model and the Q_a correction"; paper eqs. (6), (7), (8), (17).
#include <array>

#include "cmkf/lti_model.hpp"
#include "cmkf/seed_sizes.hpp"

namespace cmkf::seed {

using Model = LtiModel<kStates, kMeasurements, kInputs>;
using AxisModel = LtiModel<kAxisStates, kAxisMeasurements, kAxisInputs>;

/// Which (1,1) entry the Q_a basis uses.
enum class QaForm {
  Note,   ///< S_v T^3/4: sensor noise on the measured increment (docs/math.md; default)
  Paper,  ///< S_v T^3/3: the seed's printed value (white noise on the true acceleration)
};

/// The filter's knowledge: everything but S_v, which is estimated.
struct FilterParameters {
  double dt = 0.1;                                       ///< T, s
  std::array<double, 2> tau{3600.0, 3600.0};             ///< bias time constants, s
  std::array<double, 2> sigma_ss{1e-3, 1e-3};            ///< steady-state bias std, m/s^2
  std::array<double, 4> R_diag{1e-8, 1e-6, 1e-8, 1e-6};  ///< fix noise variances
  QaForm qa_form = QaForm::Note;
};

/// @pre dt > 0, tau > 0, sigma_ss > 0, R_diag > 0, all finite. @throws cmkf::Error.
void validate(const FilterParameters& p);

/// Q_b = (1 - exp(-2T/tau)) sigma_ss^2. @note Paper eq. (7).
double bias_noise_variance(double dt, double tau, double sigma_ss);

/// Per-axis Q_a basis: [T^3/4 T^2/2 0; T^2/2 T 0; 0 0 0] (Note) or T^3/3 (Paper).
/// @note docs/math.md, "The seed model and the Q_a correction".
Covariance<3> qa_axis_basis(double dt, QaForm form);

/// Filter transition Fh per axis: [1 T -T^2/2; 0 1 -T; 0 0 phi]. @note Paper eq. (17).
Transition<3> filter_axis_transition(double dt, double tau);
/// Truth transition F per axis: [1 T 0; 0 1 0; 0 0 phi] = expm(A T). @note Paper eq. (6).
Transition<3> truth_axis_transition(double dt, double tau);

/// One axis' filter model (states [r v b], fixes [r v], input dv), theta = S_v of that axis.
AxisModel make_axis_model(double dt, double tau, double sigma_ss, double R_r, double R_v,
                          QaForm form);
/// The two-axis filter model (blkdiag of the axes), theta = (S_vx, S_vy).
Model make_model(const FilterParameters& p);

/// Initial filter state and covariance from the first fix z_0: position and velocity from
/// the fix (covariance R), bias zero with its stationary variance sigma_ss^2. The filter needs
/// nothing from the truth.
struct InitialState {
  Vector<6> x;
  Covariance<6> P;
};
InitialState initial_state_from_fix(const FilterParameters& p, const Vector<4>& z0);

}  // namespace cmkf::seed
