#pragma once
// The estimators of S_v the seed scenario's filter can run (filter.estimator), built from the
// scenario by the estimator registry's seed factories (cmkf/estimator_registry.hpp), shared by
// the campaign kernel, its reference path and `cmkf estimate`.
#include <memory>
#include <string>

#include "cmkf/estimator_registry.hpp"
#include "cmkf/montecarlo/scenario.hpp"
#include "cmkf/noise_estimator.hpp"

namespace cmkf::mc::detail {

using SeedEstimator = NoiseEstimator<seed::kStates, seed::kMeasurements, seed::kInputs>;

/// One of the seed scenario's estimators, by value (cmkf/estimator_registry.hpp).
using SeedEstimators = ::cmkf::SeedEstimators;

/// The estimator `name` for the scenario's filter, at theta0 = filter.S_v0.
/// @throws cmkf::Error for an unknown name or an estimator that cannot run the model.
SeedEstimators make_seed_estimator(const Scenario& s, const std::string& name);

SeedEstimator& as_seed_estimator(SeedEstimators& e);
/// A heap copy, for AdaptiveKalmanFilter (which owns its estimator).
std::unique_ptr<SeedEstimator> clone_seed_estimator(const SeedEstimators& e);

}  // namespace cmkf::mc::detail
