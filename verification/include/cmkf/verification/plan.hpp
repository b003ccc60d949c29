#pragma once
/// @file plan.hpp
/// `cmkf plan`: before a campaign runs, the probability that `cmkf verify` detects the
/// configured filter's noise mismatch, per check and for the family, and the number of runs
/// that reach a given power, predicted from the model alone (docs/math.md, "Planning a
/// campaign"): the mismatched filter's actual error covariance (mismatch.hpp) gives each
/// statistic's mean and spread under the alternative, the check's test gives its detection.
#include <cstdint>
#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <vector>

#include "cmkf/format/campaign_format.hpp"
#include "cmkf/format/command_summary.hpp"

namespace cmkf::verification {

struct PlanOptions {
  std::string requirements = "builtin";           ///< as `cmkf verify --requirements`
  std::optional<double> alpha_family;             ///< default: the requirements' alpha_family
  double power = 0.95;                            ///< the detection probability to size for
  std::int64_t runs = 100;                        ///< also predict at this campaign size
  std::int64_t max_runs = std::int64_t{1} << 40;  ///< the largest size considered
};

/// One check of the verdict's family, as predicted.
struct CheckForecast {
  std::string id, requirement, window;
  std::string test;                ///< "t across runs", "chi-square of the runs' average", ...
  std::string group;               ///< checks of one statistic over disjoint windows or checkpoints
  double expected = 0.0;           ///< its value for a consistent filter
  double mean = 0.0;               ///< its predicted value (per run: the window average, r(L), ...)
  double sd = 0.0;                 ///< the predicted spread of one run's value (NaN: not used)
  double detection = 0.0;          ///< at the planned size (PlanResult::runs), else at `runs`
  double detection_at_runs = 0.0;  ///< at PlanOptions::runs
  std::string note;
};

struct PlanResult {
  double duration = 0.0;
  double alpha_family = 0.0, alpha_each = 0.0;  ///< alpha_each = alpha_family / tests
  std::size_t tests = 0;
  double power = 0.0;
  std::optional<std::int64_t> runs;     ///< the smallest size predicted to reach `power`
  double detection = 0.0;               ///< the family's at `runs` (or at runs_evaluated)
  std::int64_t runs_evaluated = 0;      ///< PlanOptions::runs
  double detection_at_runs = 0.0;       ///< the family's at runs_evaluated
  double detection_bound = 0.0;         ///< its union bound min(1, sum) at runs_evaluated
  std::vector<std::string> carried_by;  ///< the checks of the group that carries `detection`
  std::vector<CheckForecast> checks;
  std::string message;

  nlohmann::json to_json() const;
};

/// The prediction for campaign `c` (planned_campaign of the scenario).
/// @throws io::InputError for options out of range, an unreadable requirements file, or a
///         model the prediction does not cover (F, B or H of the filter and the truth differ).
PlanResult plan_campaign(const io::PlannedCampaign& c, const PlanOptions& options);

struct PlanCommandOptions {
  io::PlannedCampaign campaign;
  PlanOptions plan;
  /// The resolved scenario, recorded in plan.json (null where not given).
  std::shared_ptr<const nlohmann::json> config;
  std::string out;
};
/// Writes DIR/plan.json and DIR/plan.md; the summary's message is plan.md's text.
io::CommandSummary run_plan(const PlanCommandOptions& options);

}  // namespace cmkf::verification
