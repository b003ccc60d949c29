#pragma once
/// @file noise_estimator.hpp
/// The one interface every on-line noise-parameter estimator implements (covariance matching,
/// maximum likelihood and the baselines of docs/baselines.md), so that filters, campaigns,
/// verification and reports treat them alike.
///
/// Data order: start(z_0), then update(u_{k-1}, z_k) for k = 1, 2, ... The estimate in force
/// after update(u_{k-1}, z_k) uses data up to z_k and is what the filter propagates with from
/// step k to k+1. An epoch without a measurement (a fix missing from a recording, or one the
/// innovation gate edited) is skip(u_{k-1}) instead of update: the input is carried, nothing is
/// learned from the epoch, and the estimate in force does not change (docs/math.md, "Missing
/// and edited measurements"). Estimators that cannot do this say so through
/// handles_missing_measurements().
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "cmkf/lti_model.hpp"
#include "cmkf/seed_sizes.hpp"

namespace cmkf {

struct NoiseEstimate {
  VectorX theta;             ///< in force: the last admissible value, else the initial guess
  VectorX theta_latest;      ///< latest raw value (NaN until the first sample)
  std::int64_t samples = 0;  ///< number of Z_k (or equivalent) used so far
  bool admissible = false;   ///< whether theta_latest was admissible (false before a sample)
  std::int64_t inadmissible_steps = 0;  ///< raw values refused so far
  /// Standard deviation of log theta_i as the estimator itself assesses it (for "ml": from the
  /// accumulated expected information, see ml_estimator.hpp); empty if the estimator gives none.
  VectorX theta_sd;
  /// The measurement-noise covariance as the estimator estimates it ("vb"); empty for the
  /// estimators that take R from the model.
  MatrixX R;
};

namespace detail {

/// Every estimator's data precondition: a fix z with `measurements` finite entries.
template <typename V>
void ensure_fix(const V& z, Eigen::Index measurements) {
  CMKF_ENSURE(z.size() == measurements && z.allFinite(), "fix must have {} finite entries",
              measurements);
}

/// Every estimator's data precondition: an input u with `inputs` finite entries.
template <typename V>
void ensure_input(const V& u, Eigen::Index inputs) {
  CMKF_ENSURE(u.size() == inputs && u.allFinite(), "input must have {} finite entries", inputs);
}

/// The names of a dispatch table of estimators (entries with a `name`: the estimator registry
/// of `filter.estimator`, estimator_registry.cpp), in table order.
template <typename Table>
std::vector<std::string> entry_names(const Table& table) {
  std::vector<std::string> names;
  for (const auto& e : table) names.emplace_back(e.name);
  return names;
}

/// The estimate before the first sample: theta0 in force, theta_latest NaN (NoiseEstimate).
inline void start_estimate(NoiseEstimate& est, const VectorX& theta0) {
  est.theta = theta0;
  est.theta_latest = VectorX::Constant(theta0.size(), std::numeric_limits<double>::quiet_NaN());
}

}  // namespace detail

/// The type names of NoiseEstimator<N, M, U> (the model an estimator is built on, the data it
/// takes, the state and the covariances) in an estimator class template E<N, M, U> deriving
/// from it: names of a dependent base are not found in a derived template without a
/// using-declaration, so each estimator opens its public part with
/// CMKF_NOISE_ESTIMATOR_TYPES(N, M, U); (in the manner of manif's MANIF_INHERIT_... macros).
#define CMKF_NOISE_ESTIMATOR_TYPES(N, M, U)                          \
  using typename ::cmkf::NoiseEstimator<N, M, U>::Model;             \
  using typename ::cmkf::NoiseEstimator<N, M, U>::MeasurementVector; \
  using typename ::cmkf::NoiseEstimator<N, M, U>::InputVector;       \
  using typename ::cmkf::NoiseEstimator<N, M, U>::StateVector;       \
  using typename ::cmkf::NoiseEstimator<N, M, U>::StateCovariance;   \
  using typename ::cmkf::NoiseEstimator<N, M, U>::MeasurementCovariance

template <int N, int M, int U>
class NoiseEstimator {
 public:
  /// The model's vector and covariance types (lti_model.hpp).
  using Model = LtiModel<N, M, U>;
  using MeasurementVector = typename Model::MeasurementVector;
  using InputVector = typename Model::InputVector;
  using StateVector = typename Model::StateVector;
  using StateCovariance = typename Model::StateCovariance;
  using MeasurementCovariance = typename Model::MeasurementCovariance;

