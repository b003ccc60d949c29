#pragma once
/// @file scenario.hpp
/// Scenario / configuration: the built-in `seed` scenario (the paper's numbers) or a TOML file,
/// overlaid with `--set KEY=VALUE` (dotted keys, TOML values). Every key is checked: unknown
/// keys, wrong types, wrong array lengths, non-finite or out-of-range values are InputErrors
/// located at the offending key's file and line.
///
/// A TOML file with a `[model]` table is a model file (docs/model-files.md, model_spec.hpp):
/// it shares dt, duration, [campaign] and filter.estimator with the seed form and fills
/// Scenario::model; the seed form's keys below are then not used.
///
/// Seed-form keys (units SI):
///   dt, duration
///   [truth]          S_v (2), sigma_ss (2), tau (2), R_diag (4), vrw_shape ("gaussian" |
///                    "student_t4"), fix_delay (steps, 0..1000): the last two inject faults
///   [truth.profile]  radius, period
///   [filter]         S_v0 (2), sigma_ss (2), tau (2), R_diag (4), estimator ("cm" | "fixed" |
///                    "ml" | "gls" | "als" | "sage_husa" | "vb", or an array of them for a
///                    paired comparison; "seed", the old name of "cm", is read as "cm" with a
///                    note: Scenario::notes), qa_form ("note" | "paper"); the baselines' settings
///                    in [filter.gls] lags, [filter.als] lags, solve_every,
///                    [filter.sage_husa] fading, [filter.vb] tau, rho, iterations (also in a
///                    model file's [filter])
///   [campaign]       runs, seed, record_every, checkpoints, raw_runs, raw_every, block,
///                    chunk_runs (read by `cmkf campaign`; accepted and ignored elsewhere)
#include <array>
#include <cstdint>
#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "cmkf/als_estimator.hpp"
#include "cmkf/gls_estimator.hpp"
#include "cmkf/sage_husa_estimator.hpp"
#include "cmkf/seed_model.hpp"
#include "cmkf/simulator.hpp"
#include "cmkf/vb_estimator.hpp"

