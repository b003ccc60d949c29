#include "seed_estimators.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <array>

#include "cmkf/error.hpp"
#include "cmkf/seed_model.hpp"

namespace cmkf::mc::detail {

namespace {

struct SeedSetup {
  const FilterConfig& config;
  const seed::FilterParameters& parameters;
  const seed::Model& model;
  const VectorX& theta0;
};

// "sage_husa" and "vb" run their own filters, started like the campaign's filter from the
// first fix (seed::initial_state_from_fix): x_0 = G z_0 and that P_0. G is read off the same
// function, column by column, so the start is defined in one place.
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

SeedEstimators make_sage_husa(const SeedSetup& s) {
  const FixStart f = fix_start(s.parameters);
  return SeedEstimators(std::in_place_type<SageHusaEstimator<6, 4, 2>>, s.model, s.theta0, f.G,
                        f.P0, s.config.sage_husa);
}

SeedEstimators make_vb(const SeedSetup& s) {
  const FixStart f = fix_start(s.parameters);
  return SeedEstimators(std::in_place_type<VbEstimator<6, 4, 2>>, s.model, s.theta0, f.G, f.P0,
                        s.config.vb);
}

struct SeedEstimatorEntry {
  const char* name;
  SeedEstimators (*make)(const SeedSetup&);
};

// The dispatch table of filter.estimator for the seed form.
const std::array<SeedEstimatorEntry, 7> kSeedEstimators{{
    {"seed",
     [](const SeedSetup& s) {
       return SeedEstimators(std::in_place_type<CovarianceMatchingEstimator<6, 4, 2>>, s.model,
                             s.theta0);
     }},
    {"fixed",
     [](const SeedSetup& s) {
       return SeedEstimators(std::in_place_type<FixedEstimator<6, 4, 2>>, s.theta0);
     }},
    {"ml",
     [](const SeedSetup& s) {
       return SeedEstimators(std::in_place_type<seed::SeedMlEstimator>, s.parameters, s.theta0);
     }},
    {"gls",
     [](const SeedSetup& s) {
       return SeedEstimators(std::in_place_type<GlsEstimator<6, 4, 2>>, s.model, s.theta0,
                             s.config.gls);
     }},
    {"als",
     [](const SeedSetup& s) {
       return SeedEstimators(std::in_place_type<AlsEstimator<6, 4, 2>>, s.model, s.theta0,
                             s.config.als);
     }},
    {"sage_husa", make_sage_husa},
    {"vb", make_vb},
}};

}  // namespace

const std::vector<std::string>& seed_estimator_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (const auto& e : kSeedEstimators) v.emplace_back(e.name);
    return v;
  }();
  return names;
}

SeedEstimators make_seed_estimator(const Scenario& s, const std::string& name) {
  const auto* e = std::find_if(kSeedEstimators.begin(), kSeedEstimators.end(),
                               [&](const SeedEstimatorEntry& x) { return name == x.name; });
  CMKF_ENSURE(e != kSeedEstimators.end(), "unknown estimator \"{}\" (known: {})", name,
              fmt::join(seed_estimator_names(), ", "));
  const seed::FilterParameters fp = s.filter_parameters();
  const seed::Model model = seed::make_model(fp);
  VectorX theta0(2);
  theta0 << s.filter.S_v0[0], s.filter.S_v0[1];
  return e->make({s.filter, fp, model, theta0});
}

SeedEstimator& as_seed_estimator(SeedEstimators& e) {
  return std::visit([](auto& x) -> SeedEstimator& { return x; }, e);
}

std::unique_ptr<SeedEstimator> clone_seed_estimator(const SeedEstimators& e) {
  return std::visit(
      [](const auto& x) -> std::unique_ptr<SeedEstimator> {
        return std::make_unique<std::decay_t<decltype(x)>>(x);
      },
      e);
}

}  // namespace cmkf::mc::detail
