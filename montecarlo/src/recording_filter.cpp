// The two filters of `cmkf estimate` (recording_filter.hpp).
#include "recording_filter.hpp"

#include <fmt/format.h>
#include <Eigen/Cholesky>
#include <cmath>

#include "cmkf/adaptive_filter.hpp"
#include "cmkf/error.hpp"
#include "cmkf/filter_under_test.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/multirate_filter.hpp"
#include "cmkf/seed_model.hpp"
#include "scenario_tables.hpp"
#include "seed_estimators.hpp"

namespace cmkf::mc::detail {

namespace {

// The NIS nu^T S^-1 nu of an innovation.
double nis_of(const RecordingFilter::Innovation& inn) {
  const Eigen::LLT<Eigen::Matrix4d> llt(inn.S);
  CMKF_ENSURE(llt.info() == Eigen::Success, "the innovation covariance is not positive definite");
  return inn.nu.dot(llt.solve(inn.nu));
}

// A fix at every IMU row: the seed's adaptive filter, stepped when the fix arrives. With an
// innovation gate the same filter decides between the update and the skip after its
// prediction, so a gate that edits no fix changes no number (docs/math.md, "Missing and edited
// measurements").
class SameRateFilter final : public RecordingFilter {
 public:
  SameRateFilter(const seed::Model& model, std::unique_ptr<SeedEstimator> estimator, double gate,
                 const seed::InitialState& init, const Eigen::Vector4d& z0)
      : akf_(model, std::move(estimator), init.x, init.P, z0),
        dyn_(to_dynamic(model)),
        gate_(gate) {}

  void imu(const Eigen::Vector2d& dv) override { u_ = dv; }
  Innovation fix(const Eigen::Vector4d& z) override {
    akf_.predict(u_);
    if (std::isfinite(gate_)) {
      // The innovation of the prediction, before the gate decides.
      const auto& kf = akf_.filter();
      const auto& m = kf.model();
      Innovation inn{z - m.H() * kf.x(), m.H() * kf.P() * m.H().transpose() + m.R(), 0.0};
      inn.nis = nis_of(inn);
      if (inn.nis > gate_) {
        akf_.skip(u_);
        inn.edited = true;
        return inn;
      }
    }
    const auto& inn = akf_.update(u_, z);
    return {inn.nu, inn.S, inn.nis};
  }
  void missing() override {
    CMKF_ENSURE(false, "the same-rate filter runs only on recordings without missing fixes");
  }
  bool handles_missing() const override { return akf_.estimator().handles_missing_measurements(); }
  std::string_view name() const override { return akf_.estimator().name(); }
  const NoiseEstimate& estimate() const override { return akf_.estimator().estimate(); }
  VectorX state() const override { return akf_.filter().x(); }
  MatrixX covariance() const override { return akf_.filter().P(); }
  const DynamicModel& estimator_model() const override { return dyn_; }

 private:
  AdaptiveKalmanFilter<6, 4, 2> akf_;
  DynamicModel dyn_;
  double gate_;
  Eigen::Vector2d u_ = Eigen::Vector2d::Zero();
};

// The prior of the multi-rate filter, which updates with z_0 itself: the first fix with its
// position and velocity variances inflated by this factor, so that the update with z_0 gives
// back the seed's initial state (the fix's variance, to 1 part in 1e6) instead of using z_0
// twice.
constexpr double kVaguePrior = 1e6;

// A fix every k > 1 IMU rows: the library's multi-rate filter.
class MultiRateFilter final : public RecordingFilter {
 public:
  MultiRateFilter(const Scenario& s, const seed::Model& model, int k, double gate,
                  const seed::InitialState& init, const Eigen::Vector4d& z0)
      : gate_(gate) {
    const VectorX theta0 = Eigen::Vector2d(s.filter.S_v0[0], s.filter.S_v0[1]);
    MatrixX P0 = init.P;
    for (int i : {0, 1, 3, 4}) P0(i, i) *= kVaguePrior;
    filter_.emplace(to_dynamic(model), k, s.filter.estimator, theta0, P0,
                    multirate_options(s.filter));
    FilterContext ctx;
    ctx.dt = s.dt;
    ctx.measure_every = k;
    ctx.x0 = init.x;
    ctx.P0 = P0;
    ctx.theta0 = theta0;
    filter_->start(ctx);
    z_ = z0;
    filter_->update(z_);
  }

  void imu(const Eigen::Vector2d& dv) override {
    u_ = dv;
    filter_->predict(u_);
  }
  Innovation fix(const Eigen::Vector4d& z) override {
    z_ = z;
    if (std::isfinite(gate_)) {
      // The innovation of the prediction, before the gate decides (docs/math.md, "Missing and
      // edited measurements").
      const DynamicModel& m = filter_->model();
      Innovation inn{z - m.H() * filter_->state(),
                     m.H() * filter_->covariance() * m.H().transpose() + m.R(), 0.0};
      inn.nis = nis_of(inn);
      if (inn.nis > gate_) {
        filter_->skip();
        inn.edited = true;
        return inn;
      }
    }
    filter_->update(z_);
    Innovation inn{filter_->innovation(), filter_->innovation_covariance(), 0.0};
    inn.nis = nis_of(inn);
    return inn;
  }
  void missing() override { filter_->skip(); }
  bool handles_missing() const override { return filter_->handles_missing_measurements(); }
  std::string_view name() const override { return filter_->name(); }
  const NoiseEstimate& estimate() const override { return filter_->estimate(); }
  VectorX state() const override { return filter_->state(); }
  MatrixX covariance() const override { return filter_->covariance(); }
  const DynamicModel& estimator_model() const override { return filter_->lifted_model(); }

 private:
  double gate_;
  std::optional<MultirateAdaptiveFilter> filter_;
  VectorX u_, z_;
};

}  // namespace

std::unique_ptr<RecordingFilter> RecordingFilter::make(const Scenario& s, const Options& o,
                                                       const Eigen::Vector4d& z0) {
  const int measure_every = o.measure_every;
  if (s.filter.estimators.size() > 1)
    throw io::InputError(
        "<configuration>", 0,
        fmt::format("filter.estimator lists {} estimators; `cmkf estimate` runs one "
                    "(compare estimators with a campaign)",
                    s.filter.estimators.size()));
  const seed::FilterParameters fp = s.filter_parameters();
  const seed::Model model = seed::make_model(fp);
  const seed::InitialState init = seed::initial_state_from_fix(fp, z0);
  if (measure_every == 1 && !o.skips_epochs)
    return std::make_unique<SameRateFilter>(
        model, clone_seed_estimator(make_seed_estimator(s, s.filter.estimator)), o.gate_threshold,
        init, z0);
  try {
    return std::make_unique<MultiRateFilter>(s, model, measure_every, o.gate_threshold, init, z0);
  } catch (const cmkf::Error& e) {
    throw io::InputError("<configuration>", 0,
                         fmt::format("filter.estimator = \"{}\" cannot run with a fix every {} "
                                     "IMU rows: {}",
                                     s.filter.estimator, measure_every, e.what()));
  }
}

}  // namespace cmkf::mc::detail