namespace cmkf::mc {

struct FilterConfig {
  std::array<double, 2> S_v0{2e-6, 2e-6};
  std::array<double, 2> sigma_ss{1e-3, 1e-3};
  std::array<double, 2> tau{3600.0, 3600.0};
  std::array<double, 4> R_diag{1e-8, 1e-6, 1e-8, 1e-6};
  std::string estimator = "cm";  ///< the estimator a campaign runs: estimators.front()
  /// Every estimator listed (`estimator = ["cm", "ml"]`): `cmkf campaign` runs one campaign per
  /// estimator on the same simulated data (same seed, so the comparison is paired).
  std::vector<std::string> estimators{"cm"};
  seed::QaForm qa_form = seed::QaForm::Note;
  /// The baselines' settings (docs/baselines.md), in both forms: [filter.gls] lags,
  /// [filter.als] lags and solve_every, [filter.sage_husa] fading, [filter.vb] tau, rho and
  /// iterations. Defaults: the library's.
  GlsOptions gls;
  AlsOptions als;
  SageHusaOptions sage_husa;
  VbOptions vb;
};

/// Bounds of the baselines' settings in a configuration (narrower than the library's): GLS's
/// moment vector has (lags + 1) n^2 rows and its weights cost O(rows^3) memory and time; ALS
/// costs O(lags m^2) per step.
inline constexpr std::int64_t kMaxConfigGlsLags = 16;
inline constexpr std::int64_t kMaxConfigAlsLags = 100;
inline constexpr std::int64_t kMaxConfigAlsSolveEvery = 1000000;
inline constexpr std::int64_t kMaxConfigVbIterations = 100;
inline constexpr double kMaxConfigVbTau = 1e12;

/// Bounds of campaign.runs (and --runs): the ensemble statistics of verification need two
/// runs at least; 2^40 keeps every run index and count exact in a double.
inline constexpr std::int64_t kMinCampaignRuns = 2;
inline constexpr std::int64_t kMaxCampaignRuns = std::int64_t{1} << 40;
/// Bound of a run's step count duration / dt: step indices and times stay exact.
inline constexpr std::int64_t kMaxSteps = std::int64_t{1} << 40;
/// Bound of campaign.chunk_runs: a chunk is held in memory whole (per recorded step and
/// parameter, one histogram bin per run), and there is no use in a chunk larger than this.
inline constexpr std::int64_t kMaxChunkRuns = std::int64_t{1} << 16;

/// The `[campaign]` table: what a Monte Carlo campaign runs and records (see campaign.hpp).
struct CampaignConfig {
  std::int64_t runs = 100;         ///< number of runs, in [kMinCampaignRuns, kMaxCampaignRuns]
  std::uint64_t seed = 1;          ///< campaign seed; run r uses the streams (seed, r, axis)
  std::int64_t record_every = 10;  ///< ensemble.csv rows at k = 0, e, 2e, ... and K
  /// Times (s) at which each run's S_v is kept in runs.csv: in [dt, duration], at least one
  /// step apart (each is a distinct step). Default: 60, 300, 600, 1200, ..., 3600 clipped to the
  /// duration.
  std::vector<double> checkpoints;
  bool checkpoints_given = false;  ///< whether the list came from the configuration
  /// Runs 0 .. raw_runs-1 also write raw/run_NNNN.csv, every raw_every-th step (1 = every
  /// step). The defaults keep what the seed's figures draw (one run for Figs. 2-5, a few for
  /// Fig. 6) at 1 s resolution: about 2 MB per raw run of an hour, so that a default campaign's
  /// outputs stay small at any number of runs (docs/cli.md, "Monte Carlo campaigns").
  std::int64_t raw_runs = 5;
  std::int64_t raw_every = 10;
  double block = 60.0;             ///< s, length of the blocks of blocks.csv
  /// Runs per checkpointed chunk (the unit of threads, shards, resume and the fixed-order
  /// reduction). Default clamp(ceil(runs / 256), 4, 256); part of the configuration because the
  /// reduction order, hence the last bits of ensemble.csv, depends on it.
  std::int64_t chunk_runs = 0;
  bool chunk_runs_given = false;
};

/// The default checkpoint times before clipping to the duration.
const std::vector<double>& default_checkpoints();

struct ModelSpec;  // model_spec.hpp

struct Scenario {
  std::string source = "seed";         ///< "seed" or the TOML file's path
  std::vector<std::string> overrides;  ///< the --set arguments, in order
  double dt = 0.1;
  double duration = 3600.0;
  seed::TruthParameters truth;  ///< truth.dt mirrors dt
  FilterConfig filter;
  CampaignConfig campaign;  ///< resolved: checkpoints clipped, chunk_runs computed
  /// A model file's model (a TOML with a `[model]` table); null for the built-in seed
  /// scenario and seed-form TOML files, whose truth/filter are the fields above.
  std::shared_ptr<const ModelSpec> model;
  /// How the configuration was read, one line each (an old name read as the current one:
  /// format/include/cmkf/format/estimator_name.hpp): the commands that load a scenario hand
  /// them on as their io::CommandSummary::notes.
  std::vector<std::string> notes;

  /// The filter's model parameters (dt from the scenario).
  seed::FilterParameters filter_parameters() const;
  /// Number of simulation steps, round(duration / dt).
  std::int64_t steps() const;
};

/// Estimator names the configuration accepts.
const std::vector<std::string>& known_estimators();

/// The built-in seed scenario as TOML text (documented defaults; also what docs/cli.md shows).
const std::string& seed_scenario_toml();

/// The source name of the index-th (1-based) --set option in error locations: `--set[index]`.
std::string override_source(std::size_t index);

/// Loads `name` ("seed" or a TOML path) and applies the --set overlays in order.
/// @throws io::InputError with file and line of the problem.
Scenario load_scenario(const std::string& name, const std::vector<std::string>& sets = {});

/// Parses TOML text (source name used in errors) and applies overlays.
Scenario parse_scenario(const std::string& toml_text, const std::string& source,
                        const std::vector<std::string>& sets = {});

/// Refuses a model file where only the seed form is supported (`what` names the command, e.g.
/// "cmkf simulate"). @throws io::InputError `SOURCE:0: ...` when s.model is set.
void require_seed_form(const Scenario& s, const std::string& what);

/// The resolved configuration, for outputs (deterministic key order). Does not include the
/// `[campaign]` table; see campaign_to_json. A model scenario gives {source, overrides, dt,
/// duration, model: ModelSpec::to_json(), filter: {estimator}}.
nlohmann::json to_json(const Scenario& s);

/// The resolved `[campaign]` table (runs, seed, record_every, checkpoints, raw_runs, raw_every,
/// block, chunk_runs).
nlohmann::json campaign_to_json(const CampaignConfig& c);

std::string to_string(seed::QaForm f);

}  // namespace cmkf::mc
