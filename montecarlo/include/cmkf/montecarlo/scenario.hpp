#pragma once
/// @file scenario.hpp
/// Scenario / configuration: the built-in `seed` scenario (the paper's numbers) or a TOML file,
/// overlaid with `--set KEY=VALUE` (dotted keys, TOML values). Every key is checked: unknown
/// keys, wrong types, wrong array lengths, non-finite or out-of-range values are InputErrors
/// located at the offending key's file and line.
///
/// Keys (units SI):
///   dt, duration
///   [truth]          S_v (2), sigma_ss (2), tau (2), R_diag (4)
///   [truth.profile]  radius, period
///   [filter]         S_v0 (2), sigma_ss (2), tau (2), R_diag (4), estimator ("seed" | "fixed"),
///                    qa_form ("note" | "paper")
#include <array>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cmkf/seed_model.hpp"
#include "cmkf/simulator.hpp"

namespace cmkf::mc {

struct FilterConfig {
  std::array<double, 2> S_v0{2e-6, 2e-6};
  std::array<double, 2> sigma_ss{1e-3, 1e-3};
  std::array<double, 2> tau{3600.0, 3600.0};
  std::array<double, 4> R_diag{1e-8, 1e-6, 1e-8, 1e-6};
  std::string estimator = "seed";
  seed::QaForm qa_form = seed::QaForm::Note;
};

struct Scenario {
  std::string source = "seed";         ///< "seed" or the TOML file's path
  std::vector<std::string> overrides;  ///< the --set arguments, in order
  double dt = 0.1;
  double duration = 3600.0;
  seed::TruthParameters truth;  ///< truth.dt mirrors dt
  FilterConfig filter;

  /// The filter's model parameters (dt from the scenario).
  seed::FilterParameters filter_parameters() const;
  /// Number of simulation steps, round(duration / dt).
  std::int64_t steps() const;
};

/// Estimator names the configuration accepts.
const std::vector<std::string>& known_estimators();

/// The built-in seed scenario as TOML text (documented defaults; also what README shows).
const std::string& seed_scenario_toml();

/// Loads `name` ("seed" or a TOML path) and applies the --set overlays in order.
/// @throws InputError with file and line of the problem.
Scenario load_scenario(const std::string& name, const std::vector<std::string>& sets = {});

/// Parses TOML text (source name used in errors) and applies overlays.
Scenario parse_scenario(const std::string& toml_text, const std::string& source,
                        const std::vector<std::string>& sets = {});

/// The resolved configuration, for outputs (deterministic key order).
nlohmann::json to_json(const Scenario& s);

std::string to_string(seed::QaForm f);

}  // namespace cmkf::mc
