#include "seed_estimators.hpp"

#include "cmkf/seed_model.hpp"
#include "scenario_tables.hpp"

namespace cmkf::mc::detail {

SeedEstimators make_seed_estimator(const Scenario& s, const std::string& name) {
  const EstimatorInfo& e = estimator_info(name);
  const seed::FilterParameters fp = s.filter_parameters();
  const seed::Model model = seed::make_model(fp);
  VectorX theta0(2);
  theta0 << s.filter.S_v0[0], s.filter.S_v0[1];
  const MultirateFilterOptions options = multirate_options(s.filter);
  return e.make_seed({fp, model, theta0, options});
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
