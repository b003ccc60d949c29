#pragma once
// Hand-written model specs for the generic kernel's tests and benchmark (no file parser):
// a 2-state constant-velocity tracker with a known sine input, and the seed's 6-state model
// with the seed's revolving-table truth (what models/seed-planar.toml describes).
#include <cmath>
#include <memory>
#include <numbers>
#include <string>

#include "cmkf/montecarlo/model_spec.hpp"
#include "cmkf/montecarlo/scenario.hpp"
#include "cmkf/seed_model.hpp"

namespace cmkf::mc::testing {

/// x = [position, velocity], u = acceleration (sine), z = position every `measure_every`
/// steps; Q = q [dt^3/3 dt^2/2; dt^2/2 dt] (white acceleration), theta = q.
inline ModelSpec tracker_spec(double dt, int measure_every, double q_true, double q0, double r,
                              double r_filter) {
  ModelSpec m;
  m.source = "<test>";
  m.name = "tracker";
  m.states = {"p", "v"};
  m.state_units = {"m", "m/s"};
  m.inputs = {"a"};
  m.measurements = {"p"};
  m.parameters = {"q"};
  m.dt = dt;
  m.measure_every = measure_every;
  Eigen::MatrixXd F(2, 2), B(2, 1), H(1, 2), Phi(2, 2), R(1, 1);
  F << 1.0, dt, 0.0, 1.0;
  B << 0.5 * dt * dt, dt;
  H << 1.0, 0.0;
  Phi << dt * dt * dt / 3.0, dt * dt / 2.0, dt * dt / 2.0, dt;
  R << r;
  const Eigen::MatrixXd Q0 = Eigen::MatrixXd::Zero(2, 2);
  m.truth = io::ModelMatrices{F, B, H, Q0, R, {Phi}, Eigen::VectorXd::Constant(1, q_true)};
  Eigen::MatrixXd Rf(1, 1);
  Rf << r_filter;
  m.filter = io::ModelMatrices{F, B, H, Q0, Rf, {Phi}, Eigen::VectorXd::Constant(1, q0)};
  m.x0 = Eigen::Vector2d(10.0, -1.0);
  m.P0 = Eigen::Vector2d(4.0, 0.25).asDiagonal();
  m.filter_x0 = m.x0;
  m.filter_P0 = m.P0;
  m.input.kind = InputSequence::Kind::Sine;
  m.input.inputs = 1;
  m.input.offset = {0.0};
  m.input.amplitude = {0.3};
  m.input.period = {7.0};
  m.input.phase = {0.25};
  return m;
}

/// The seed model as a model file would give it: filter = seed::make_model(filter
/// parameters), theta0 = S_v0; truth = the same form with the truth's tau/sigma_ss/R_diag
/// (the corrected Q_a, docs/math.md) and theta = S_v; the data from seed::TruthSimulator
/// (SeedPlanar).
inline ModelSpec seed_planar_spec(const Scenario& s) {
  ModelSpec m;
  m.source = "<test>";
  m.name = "seed-planar";
  m.states = {"r_x", "v_x", "b_x", "r_y", "v_y", "b_y"};
  m.state_units = {"m", "m/s", "m/s^2", "m", "m/s", "m/s^2"};
  m.inputs = {"dv_x", "dv_y"};
  m.measurements = {"r_x", "v_x", "r_y", "v_y"};
  m.parameters = {"S_v_x", "S_v_y"};
  m.dt = s.dt;
  m.measure_every = 1;
  const auto side = [](const seed::Model& model, double t0, double t1) {
    return io::ModelMatrices{model.F(), model.B(),  model.H(),
                             model.Q0(), model.R(), {model.Phi()[0], model.Phi()[1]},
                             Eigen::Vector2d(t0, t1)};
  };
  m.filter = side(seed::make_model(s.filter_parameters()), s.filter.S_v0[0], s.filter.S_v0[1]);
  seed::FilterParameters tp = s.filter_parameters();
  tp.tau = s.truth.tau;
  tp.sigma_ss = s.truth.sigma_ss;
  tp.R_diag = s.truth.R_diag;
  tp.qa_form = seed::QaForm::Note;
  m.truth = side(seed::make_model(tp), s.truth.S_v[0], s.truth.S_v[1]);
  const double radius = s.truth.profile.radius;
  const double omega = 2.0 * std::numbers::pi / s.truth.profile.period;
  Eigen::VectorXd x0(6);
  x0 << radius, 0.0, 0.0, 0.0, radius * omega, 0.0;
  Eigen::VectorXd p0(6);
  p0 << 1e-4, 1e-4, s.filter.sigma_ss[0] * s.filter.sigma_ss[0], 1e-4, 1e-4,
      s.filter.sigma_ss[1] * s.filter.sigma_ss[1];
  m.x0 = x0;
  m.P0 = p0.asDiagonal();
  m.filter_x0 = x0;
  m.filter_P0 = m.P0;
  m.input.kind = InputSequence::Kind::Zero;
  m.input.inputs = 2;
  m.truth_source = TruthSource::SeedPlanar;
  m.seed_truth = s.truth;
  m.raw_extra = {"acc_err_x", "acc_err_y"};
  return m;
}

/// A scenario running `spec` (dt and duration as given; campaign keys defaulted).
inline Scenario model_scenario(ModelSpec spec, double duration, const std::string& estimator) {
  Scenario s;
  s.source = "<test>";
  s.dt = spec.dt;
  s.duration = duration;
  s.truth.dt = spec.dt;
  s.filter.estimator = estimator;
  s.filter.estimators = {estimator};
  s.campaign.checkpoints.clear();
  for (double c : default_checkpoints())
    if (c <= duration) s.campaign.checkpoints.push_back(c);
  if (s.campaign.checkpoints.empty() || s.campaign.checkpoints.back() < duration)
    s.campaign.checkpoints.push_back(duration);
  s.campaign.chunk_runs = 4;
  s.model = std::make_shared<const ModelSpec>(std::move(spec));
  return s;
}

}  // namespace cmkf::mc::testing
