#pragma once
/// @file multirate_filter.hpp
/// The library's own filter under test for any LTI model file: a Kalman filter at the base
/// rate whose process noise Q(theta) uses the estimate in force, and an on-line noise
/// estimator ("cm" covariance matching, "ml" maximum likelihood, "fixed", and the baselines
/// "gls", "als", "sage_husa", "vb") that works on the
/// LIFTED model, i.e. the system seen at the measurement epochs (docs/math.md, "Multi-rate:
/// the lifted system"; cmkf/lifting.hpp).
///
/// Per run, with a measurement every k base steps (FilterUnderTest's call order):
///   start(ctx)       x = ctx.x0, P = ctx.P0, the estimator reset to its initial state
///   update(z_0)      Kalman update with z_0; the estimator starts with z_0
///   predict(u)       x = F x + B u, P = F P F^T + Q(theta in force); u added to u'_j
///   update(z)        Kalman update (Joseph form), then the estimator takes (u'_j, z): the
///                    theta it publishes is used from the next prediction on (as in
///                    AdaptiveKalmanFilter: data up to the current measurement)
///   update_rows(z, rows)  instead of update(z) at an epoch that measures only some components
///   skip()           instead of update(z) at an epoch whose measurement is missing or was
///                    edited: the filter keeps its prediction, the estimator skips the epoch
///                    with u'_j (NoiseEstimator::skip; docs/math.md, "Missing and edited
///                    measurements")
/// For k = 1 the lifted model is the base model itself, so the filter is AdaptiveKalmanFilter
/// step for step.
///
/// "ml", "sage_husa" and "vb" start their internal filters at the filter's prior updated with z_0
/// (gain K_0 of P0, covariance the Joseph posterior). Those filters start at G z_0, so a
/// non-zero prior mean x0 is carried by shifting their data: they see z_j - H xbar_j with
/// xbar_{j+1} = F^k xbar_j, xbar_0 = x0. The estimate of the filter started at x0, minus
/// xbar_j, follows exactly the recursion of the filter started at 0 on the shifted data (the
/// gains depend on the data only through the innovations), so the innovations, all either
/// estimator uses, are those of the filter started at x0. The others need no shift: the
/// pseudo-state residual ("cm", "gls") cancels any free response, and ALS's fixed stable filter
/// forgets its start.
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "cmkf/als_estimator.hpp"
#include "cmkf/covariance_matching.hpp"
#include "cmkf/filter_under_test.hpp"
#include "cmkf/gls_estimator.hpp"
#include "cmkf/lifting.hpp"
#include "cmkf/ml_estimator.hpp"
#include "cmkf/noise_estimator.hpp"
#include "cmkf/sage_husa_estimator.hpp"
#include "cmkf/sized_kalman_filter.hpp"
#include "cmkf/vb_estimator.hpp"

namespace cmkf {

struct MultirateFilterOptions {
  KalmanFilterOptions kalman;
  CovarianceMatchingOptions covariance_matching;  ///< "cm"
  MlEstimatorOptions ml;                          ///< "ml"
  GlsOptions gls;                                 ///< "gls"
  AlsOptions als;                                 ///< "als"
  SageHusaOptions sage_husa;                      ///< "sage_husa"
  VbOptions vb;                                   ///< "vb"
};

/// Estimator names MultirateAdaptiveFilter accepts: estimator_names() of the estimator registry
/// (cmkf/estimator_registry.hpp), in its order.
const std::vector<std::string>& multirate_estimators();

class MultirateAdaptiveFilter final : public FilterUnderTest {
 public:
  /// @param model          the filter's model at the base rate (theta enters Q only)
  /// @param measure_every  k >= 1: a measurement every k-th base step
  /// @param estimator      one of multirate_estimators()
  /// @param theta0         initial noise parameters (model.parameters() entries)
  /// @param P0             the prior covariance the runs start from ("ml" builds its internal
  ///                       filter's start from it; start() with another P0 rebuilds it)
  /// @throws cmkf::Error for an unknown estimator, k < 1, wrong sizes, or an estimator that
  ///         cannot run on the lifted model (unobservable, theta not identifiable, ...).
  MultirateAdaptiveFilter(const DynamicModel& model, int measure_every, std::string_view estimator,
                          const VectorX& theta0, const MatrixX& P0,
                          const MultirateFilterOptions& options = {});

