#include "seed_kernel.hpp"

#include <cmath>
#include <memory>
#include <numbers>

#include "cmkf/adaptive_filter.hpp"
#include "cmkf/covariance_matching.hpp"
#include "cmkf/det_math.hpp"
#include "cmkf/error.hpp"
#include "cmkf/ml_estimator.hpp"
#include "cmkf/montecarlo/campaign.hpp"
#include "cmkf/seed_ml_estimator.hpp"
#include "cmkf/seed_model.hpp"
#include "cmkf/simulator.hpp"

namespace cmkf::mc {

namespace detail {

namespace {

d2 pair_of(const seed::AxisModel& x, const seed::AxisModel& y, auto&& get) {
  return lanes(get(x), get(y));
}

}  // namespace

io::CampaignLayout seed_layout() {
  io::CampaignLayout l;
  l.states = {"r_x", "v_x", "b_x", "r_y", "v_y", "b_y"};
  l.measurements = {"r_x", "v_x", "r_y", "v_y"};
  l.parameters = {"S_v_x", "S_v_y"};
  l.raw_extra = {"acc_err_x", "acc_err_y"};
  return l;
}

namespace {

io::ModelMatrices matrices(const seed::Model& m, const std::array<double, 2>& theta) {
  io::ModelMatrices out;
  out.F = m.F();
  out.B = m.B();
  out.H = m.H();
  out.Q0 = m.Q0();
  for (const auto& p : m.Phi()) out.Phi.emplace_back(p);
  out.R = m.R();
  out.theta = Eigen::Vector2d(theta[0], theta[1]);
  return out;
}

}  // namespace

void seed_model_matrices(const Scenario& s, io::ModelMatrices& truth, io::ModelMatrices& filter) {
  const seed::FilterParameters fp = s.filter_parameters();
  filter = matrices(seed::make_model(fp), s.filter.S_v0);
  seed::FilterParameters tp = fp;
  tp.tau = s.truth.tau;
  tp.sigma_ss = s.truth.sigma_ss;
  tp.R_diag = s.truth.R_diag;
  tp.qa_form = seed::QaForm::Note;  // the physical Q_a of sensor noise on the increment
  truth = matrices(seed::make_model(tp), s.truth.S_v);
}

SeedKernel::SeedKernel(const Scenario& s, EstimatorPath path) {
  const seed::TruthParameters& tp = s.truth;
  seed::validate(tp);
  const seed::FilterParameters fp = s.filter_parameters();
  seed::validate(fp);
  K_ = s.steps();
  T_ = s.dt;
  // "cm" and "fixed" are written out in the lanes, "ml" runs the library's step in them;
  // every other estimator is the library's object.
  if (s.filter.estimator == "fixed") {
    estimator_ = KernelEstimator::Fixed;
  } else if (s.filter.estimator == "cm") {
    estimator_ = KernelEstimator::Cm;
  } else if (s.filter.estimator == "ml" && path == EstimatorPath::Lanes) {
    estimator_ = KernelEstimator::Ml;
    // The estimator as the library constructs it (models and options validated): the lanes
    // start from its constants, bounds and scalars, so they are its recursion exactly.
    const SeedEstimators proto = make_seed_estimator(s, s.filter.estimator);
    const auto& ml = std::get<seed::SeedMlEstimator>(proto);
    for (int a = 0; a < 2; ++a) {
      const seed::MlAxisEstimator& axis = ml.axis(a);
      const seed::MlAxisModel<double>& m = axis.constants();
      for (int i = 0; i < 9; ++i) ml_model_.f[i][a] = m.f[i];
      for (int i = 0; i < 3; ++i) ml_model_.b[i][a] = m.b[i];
      for (int i = 0; i < 6; ++i) {
        ml_model_.q0[i][a] = m.q0[i];
        ml_model_.phi[i][a] = m.phi[i];
        ml_p0_[i][a] = axis.initial_covariance()[i];
      }
      ml_model_.r00[a] = m.r00;
      ml_model_.r01[a] = m.r01;
      ml_model_.r11[a] = m.r11;
      ml_bounds_[static_cast<std::size_t>(a)] = axis.bounds();
      ml_start_[static_cast<std::size_t>(a)] = axis.scalars();
      ml_options_ = axis.options();
    }
  } else {
    estimator_ = KernelEstimator::Library;
    library_prototype_.emplace(make_seed_estimator(s, s.filter.estimator));
  }

  // Truth: the constants of TruthSimulator's constructor, computed the same way.
  hTT_ = 0.5 * T_ * T_;
  double phi[2], sd_w[2], sd_nu[2], sd_r[2], sd_v[2];
  for (std::size_t a = 0; a < 2; ++a) {
    phi[a] = det::exp(-tp.dt / tp.tau[a]);
    sd_w[a] = std::sqrt(seed::bias_noise_variance(tp.dt, tp.tau[a], tp.sigma_ss[a]));
    sd_nu[a] = std::sqrt(tp.S_v[a] * tp.dt);
    sd_r[a] = std::sqrt(tp.R_diag[2 * a]);
    sd_v[a] = std::sqrt(tp.R_diag[2 * a + 1]);
  }
  t_phi_ = lanes(phi[0], phi[1]);
  t_sd_w_ = lanes(sd_w[0], sd_w[1]);
  t_sd_nu_ = lanes(sd_nu[0], sd_nu[1]);
  t_sd_r_ = lanes(sd_r[0], sd_r[1]);
  t_sd_v_ = lanes(sd_v[0], sd_v[1]);
  t_sigma_ = lanes(tp.sigma_ss[0], tp.sigma_ss[1]);
  student_ = tp.vrw_shape == seed::NoiseShape::StudentT4;
  fix_delay_ = tp.fix_delay;
  const double omega = 2.0 * std::numbers::pi / tp.profile.period;
  const double radius = tp.profile.radius;
  t_r0_ = lanes(radius, 0.0);
  t_v0_ = lanes(0.0, radius * omega);
  // TruthSimulator::acceleration() at t_k = k dt, tabulated once: the profile is the same in
  // every run.
  acc_.resize(static_cast<std::size_t>(K_));
  const double amp = -tp.profile.radius * omega * omega;
  for (std::int64_t k = 0; k < K_; ++k) {
    const double time = static_cast<double>(k) * tp.dt;
    const double turns = time / tp.profile.period;
    const double phase = 2.0 * std::numbers::pi * (turns - std::floor(turns));
    double sn = 0.0, cs = 0.0;
    det::sincos(phase, sn, cs);
    acc_[static_cast<std::size_t>(k)] = lanes(amp * cs, amp * sn);
  }

  // Filter: one 3-state model per axis (the blocks of seed::make_model).
  const seed::AxisModel mx = seed::make_axis_model(fp.dt, fp.tau[0], fp.sigma_ss[0], fp.R_diag[0],
                                                   fp.R_diag[1], fp.qa_form);
  const seed::AxisModel my = seed::make_axis_model(fp.dt, fp.tau[1], fp.sigma_ss[1], fp.R_diag[2],
                                                   fp.R_diag[3], fp.qa_form);
  for (const auto* m : {&mx, &my}) {
    // The written-out products below assume the seed's sparsity pattern.
    const auto& F = m->F();
    const auto& Phi = m->Phi()[0];
    CMKF_ENSURE(F(0, 0) == 1.0 && F(1, 1) == 1.0 && F(1, 0) == 0.0 && F(2, 0) == 0.0 &&
                    F(2, 1) == 0.0 && m->B()(2) == 0.0 && m->Q0()(0, 0) == 0.0 &&
                    m->Q0()(1, 1) == 0.0 && m->Q0()(0, 1) == 0.0 && m->Q0()(0, 2) == 0.0 &&
                    m->Q0()(1, 2) == 0.0 && Phi(0, 2) == 0.0 && Phi(1, 2) == 0.0 &&
                    Phi(2, 2) == 0.0 && m->R()(0, 1) == 0.0,
                "axis model does not have the seed's structure");
  }
  f_T_ = pair_of(mx, my, [](const seed::AxisModel& m) { return m.F()(0, 1); });
  f_02_ = pair_of(mx, my, [](const seed::AxisModel& m) { return m.F()(0, 2); });
  f_12_ = pair_of(mx, my, [](const seed::AxisModel& m) { return m.F()(1, 2); });
  f_phi_ = pair_of(mx, my, [](const seed::AxisModel& m) { return m.F()(2, 2); });
  f_b0_ = pair_of(mx, my, [](const seed::AxisModel& m) { return m.B()(0); });
  f_b1_ = pair_of(mx, my, [](const seed::AxisModel& m) { return m.B()(1); });
  q_00_ = pair_of(mx, my, [](const seed::AxisModel& m) { return m.Phi()[0](0, 0); });
  q_01_ = pair_of(mx, my, [](const seed::AxisModel& m) { return m.Phi()[0](0, 1); });
  q_11_ = pair_of(mx, my, [](const seed::AxisModel& m) { return m.Phi()[0](1, 1); });
  q_bb_ = pair_of(mx, my, [](const seed::AxisModel& m) { return m.Q0()(2, 2); });
  R_r_ = pair_of(mx, my, [](const seed::AxisModel& m) { return m.R()(0, 0); });
  R_v_ = pair_of(mx, my, [](const seed::AxisModel& m) { return m.R()(1, 1); });
  P0_bb_ = lanes(fp.sigma_ss[0] * fp.sigma_ss[0], fp.sigma_ss[1] * fp.sigma_ss[1]);
  theta0_ = lanes(s.filter.S_v0[0], s.filter.S_v0[1]);
  if (estimator_ != KernelEstimator::Cm) return;
  // Estimator: the per-axis CovarianceMatchingEstimator's constants.
  const seed::AxisModel* models[2] = {&mx, &my};
  for (int a = 0; a < 2; ++a) {
    VectorX th0(1);
    th0 << s.filter.S_v0[static_cast<std::size_t>(a)];
    const CovarianceMatchingEstimator<3, 2, 1> est(*models[a], th0);
    const MovingAverageForm& ma = est.moving_average();
    CMKF_ENSURE(ma.window == 2, "the fast path needs an observability window of 2, got {}",
                ma.window);
    const MatrixX& pinv = est.design_pseudo_inverse();  // 1 x 9, vec index i + 3 j
    const double offset = (pinv * est.moment_model().K0.reshaped())(0);
    const MatrixX W = ma.pseudo_inverse * ma.input_map.middleCols(0, 1);
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 2; ++j) {
        pa_[i][j][a] = ma.pseudo_inverse(i, j);      // multiplies z_{k-1} (oldest)
        pb_[i][j][a] = ma.pseudo_inverse(i, 2 + j);  // multiplies z_k
      }
      wu_[i][a] = W(i, 0);
      for (int j = 0; j < 3; ++j) eF_[i][j][a] = models[a]->F()(i, j);
      eB_[i][a] = models[a]->B()(i);
    }
    // g . vech(S) = pinv . vec(S) for symmetric S.
    g_[0][a] = pinv(0, 0);
    g_[1][a] = pinv(0, 3) + pinv(0, 1);
    g_[2][a] = pinv(0, 6) + pinv(0, 2);
    g_[3][a] = pinv(0, 4);
    g_[4][a] = pinv(0, 7) + pinv(0, 5);
    g_[5][a] = pinv(0, 8);
    offset_[a] = offset;
  }
}

