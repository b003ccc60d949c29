#include "cmkf/multirate_filter.hpp"

#include <fmt/format.h>

#include "cmkf/estimator_registry.hpp"

namespace cmkf {

namespace {

using Dyn = MultirateAdaptiveFilter::Estimators;

NoiseEstimator<Dynamic, Dynamic, Dynamic>& as_estimator(Dyn& v) {
  return std::visit([](auto& e) -> NoiseEstimator<Dynamic, Dynamic, Dynamic>& { return e; }, v);
}

}  // namespace

const std::vector<std::string>& multirate_estimators() { return estimator_names(); }

MultirateAdaptiveFilter::MultirateAdaptiveFilter(const DynamicModel& model, int measure_every,
                                                 std::string_view estimator, const VectorX& theta0,
                                                 const MatrixX& P0,
                                                 const MultirateFilterOptions& options)
    : model_(model),
      lifted_(lift_model(model, measure_every)),
      k_(measure_every),
      estimator_name_(estimator),
      options_(options),
      lifted_input_(model.F(), model.B(), measure_every) {
  kind_ = static_cast<std::size_t>(&estimator_info(estimator) - estimator_registry().data());
  const auto n = model.states();
  CMKF_ENSURE(theta0.size() == model.parameters(), "theta0 has {} entries, the model {}",
              theta0.size(), model.parameters());
  CMKF_ENSURE(P0.rows() == n && P0.cols() == n, "P0 must be {}x{}, got {}x{}", n, n, P0.rows(),
              P0.cols());
  detail::ensure_symmetric_psd(P0, "P0", true);
  build_prototype(theta0, P0);
  Q_ = model.Q(theta0);
  q_theta_ = theta0;
  xbar_ = VectorX::Zero(n);
  xbar_next_ = VectorX::Zero(n);
  z_shifted_ = VectorX::Zero(model.measurements());
}

void MultirateAdaptiveFilter::build_prototype(const VectorX& theta0, const MatrixX& P0) {
  theta0_ = theta0;
  P0_ = P0;
  prototype_.emplace(estimator_registry()[kind_].make({lifted_, theta0_, P0_, options_}));
  live_.reset();
}

const NoiseEstimator<Dynamic, Dynamic, Dynamic>& MultirateAdaptiveFilter::estimator() const {
  CMKF_ENSURE(live_.has_value(), "the filter was not started");
  return std::visit(
      [](const auto& e) -> const NoiseEstimator<Dynamic, Dynamic, Dynamic>& { return e; }, *live_);
}

NoiseEstimator<Dynamic, Dynamic, Dynamic>& MultirateAdaptiveFilter::estimator_mut() {
  return as_estimator(*live_);
}

void MultirateAdaptiveFilter::start(const FilterContext& c) {
  const auto n = model_.states();
  CMKF_ENSURE(c.measure_every == k_,
              "the filter was built for a measurement every {} steps, the "
              "campaign has {}",
              k_, c.measure_every);
  CMKF_ENSURE(c.x0.size() == n && c.P0.rows() == n && c.P0.cols() == n,
              "the prior must have {} states", n);
  CMKF_ENSURE(c.theta0.size() == model_.parameters(), "theta0 has {} entries, the model {}",
              c.theta0.size(), model_.parameters());
  // The setup depends on theta0 (all) and P0 (those filtering from the prior): rebuilt only if the
  // run's differ.
  if (c.theta0 != theta0_ || (estimator_registry()[kind_].filters_from_prior && c.P0 != P0_))
    build_prototype(c.theta0, c.P0);
  if (live_.has_value() && live_->index() == prototype_->index()) {
    *live_ = *prototype_;
  } else {
    live_.emplace(*prototype_);
  }
  if (kf_.has_value()) {
    kf_->reset(c.x0, c.P0);
  } else {
    kf_.emplace(model_, c.x0, c.P0, options_.kalman);
  }
  lifted_input_.reset();
  shift_ = estimator_registry()[kind_].filters_from_prior && !c.x0.isZero(0.0);
  xbar_ = c.x0;
  started_ = true;
  first_update_done_ = false;
}

void MultirateAdaptiveFilter::predict(const VectorX& u) {
  CMKF_ENSURE(started_ && first_update_done_, "predict() before start() and update(z_0)");
  const VectorX& theta = estimate().theta;
  if (theta != q_theta_) {
    // Q = Q0 + sum theta_i Phi_i into the preallocated matrix.
    Q_ = model_.Q0();
    for (int i = 0; i < model_.parameters(); ++i)
      Q_ += theta(i) * model_.Phi()[static_cast<std::size_t>(i)];
    q_theta_ = theta;
  }
  kf_->predict(u, Q_);
  lifted_input_.add(u);
}

void MultirateAdaptiveFilter::update(const VectorX& z) {
  CMKF_ENSURE(started_, "update() before start()");
  kf_->update(z);
  auto& est = estimator_mut();
  const VectorX* data = &z;
  if (shift_) {
    if (first_update_done_) {
      xbar_next_.noalias() = lifted_.F() * xbar_;
      xbar_.swap(xbar_next_);
    }
    z_shifted_ = z;
    z_shifted_.noalias() -= lifted_.H() * xbar_;
    data = &z_shifted_;
  }
  if (!first_update_done_) {
    est.start(*data);
    first_update_done_ = true;
  } else {
    est.update(lifted_input_.value(), *data);
  }
  lifted_input_.reset();
}

void MultirateAdaptiveFilter::update_rows(const VectorX& z, const MeasurementRows& rows) {
  CMKF_ENSURE(started_ && first_update_done_,
              "update_rows() before start() and a complete update(z_0)");
  auto& est = estimator_mut();
  CMKF_ENSURE(est.handles_partial_measurements(),
              "estimator \"{}\" cannot run with partial measurements", estimator_name_);
  kf_->update_rows(z, rows);
  const VectorX* data = &z;
  if (shift_) {
    xbar_next_.noalias() = lifted_.F() * xbar_;
    xbar_.swap(xbar_next_);
    // Only the rows present are read; the others are shifted too but never used.
    z_shifted_ = z;
    z_shifted_.noalias() -= lifted_.H() * xbar_;
    data = &z_shifted_;
  }
  est.update_rows(lifted_input_.value(), *data, rows);
  lifted_input_.reset();
}

bool MultirateAdaptiveFilter::handles_partial_measurements() const {
  return std::visit([](const auto& e) { return e.handles_partial_measurements(); }, *prototype_);
}

bool MultirateAdaptiveFilter::handles_missing_measurements() const {
  return std::visit([](const auto& e) { return e.handles_missing_measurements(); }, *prototype_);
}

void MultirateAdaptiveFilter::skip() {
  CMKF_ENSURE(started_ && first_update_done_, "skip() before start() and update(z_0)");
  auto& est = estimator_mut();
  CMKF_ENSURE(est.handles_missing_measurements(),
              "estimator \"{}\" cannot run with missing or edited measurements", estimator_name_);
  // The free response still advances one epoch (the shifted data of the next update refer to
  // it).
  if (shift_) {
    xbar_next_.noalias() = lifted_.F() * xbar_;
    xbar_.swap(xbar_next_);
  }
  est.skip(lifted_input_.value());
  lifted_input_.reset();
}

}  // namespace cmkf