  virtual ~NoiseEstimator() = default;
  /// Short identifier used in configuration and outputs ("cm", "fixed", ...).
  virtual std::string_view name() const = 0;
  virtual void start(const MeasurementVector& z0) = 0;
  virtual void update(const InputVector& u_prev, const MeasurementVector& z) = 0;
  virtual const NoiseEstimate& estimate() const = 0;
  /// Whether skip() is implemented. An estimator that returns false is refused on data with
  /// missing or edited measurements, before any work.
  virtual bool handles_missing_measurements() const { return false; }
  /// Epoch k has no measurement: u_{k-1} is carried to the next epoch.
  /// @pre handles_missing_measurements(), start() called. @throws cmkf::Error otherwise.
  virtual void skip(const InputVector& u_prev) {
    (void)u_prev;
    CMKF_ENSURE(false, "estimator \"{}\" cannot skip a missing measurement", name());
  }
  /// Whether update_rows() is implemented. An estimator that returns false is refused on data
  /// with partial measurements, before any work.
  virtual bool handles_partial_measurements() const { return false; }
  /// Epoch k measures only the components `rows` of z (docs/math.md, "Partial measurements");
  /// the other entries of z are not read.
  /// @pre handles_partial_measurements(), start() called. @throws cmkf::Error otherwise.
  virtual void update_rows(const InputVector& u_prev, const MeasurementVector& z,
                           const MeasurementRows& rows) {
    (void)u_prev;
    (void)z;
    (void)rows;
    CMKF_ENSURE(false, "estimator \"{}\" cannot take a partial measurement", name());
  }
};

/// Holds theta at a given value: the non-adaptive reference filter (`estimator = "fixed"`).
template <int N, int M, int U>
class FixedEstimator final : public NoiseEstimator<N, M, U> {
 public:
  CMKF_NOISE_ESTIMATOR_TYPES(N, M, U);

  explicit FixedEstimator(VectorX theta) {
    CMKF_ENSURE(theta.size() > 0 && theta.allFinite(), "fixed theta must be finite, non-empty");
    est_.theta = theta;
    est_.theta_latest = theta;
    est_.admissible = true;
  }
  std::string_view name() const override { return "fixed"; }
  void start(const MeasurementVector&) override {}
  void update(const InputVector&, const MeasurementVector&) override { ++est_.samples; }
  const NoiseEstimate& estimate() const override { return est_; }
  bool handles_missing_measurements() const override { return true; }
  void skip(const InputVector&) override {}
  bool handles_partial_measurements() const override { return true; }
  void update_rows(const InputVector&, const MeasurementVector&, const MeasurementRows&) override {
    ++est_.samples;
  }

 private:
  NoiseEstimate est_;
};

}  // namespace cmkf

/// The instantiations of an estimator class template E that the library compiles once
/// (cmkf/src/estimator_instances.cpp): the generic sizes (model files, plug-in filters) and the
/// seed model's. Each estimator header declares them `extern`, so that no other unit compiles
/// them again (docs/build.md); other sizes are instantiated where they are used.
#define CMKF_ESTIMATOR_INSTANCES(extern_or_nothing, E)                                   \
  extern_or_nothing template class E<::cmkf::Dynamic, ::cmkf::Dynamic, ::cmkf::Dynamic>; \
  extern_or_nothing template class E<::cmkf::seed::kStates, ::cmkf::seed::kMeasurements, \
                                     ::cmkf::seed::kInputs>