[[gnu::noinline]] SeedEstimator* SeedKernel::new_estimator(
    std::optional<SeedEstimators>& slot) const {
  slot.emplace(*library_prototype_);
  return &as_seed_estimator(*slot);
}

}  // namespace detail

namespace {

RunStep to_step(const detail::StepView& v) {
  RunStep s;
  s.k = v.k;
  for (int a = 0; a < 2; ++a) {
    const auto i = static_cast<std::size_t>(3 * a);
    s.truth[i] = v.x_r[a];
    s.truth[i + 1] = v.x_v[a];
    s.truth[i + 2] = v.x_b[a];
    s.estimate[i] = v.xh_r[a];
    s.estimate[i + 1] = v.xh_v[a];
    s.estimate[i + 2] = v.xh_b[a];
    s.variance[i] = v.p_rr[a];
    s.variance[i + 1] = v.p_vv[a];
    s.variance[i + 2] = v.p_bb[a];
    s.w[static_cast<std::size_t>(2 * a)] = v.w_r[a];
    s.w[static_cast<std::size_t>(2 * a + 1)] = v.w_v[a];
    s.theta[static_cast<std::size_t>(a)] = v.theta[a];
    s.theta_raw[static_cast<std::size_t>(a)] = v.raw[a];
  }
  s.nees = v.nees[0] + v.nees[1];
  s.nis = v.k > 0 ? v.nis[0] + v.nis[1] : std::numeric_limits<double>::quiet_NaN();
  if (v.k == 0) s.w.fill(std::numeric_limits<double>::quiet_NaN());
  s.inadmissible_steps = v.inadmissible_steps;
  return s;
}

std::vector<RunStep> trace_reference(const Scenario& s, std::uint64_t seed, std::uint64_t run,
                                     std::int64_t K) {
  const seed::FilterParameters fp = s.filter_parameters();
  const seed::Model model = seed::make_model(fp);
  seed::TruthSimulator sim(s.truth, seed, run);
  const auto init = seed::initial_state_from_fix(fp, sim.fix());
  AdaptiveKalmanFilter<6, 4, 2> akf(
      model, detail::clone_seed_estimator(detail::make_seed_estimator(s, s.filter.estimator)),
      init.x, init.P, sim.fix());
  std::vector<RunStep> out;
  out.reserve(static_cast<std::size_t>(K + 1));
  const auto record = [&](const Innovation<4>* inn) {
    RunStep r;
    r.k = sim.step();
    const auto& f = akf.filter();
    const auto& e = akf.estimator().estimate();
    for (int i = 0; i < 6; ++i) {
      r.truth[static_cast<std::size_t>(i)] = sim.state()(i);
      r.estimate[static_cast<std::size_t>(i)] = f.x()(i);
      r.variance[static_cast<std::size_t>(i)] = f.P()(i, i);
    }
    r.nees = f.nees(sim.state());
    if (inn) {
      r.nis = inn->nis;
      const Eigen::LLT<Covariance<4>> llt(inn->S);
      const Vector<4> w = llt.matrixL().solve(inn->nu);
      for (int i = 0; i < 4; ++i) r.w[static_cast<std::size_t>(i)] = w(i);
    } else {
      r.nis = std::numeric_limits<double>::quiet_NaN();
      r.w.fill(std::numeric_limits<double>::quiet_NaN());
    }
    for (int a = 0; a < 2; ++a) {
      r.theta[static_cast<std::size_t>(a)] = e.theta(a);
      r.theta_raw[static_cast<std::size_t>(a)] = e.theta_latest(a);
    }
    r.inadmissible_steps = e.inadmissible_steps;
    out.push_back(r);
  };
  record(nullptr);
  for (std::int64_t k = 1; k <= K; ++k) {
    const Vector<2> u = sim.advance();
    const Innovation<4>& inn = akf.step(u, sim.fix());
    record(&inn);
  }
  return out;
}

}  // namespace

std::vector<RunStep> trace_run(const Scenario& s, std::uint64_t seed, std::uint64_t run,
                               Engine engine, std::int64_t max_steps) {
  const std::int64_t K = max_steps >= 0 ? std::min(max_steps, s.steps()) : s.steps();
  if (engine == Engine::Reference) return trace_reference(s, seed, run, K);
  Scenario shorter = s;
  shorter.duration = static_cast<double>(K) * s.dt;
  // steps() rounds duration / dt, so K steps exactly.
  const detail::SeedKernel kernel(shorter);
  std::vector<RunStep> out;
  out.reserve(static_cast<std::size_t>(K + 1));
  auto sink = [&](const detail::StepView& v) { out.push_back(to_step(v)); };
  kernel.run(seed, run, sink);
  return out;
}

}  // namespace cmkf::mc
