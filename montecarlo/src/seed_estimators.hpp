#pragma once
// The estimators of S_v the seed scenario's filter can run (filter.estimator), built from the
// scenario in one table shared by the campaign kernel, its reference path and `cmkf estimate`.
// Each is the library's NoiseEstimator<6, 4, 2> on seed::make_model (the decoupled axes are
// one 6-state model): "seed" covariance matching, "fixed", "ml" (the per-axis recursive ML of
// ml_estimator.hpp) and the baselines "gls", "als", "sage_husa", "vb" (docs/baselines.md).
#include <memory>
#include <string>
#include <variant>
#include <vector>

#include "cmkf/als_estimator.hpp"
#include "cmkf/covariance_matching.hpp"
#include "cmkf/gls_estimator.hpp"
#include "cmkf/ml_estimator.hpp"
#include "cmkf/montecarlo/scenario.hpp"
#include "cmkf/noise_estimator.hpp"
#include "cmkf/sage_husa_estimator.hpp"
#include "cmkf/vb_estimator.hpp"

namespace cmkf::mc::detail {

using SeedEstimator = NoiseEstimator<seed::kStates, seed::kMeasurements, seed::kInputs>;

/// One of the seed scenario's estimators, by value (copied to start each run from the
/// estimator as constructed: its setup, e.g. GLS's weights or ALS's gain, is computed once).
using SeedEstimators =
    std::variant<CovarianceMatchingEstimator<6, 4, 2>, FixedEstimator<6, 4, 2>,
                 seed::SeedMlEstimator, GlsEstimator<6, 4, 2>, AlsEstimator<6, 4, 2>,
                 SageHusaEstimator<6, 4, 2>, VbEstimator<6, 4, 2>>;

/// The names, in table order (scenario.hpp's known_estimators() lists these).
const std::vector<std::string>& seed_estimator_names();

/// The estimator `name` for the scenario's filter, at theta0 = filter.S_v0.
/// @throws cmkf::Error for an unknown name or an estimator that cannot run the model.
SeedEstimators make_seed_estimator(const Scenario& s, const std::string& name);

SeedEstimator& as_seed_estimator(SeedEstimators& e);
/// A heap copy, for AdaptiveKalmanFilter (which owns its estimator).
std::unique_ptr<SeedEstimator> clone_seed_estimator(const SeedEstimators& e);

}  // namespace cmkf::mc::detail
