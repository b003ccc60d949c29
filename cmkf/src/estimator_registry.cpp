// The estimator table (estimator_registry.hpp): one row per estimator, with its two factories.
#include "cmkf/estimator_registry.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <array>
#include <utility>

#include "cmkf/error.hpp"

namespace cmkf {

namespace {

using Dyn = MultirateAdaptiveFilter::Estimators;

// The filter's prior updated with z_0: x = K_0 z_0 (mean zero after the shift, see
// multirate_filter.hpp), P = the Joseph posterior, K_0 = P0 H^T S^-1 by a solve. "ml" and
// "sage_husa" start their internal filters there, and "vb" too.
struct PriorUpdate {
  MatrixX gain, covariance;
};
PriorUpdate prior_update(const EstimatorSetup& s) {
  const MatrixX& H = s.lifted.H();
  const MatrixX& R = s.lifted.R();
  const MatrixX HP = H * s.P0;
  const MatrixX S = HP * H.transpose() + R;
  const Eigen::LLT<MatrixX> llt(S);
  CMKF_ENSURE(llt.info() == Eigen::Success, "H P0 H^T + R is not positive definite");
  PriorUpdate out;
  out.gain = llt.solve(HP).transpose();
  const auto n = s.lifted.states();
  const MatrixX IKH = MatrixX::Identity(n, n) - out.gain * H;
  out.covariance = IKH * s.P0 * IKH.transpose() + out.gain * R * out.gain.transpose();
  out.covariance = 0.5 * (out.covariance + out.covariance.transpose()).eval();
  return out;
}

// "sage_husa" and "vb" on the seed model run their own filters, started like the campaign's
// filter from the first fix (seed::initial_state_from_fix): x_0 = G z_0 and that P_0. G is read
// off the same function, column by column, so the start is defined in one place.
struct FixStart {
  Matrix<6, 4> G;
  Covariance<6> P0;
};
FixStart fix_start(const seed::FilterParameters& p) {
  FixStart f;
  for (int j = 0; j < 4; ++j) f.G.col(j) = seed::initial_state_from_fix(p, Vector<4>::Unit(j)).x;
  f.P0 = seed::initial_state_from_fix(p, Vector<4>::Zero()).P;
  return f;
}

using O = MultirateFilterOptions;
constexpr int D = Dynamic;

// E(model, theta0[, its options]): on the lifted model and on the seed model.
template <template <int, int, int> class E, auto... option>
Dyn on_lifted(const EstimatorSetup& s) {
  return Dyn(std::in_place_type<E<D, D, D>>, s.lifted, s.theta0, s.options.*option...);
}
template <template <int, int, int> class E, auto... option>
SeedEstimators on_seed(const SeedEstimatorSetup& s) {
  return SeedEstimators(std::in_place_type<E<6, 4, 2>>, s.model, s.theta0, s.options.*option...);
}

// The estimators that filter from the prior: E(model, theta0, gain, covariance, options), on
// the lifted model from the updated prior, on the seed model from the first fix.
template <template <int, int, int> class E, auto option>
Dyn from_prior(const EstimatorSetup& s) {
  const PriorUpdate p = prior_update(s);
  return Dyn(std::in_place_type<E<D, D, D>>, s.lifted, s.theta0, p.gain, p.covariance,
             s.options.*option);
}
template <template <int, int, int> class E, auto option>
SeedEstimators from_fix(const SeedEstimatorSetup& s) {
  const FixStart f = fix_start(s.parameters);
  return SeedEstimators(std::in_place_type<E<6, 4, 2>>, s.model, s.theta0, f.G, f.P0,
                        s.options.*option);
}

Dyn fixed_theta0(const EstimatorSetup& s) {
  return Dyn(std::in_place_type<FixedEstimator<D, D, D>>, s.theta0);
}
SeedEstimators seed_fixed_theta0(const SeedEstimatorSetup& s) {
  return SeedEstimators(std::in_place_type<FixedEstimator<6, 4, 2>>, s.theta0);
}

// The seed model's "ml" is the per-axis recursive ML (seed_ml_estimator.hpp), which starts its
// axes' filters from the seed's first-fix start itself.
SeedEstimators seed_ml(const SeedEstimatorSetup& s) {
  return SeedEstimators(std::in_place_type<seed::SeedMlEstimator>, s.parameters, s.theta0);
}

// Names and order as in the configuration (filter.estimator): known_estimators() and the
// messages listing the names follow this order. The seed model's "cm" takes the default
// options, as the configuration has none for it.
const std::array<EstimatorInfo, 7> kEstimators{{
    {.name = "cm",
     .what = "covariance matching",
     .make = on_lifted<CovarianceMatchingEstimator, &O::covariance_matching>,
     .make_seed = on_seed<CovarianceMatchingEstimator>,
     .needs_observable = true,
     .theory = AsymptoticTheory::covariance_matching},
    {.name = "fixed",
     .what = "fixed theta0",
     .make = fixed_theta0,
     .make_seed = seed_fixed_theta0,
     .estimates_theta = false},
    {.name = "ml",
     .what = "maximum likelihood",
     .make = from_prior<MlEstimator, &O::ml>,
     .make_seed = seed_ml,
     .filters_from_prior = true,
     .theory = AsymptoticTheory::cramer_rao},
    {.name = "gls",
     .what = "multi-lag covariance matching",
     .make = on_lifted<GlsEstimator, &O::gls>,
     .make_seed = on_seed<GlsEstimator, &O::gls>,
     .needs_observable = true,
     .theory = AsymptoticTheory::gls_sandwich},
    // ALS's fixed filter starts from the minimum-norm state of z_0 and forgets it.
    {.name = "als",
     .what = "autocovariance least squares",
     .make = on_lifted<AlsEstimator, &O::als>,
     .make_seed = on_seed<AlsEstimator, &O::als>},
    {.name = "sage_husa",
     .what = "Sage-Husa",
     .make = from_prior<SageHusaEstimator, &O::sage_husa>,
     .make_seed = from_fix<SageHusaEstimator, &O::sage_husa>,
     .filters_from_prior = true},
    {.name = "vb",
     .what = "variational Bayes",
     .make = from_prior<VbEstimator, &O::vb>,
     .make_seed = from_fix<VbEstimator, &O::vb>,
     .filters_from_prior = true},
}};

}  // namespace

std::span<const EstimatorInfo> estimator_registry() { return kEstimators; }

const EstimatorInfo* find_estimator(std::string_view name) {
  const auto* e = std::find_if(kEstimators.begin(), kEstimators.end(),
                               [&](const EstimatorInfo& x) { return name == x.name; });
  return e == kEstimators.end() ? nullptr : e;
}

const EstimatorInfo& estimator_info(std::string_view name) {
  const EstimatorInfo* e = find_estimator(name);
  CMKF_ENSURE(e != nullptr, "unknown estimator \"{}\" (known: {})", name,
              fmt::join(estimator_names(), ", "));
  return *e;
}

AsymptoticTheory theory_of(std::string_view name) {
  const EstimatorInfo* e = find_estimator(name);
  return e ? e->theory : AsymptoticTheory::none;
}

const std::vector<std::string>& estimator_names() {
  static const std::vector<std::string> names = detail::entry_names(kEstimators);
  return names;
}

}  // namespace cmkf
