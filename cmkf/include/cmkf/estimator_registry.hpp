#pragma once
/// @file estimator_registry.hpp
/// The on-line noise estimators of `filter.estimator`, one row each: what an estimator is
/// (its name, the words messages use for it, what it needs of a model, its asymptotic theory)
/// and how it is built, both on any model file's lifted model (MultirateAdaptiveFilter) and on
/// the seed scenario's 6-state model (montecarlo's fast kernel). The upper layers look a row
/// up by name and act on its kinds instead of keeping name tables of their own: the
/// configuration's list of names (montecarlo's known_estimators()), the model-file checks
/// (montecarlo/src/model_validation.cpp), the predicted spread (verification/src/predictions.cpp)
/// and `cmkf estimate`'s uncertainty (montecarlo/src/estimate_uncertainty.cpp).
///
/// Adding an estimator (docs/architecture.md, "Adding an estimator") takes:
///  - the estimator itself, a NoiseEstimator<N, M, U> class template (one header, and its
///    explicit instantiations in estimator_instances.cpp);
///  - its type in MultirateAdaptiveFilter::Estimators and SeedEstimators, and its options, if
///    any, in MultirateFilterOptions;
///  - one row in estimator_registry.cpp;
///  - if it has options, their TOML table in montecarlo/src/scenario.cpp
///    (read_estimator_options) and its entry in multirate_options();
///  - if its theory is a new kind, that kind's prediction in verification/src/predictions.cpp
///    and montecarlo/src/estimate_uncertainty.cpp.
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "cmkf/multirate_filter.hpp"
#include "cmkf/seed_ml_estimator.hpp"
#include "cmkf/seed_model.hpp"

namespace cmkf {

/// The asymptotic theory of an estimator's spread, which the prediction (verification) and
/// `cmkf estimate` evaluate (docs/math.md, "Omega and the predicted spread").
enum class AsymptoticTheory {
  none,                 ///< no prediction ("fixed", "als", "sage_husa", "vb")
  covariance_matching,  ///< the sandwich G Omega G^T per sample ("cm")
  gls_sandwich,         ///< the same sandwich with GLS's gain and stacked moments ("gls")
  cramer_rao,           ///< efficient: its spread is the Cramer-Rao bound ("ml")
};

/// What an estimator on the lifted model is built from (MultirateAdaptiveFilter's setup).
struct EstimatorSetup {
  const DynamicModel& lifted;
  const VectorX& theta0;
  const MatrixX& P0;  ///< the filter's prior, for the estimators that filter from it
  const MultirateFilterOptions& options;
};

/// One of the seed scenario's estimators of S_v, by value (copied to start each run from the
/// estimator as constructed: its setup, e.g. GLS's weights or ALS's gain, is computed once).
/// Each is NoiseEstimator<6, 4, 2> on seed::make_model (the decoupled axes are one 6-state
/// model); "ml" is the per-axis recursive ML of seed_ml_estimator.hpp.
using SeedEstimators =
    std::variant<CovarianceMatchingEstimator<6, 4, 2>, FixedEstimator<6, 4, 2>,
                 seed::SeedMlEstimator, GlsEstimator<6, 4, 2>, AlsEstimator<6, 4, 2>,
                 SageHusaEstimator<6, 4, 2>, VbEstimator<6, 4, 2>>;

/// What a seed-model estimator is built from.
struct SeedEstimatorSetup {
  const seed::FilterParameters& parameters;
  const seed::Model& model;
  const VectorX& theta0;
  const MultirateFilterOptions& options;
};

/// One estimator.
struct EstimatorInfo {
  const char* name;  ///< as in the configuration's filter.estimator
  const char* what;  ///< what it is, as messages name it ("covariance matching")
  /// On the lifted model of any model file (MultirateAdaptiveFilter).
  MultirateAdaptiveFilter::Estimators (*make)(const EstimatorSetup&);
  /// On the seed scenario's 6-state model.
  SeedEstimators (*make_seed)(const SeedEstimatorSetup&);
  /// Whether the estimator runs its own filter from the prior (x = K_0 z_0): a non-zero prior
  /// mean is then carried by shifting its data (multirate_filter.hpp).
  bool filters_from_prior = false;
  /// Whether it estimates theta at all ("fixed" keeps theta0): a model file must make theta
  /// identifiable for those that do.
  bool estimates_theta = true;
  /// Whether it needs an observable lifted pair (F^k, H); the others accept a detectable one.
  bool needs_observable = false;
  AsymptoticTheory theory = AsymptoticTheory::none;
};

/// Every estimator, in table order (the order messages list the names in).
std::span<const EstimatorInfo> estimator_registry();
/// The row of `name`, or nullptr (a user's filter, an unknown name).
const EstimatorInfo* find_estimator(std::string_view name);
/// The row of `name`. @throws cmkf::Error "unknown estimator ... (known: ...)".
const EstimatorInfo& estimator_info(std::string_view name);
/// The names, in table order.
const std::vector<std::string>& estimator_names();
/// The asymptotic theory of `name`: none for a name the registry does not know (a user's
/// filter).
AsymptoticTheory theory_of(std::string_view name);

}  // namespace cmkf