  std::string_view name() const override { return estimator_name_; }
  void start(const FilterContext& context) override;
  void predict(const VectorX& u) override;
  void update(const VectorX& z) override;
  /// The epoch closing the current interval has no measurement.
  /// @pre handles_missing_measurements(), update(z_0) done. @throws cmkf::Error otherwise.
  void skip() override;
  /// Whether the estimator can skip an epoch (see NoiseEstimator::skip).
  bool handles_missing_measurements() const override;
  /// The epoch closing the current interval measures only the components `rows` of z (the
  /// others not read; docs/math.md, "Partial measurements"): the filter's update uses H's rows
  /// and R's block, and the estimator takes the same (NoiseEstimator::update_rows).
  /// innovation() then has rows.size() entries.
  /// @pre handles_partial_measurements(), update(z_0) done (the first measurement is complete).
  /// @throws cmkf::Error otherwise.
  void update_rows(const VectorX& z, const MeasurementRows& rows) override;
  /// Whether the estimator takes partial measurements (NoiseEstimator::update_rows).
  bool handles_partial_measurements() const override;
  const VectorX& state() const override { return kf_->x(); }
  const MatrixX& covariance() const override { return kf_->P(); }
  const VectorX& innovation() const override { return kf_->last_innovation().nu; }
  const MatrixX& innovation_covariance() const override { return kf_->last_innovation().S; }
  const VectorX& parameters() const override { return estimate().theta; }
  const VectorX& parameters_raw() const override { return estimate().theta_latest; }
  std::int64_t inadmissible_steps() const override { return estimate().inadmissible_steps; }

  /// The estimator's full estimate (theta in force, raw, samples, sd for "ml").
  const NoiseEstimate& estimate() const { return estimator().estimate(); }
  const NoiseEstimator<Dynamic, Dynamic, Dynamic>& estimator() const;
  const DynamicModel& model() const { return model_; }
  /// The model the estimator works on (the base model for k = 1).
  const DynamicModel& lifted_model() const { return lifted_; }
  int measure_every() const { return k_; }

  using Estimators = std::variant<
      CovarianceMatchingEstimator<Dynamic, Dynamic, Dynamic>,
      MlEstimator<Dynamic, Dynamic, Dynamic>, FixedEstimator<Dynamic, Dynamic, Dynamic>,
      GlsEstimator<Dynamic, Dynamic, Dynamic>, AlsEstimator<Dynamic, Dynamic, Dynamic>,
      SageHusaEstimator<Dynamic, Dynamic, Dynamic>, VbEstimator<Dynamic, Dynamic, Dynamic>>;

 private:
  void build_prototype(const VectorX& theta0, const MatrixX& P0);
  NoiseEstimator<Dynamic, Dynamic, Dynamic>& estimator_mut();

  DynamicModel model_;
  DynamicModel lifted_;
  int k_ = 1;
  std::string estimator_name_;
  std::size_t kind_ = 0;  ///< index into estimator_registry()
  MultirateFilterOptions options_;
  // The estimator as constructed once (its setup: MA form, pseudo-inverse, ...) and the live
  // copy of the current run, reset by copy assignment (same sizes: no reallocation).
  VectorX theta0_;
  MatrixX P0_;
  std::optional<Estimators> prototype_, live_;
  std::optional<SizedKalmanFilter> kf_;  ///< fixed-size arithmetic for small models
  LiftedInput lifted_input_;
  MatrixX Q_;  ///< Q(theta in force), rebuilt when theta changes
  VectorX q_theta_;
  // "ml" with a non-zero prior mean: the free response xbar_j and the shifted measurement.
  bool shift_ = false;
  VectorX xbar_, xbar_next_, z_shifted_;
  bool started_ = false, first_update_done_ = false;
};

}  // namespace cmkf
