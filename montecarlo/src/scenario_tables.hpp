#pragma once
// Table readers shared by the seed scenario and model files (both in scenario.cpp's
// parse_scenario; docs/model-files.md): the estimator list and the seed's truth keys.
#include <nlohmann/json.hpp>
#include "cmkf/montecarlo/scenario.hpp"
#include "cmkf/multirate_filter.hpp"
#include "toml_reader.hpp"

namespace cmkf::mc::detail {

/// `estimator` of the [filter] table `t` (read through `r`): one known name or a list of
/// distinct known names; fills f.estimator (the first) and f.estimators, with covariance
/// matching's old name "seed" read as "cm" and one line added to `notes` for it
/// (Scenario::notes). Also the baselines' sub-tables `gls`, `als`, `sage_husa` (FilterConfig),
/// each key range-checked.
void read_estimators(TableReader& r, const toml::table& t, FilterConfig& f,
                     std::vector<std::string>& notes);

/// The baselines' settings as the configuration records them: an object per baseline that
/// f.estimators lists (none for the others, so their configurations are unchanged).
nlohmann::json estimator_options_to_json(const FilterConfig& f);
/// Reads them back (scenario_from_config). @throws nlohmann::json::exception on a wrong shape.
void estimator_options_from_json(const nlohmann::json& filter, FilterConfig& f);

/// The library filter's options with the configured baselines' settings (model files).
MultirateFilterOptions multirate_options(const FilterConfig& f);

/// The node of estimator `i` of that key (the key itself for a single name).
const toml::node& estimator_node(const toml::node& key, std::size_t i);

/// The seed simulator's truth keys (S_v, sigma_ss, tau, R_diag, vrw_shape, fix_delay and the
/// `profile` sub-table) of table `t`, whose dotted path is `prefix` ("truth." or
/// "truth.seed."); every other key is refused.
void read_seed_truth(const toml::table& t, const std::string& prefix, const std::string& source,
                     seed::TruthParameters& p);

}  // namespace cmkf::mc::detail
