// The campaign plan: which steps are recorded, checkpointed and blocked, the layout of the
// files, campaign.json's model description, and the fingerprint of everything the numbers
// depend on (checkpoints of another configuration are refused by it).
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "campaign_engine.hpp"
#include "cmkf/error.hpp"
#include "cmkf/estimator_registry.hpp"
#include "cmkf/filter_under_test.hpp"
#include "cmkf/format/estimator_name.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/montecarlo/model_spec.hpp"
#include "scenario_tables.hpp"
#include "seed_kernel.hpp"

namespace cmkf::mc::detail {

namespace {

// Step in force at time t: the last k with k dt <= t (to a relative 1e-9 of a step, so that
// t = 0.3 at dt = 0.1 is step 3).
using io::step_at;

// A model file's measurement cadence constrains the recording grid: every recorded step and
// every block boundary is a measurement step, so that NIS columns average the same number of
// measurements in every row (docs/model-files.md, "Measurement rate").
void check_cadence(const Scenario& s, int every) {
  const CampaignConfig& c = s.campaign;
  if (c.record_every % every != 0)
    throw io::InputError(
        "<configuration>", 0,
        fmt::format("campaign.record_every = {} must be a multiple of the model's measure_every "
                    "= {} (recorded steps are measurement steps)",
                    c.record_every, every));
  const double steps = c.block / s.dt;
  const double whole = std::round(steps);
  // fmod, not an integer cast: a block of 1e300 s is 1e301 steps, beyond any integer type
  // (the cast was undefined behaviour, found by UBSan); fmod of a whole double is exact.
  if (!(std::abs(steps - whole) <= 1e-9 * std::max(1.0, whole)) ||
      std::fmod(whole, static_cast<double>(every)) != 0.0)
    throw io::InputError(
        "<configuration>", 0,
        fmt::format("campaign.block = {} s is {} base steps of dt = {} s; it must be a whole "
                    "multiple of the model's measure_every = {} steps",
                    c.block, steps, s.dt, every));
}

// A chunk is held whole in memory by each worker (ChunkData: per recorded step its sums, and
// per recorded step and parameter a histogram bin per run). Refused up front when that would
// not fit, instead of failing to allocate in the middle of the campaign.
constexpr double kGiB = 1024.0 * 1024.0 * 1024.0;
constexpr double kChunkMemoryBudget = 1.0 * kGiB;  // bytes per chunk

void check_chunk_memory(const Plan& p, const CampaignConfig& c) {
  const double recorded =
      std::floor(static_cast<double>(p.K) / static_cast<double>(c.record_every)) + 2.0;
  const double params = static_cast<double>(p.layout.p());
  const double per_step = 8.0 * static_cast<double>(sums_per_step(p.layout.n())) + 48.0 * params;
  const double bins = 4.0 * params * static_cast<double>(p.chunk_runs);
  const double bytes = recorded * (per_step + bins);
  if (bytes > kChunkMemoryBudget)
    throw io::InputError(
        "<configuration>", 0,
        fmt::format("a chunk of campaign.chunk_runs = {} runs with {:.0f} recorded steps "
                    "(campaign.record_every = {}) needs {:.1f} GiB of memory per worker, more "
                    "than the {:.0f} GiB allowed: lower campaign.chunk_runs or raise "
                    "campaign.record_every",
                    p.chunk_runs, recorded, c.record_every, bytes / kGiB,
                    kChunkMemoryBudget / kGiB));
}

// The ranges make_plan's arithmetic needs (steps, chunk and block counts). The scenario
// parser refuses values outside them at their key; these hold the same for a configuration
// rebuilt from a checkpoint folder's record (plan_from_checkpoint_config).
void ensure_plannable(const Scenario& s) {
  const CampaignConfig& c = s.campaign;
  CMKF_ENSURE(std::isfinite(s.dt) && s.dt > 0.0, "dt = {} s must be positive and finite", s.dt);
  CMKF_ENSURE(std::isfinite(s.duration) && s.duration / s.dt >= 1.0 &&
                  s.duration / s.dt <= static_cast<double>(kMaxSteps),
              "duration = {} s must hold 1 to {} steps of dt = {} s", s.duration, kMaxSteps, s.dt);
  CMKF_ENSURE(c.runs >= kMinCampaignRuns && c.runs <= kMaxCampaignRuns,
              "campaign.runs = {} must be in [{}, {}]", c.runs, kMinCampaignRuns, kMaxCampaignRuns);
  CMKF_ENSURE(c.chunk_runs >= 1 && c.chunk_runs <= kMaxChunkRuns,
              "campaign.chunk_runs = {} must be in [1, {}]", c.chunk_runs, kMaxChunkRuns);
  CMKF_ENSURE(c.record_every >= 1 && c.raw_every >= 1 && c.raw_runs >= 0,
              "campaign.record_every = {} and raw_every = {} must be at least 1, raw_runs = {} "
              "at least 0",
              c.record_every, c.raw_every, c.raw_runs);
  CMKF_ENSURE(std::isfinite(c.block) && c.block > 0.0, "campaign.block = {} s must be positive",
              c.block);
  for (double t : c.checkpoints)
    CMKF_ENSURE(std::isfinite(t) && t > 0.0, "campaign.checkpoints holds {} s", t);
}

// Every estimator has a raw estimate from its first samples on, except ALS, which solves every
// solve_every innovations once it has more than `lags` (docs/baselines.md, "als"): a first
// checkpoint before that would record no estimate, which verification refuses after the whole
// campaign ran. Refused here, before any run.
void require_estimate_by_first_checkpoint(const Plan& p) {
  const Scenario& s = p.scenario;
  if (!p.filter_name.empty() || s.filter.estimator != "als" || p.ck_steps.empty()) return;
  const std::int64_t every = s.filter.als.solve_every;
  const std::int64_t first = every * ((s.filter.als.lags + every) / every);  // > lags
  const std::int64_t have = p.ck_steps.front() / p.measure_every;            // z_1 .. z_K
  if (have >= first) return;
  throw io::InputError(
      "<configuration>", 0,
      fmt::format("estimator \"als\" makes its first estimate after {} measurements following "
                  "z_0 (filter.als.lags = {}, solve_every = {}), at t = {} s, but the first "
                  "checkpoint t = {} s has {}: lower filter.als.lags or solve_every, or move "
                  "campaign.checkpoints",
                  first, s.filter.als.lags, every,
                  static_cast<double>(first * p.measure_every) * p.dt,
                  s.campaign.checkpoints.front(), have));
}

}  // namespace

std::string plan_fingerprint(const Scenario& s, const UserFilterInfo* user) {
  nlohmann::json f;
  f["format"] = kChunkFormatVersion;
  f["engine"] = s.model ? "model-kernel" : "seed-kernel-lanes";
  f["scenario"] = to_json(s);
  f["scenario"].erase("source");
  f["scenario"].erase("overrides");
  f["campaign"] = campaign_to_json(s.campaign);
  // Where the model file was read from does not change the numbers.
  if (f["scenario"].contains("model")) f["scenario"]["model"].erase("source");
  if (user) f["user_filter"] = {{"name", user->name}, {"adaptive", user->adaptive}};
  return f.dump();
}

Plan make_plan(const Scenario& s, const UserFilterInfo* user) {
  ensure_plannable(s);
  const std::string filter_name = user ? user->name : std::string();
  Plan p;
  p.scenario = s;
  p.K = s.steps();
  p.dt = s.dt;
  const CampaignConfig& c = s.campaign;
  p.runs = c.runs;
  p.seed = c.seed;
  p.chunk_runs = c.chunk_runs;
  p.chunks = (p.runs + p.chunk_runs - 1) / p.chunk_runs;
  if (s.filter.estimators.size() > 1)
    throw io::InputError(
        "<configuration>", 0,
        fmt::format("filter.estimator lists {} estimators ({}); one campaign runs one: "
                    "`cmkf campaign` runs the list as a paired comparison, one "
                    "folder per estimator",
                    s.filter.estimators.size(), fmt::join(s.filter.estimators, ", ")));
  p.filter_name = filter_name;
  p.estimator = filter_name.empty() ? s.filter.estimator : filter_name;
  io::CampaignInfo info;
  if (s.model) {
    const ModelSpec& m = *s.model;
    p.layout = m.layout();
    if (!m.component_every.empty())
      throw io::InputError(m.source, 0,
                           "model.measure_every gives one interval per component: that runs on "
                           "recordings (cmkf simulate, cmkf estimate); a campaign needs one "
                           "interval for every component");
    p.measure_every = m.measure_every;
    check_cadence(s, p.measure_every);
    info.kind = "model";
    info.name = m.name;
    info.truth = m.truth;
    info.filter = m.filter;
    // The built-in filter estimates theta unless it holds theta0 ("fixed").
    p.adaptive = user ? user->adaptive : s.filter.estimator != "fixed";
  } else {
    p.layout = seed_layout();
    info.kind = "seed";
    info.name = "seed";
    seed_model_matrices(s, info.truth, info.filter);
    p.adaptive = s.filter.estimator != "fixed";
    CMKF_ENSURE(user == nullptr, "the seed scenario runs its own filter");
  }
  check_chunk_memory(p, c);
  for (std::int64_t k = 0; k <= p.K; k += c.record_every) p.rec_steps.push_back(k);
  if (p.rec_steps.back() != p.K) p.rec_steps.push_back(p.K);
  for (double t : c.checkpoints) p.ck_steps.push_back(std::min(p.K, step_at(t, p.dt)));
  require_estimate_by_first_checkpoint(p);
  // Blocks: block b covers the steps with t_k in (b B, (b+1) B].
  std::int64_t prev = 0;
  const double t_end = static_cast<double>(p.K) * p.dt;
  for (std::int64_t b = 0; prev < p.K; ++b) {
    // A block boundary at or past the run's end is the end (and step_at is never asked for a
    // step beyond K: a block of 1e300 s is one block, not an overflow or an endless loop).
    const double t_b = static_cast<double>(b + 1) * c.block;
    const std::int64_t end = t_b >= t_end ? p.K : std::min(p.K, step_at(t_b, p.dt));
    if (end > prev) {
      p.block_index.push_back(b);
      p.block_end.push_back(end);
      p.block_t0.push_back(static_cast<double>(b) * c.block);
      p.block_t1.push_back(std::min(static_cast<double>(b + 1) * c.block, t_end));
      prev = end;
    }
  }
  // Whiteness window (docs/math.md, "Whiteness"): the steps after the first sixth of the run,
  // where the built-in requirements' windows start (verification/requirements.toml).
  p.white_start = p.K / 6;
  p.raw_runs = std::min(c.raw_runs, p.runs);
  p.raw_every = c.raw_every;

  info.layout = p.layout;
  info.dt = p.dt;
  info.duration = s.duration;
  info.steps = p.K;
  info.measure_every = p.measure_every;
  info.runs = p.runs;
  info.seed = p.seed;
  info.estimator = p.estimator;
  info.adaptive = p.adaptive;
  info.checkpoints = c.checkpoints;
  p.model = info.model_json();
  p.info = std::move(info);

  p.config = to_json(s);
  p.config["campaign"] = campaign_to_json(c);
  if (user) p.config["user_filter"] = {{"name", user->name}, {"adaptive", user->adaptive}};
  p.fingerprint = plan_fingerprint(s, user);
  p.fingerprint_hash = fnv1a(p.fingerprint.data(), p.fingerprint.size());
  return p;
}

namespace {

seed::TruthParameters seed_truth_from_json(const nlohmann::json& t, double dt) {
  const auto arr2 = [](const nlohmann::json& v) { return v.get<std::array<double, 2>>(); };
  seed::TruthParameters truth;
  truth.dt = dt;
  truth.S_v = arr2(t.at("S_v"));
  truth.sigma_ss = arr2(t.at("sigma_ss"));
  truth.tau = arr2(t.at("tau"));
  truth.R_diag = t.at("R_diag").get<std::array<double, 4>>();
  truth.vrw_shape = t.value("vrw_shape", std::string("gaussian")) == "student_t4"
                        ? seed::NoiseShape::StudentT4
                        : seed::NoiseShape::Gaussian;
  truth.fix_delay = t.value("fix_delay", 0);
  truth.profile.radius = t.at("profile").at("radius").get<double>();
  truth.profile.period = t.at("profile").at("period").get<double>();
  return truth;
}

}  // namespace

// The scenario a checkpointed campaign was planned from (.chunks/config.json "config"): a
// model file's model from its recorded resolved form (ModelSpec::to_json), the seed scenario's
// parameters from their keys. `file` names the document in messages.
Scenario scenario_from_config(const nlohmann::json& j, const std::string& file) {
  Scenario s;
  const auto arr2 = [](const nlohmann::json& v) { return v.get<std::array<double, 2>>(); };
  s.source = j.at("source").get<std::string>();
  s.overrides = j.at("overrides").get<std::vector<std::string>>();
  s.dt = j.at("dt").get<double>();
  s.duration = j.at("duration").get<double>();
  if (j.contains("model")) {
    s.model = std::make_shared<const ModelSpec>(model_spec_from_json(j.at("model"), file));
  } else {
    s.truth = seed_truth_from_json(j.at("truth"), s.dt);
  }
  const auto& f = j.at("filter");
  s.filter.estimator = f.at("estimator").get<std::string>();
  s.filter.estimators = {s.filter.estimator};
  detail::estimator_options_from_json(f, s.filter);
  if (!s.model) {
    s.filter.S_v0 = arr2(f.at("S_v0"));
    s.filter.sigma_ss = arr2(f.at("sigma_ss"));
    s.filter.tau = arr2(f.at("tau"));
    s.filter.R_diag = f.at("R_diag").get<std::array<double, 4>>();
    s.filter.qa_form =
        f.at("qa_form").get<std::string>() == "paper" ? seed::QaForm::Paper : seed::QaForm::Note;
  }
  const auto& c = j.at("campaign");
  s.campaign.runs = c.at("runs").get<std::int64_t>();
  s.campaign.seed = c.at("seed").get<std::uint64_t>();
  s.campaign.record_every = c.at("record_every").get<std::int64_t>();
  s.campaign.checkpoints = c.at("checkpoints").get<std::vector<double>>();
  s.campaign.checkpoints_given = true;
  s.campaign.raw_runs = c.at("raw_runs").get<std::int64_t>();
  s.campaign.raw_every = c.at("raw_every").get<std::int64_t>();
  s.campaign.block = c.at("block").get<double>();
  s.campaign.chunk_runs = c.at("chunk_runs").get<std::int64_t>();
  s.campaign.chunk_runs_given = true;
  return s;
}

// A user filter (CampaignOptions::filter_factory) checked before any work: it needs a name and
// a model file, and one filter started as run 0 starts tells whether it estimates the model's
// parameters (all of them) or none.
UserFilterInfo probe_user_filter(const Scenario& s, const CampaignOptions& o) {
  if (!o.filter_factory)
    throw io::InputError("<command line>", 0,
                         fmt::format("filter name '{}' given without a filter", o.filter_name));
  if (o.filter_name.empty())
    throw io::InputError("<command line>", 0, "a user filter needs a name (filter_name)");
  // verify reads the recorded name to choose the predicted spread of theta: a user's filter
  // named like a built-in estimator would be judged by that estimator's theory.
  if (find_estimator(o.filter_name) != nullptr || o.filter_name == io::kCovarianceMatchingOldName)
    throw io::InputError("<command line>", 0,
                         fmt::format("the user filter's name '{}' is a built-in estimator's "
                                     "(known: {}); give it a name of its own",
                                     o.filter_name, fmt::join(estimator_names(), ", ")));
  if (!s.model)
    throw io::InputError(s.source, 0,
                         fmt::format("the filter '{}' needs a model file (a [model] table): the "
                                     "seed scenario runs its own filter",
                                     o.filter_name));
  const ModelSpec& m = *s.model;
  const std::unique_ptr<FilterUnderTest> f = o.filter_factory();
  CMKF_ENSURE(f != nullptr, "the filter factory of '{}' returned no filter", o.filter_name);
  FilterContext ctx;
  ctx.dt = s.dt;
  ctx.measure_every = m.measure_every;
  ctx.x0 = m.filter_x0;
  ctx.P0 = m.filter_P0;
  ctx.theta0 = m.filter.theta;
  ctx.seed = s.campaign.seed;
  ctx.run = 0;
  f->start(ctx);
  const auto reported = f->parameters().size();
  const auto p = static_cast<Eigen::Index>(m.parameters.size());
  if (reported != 0 && reported != p)
    throw io::InputError(s.source, 0,
                         fmt::format("the filter '{}' reports {} noise parameters but the model "
                                     "has {} ({})",
                                     o.filter_name, reported, p, fmt::join(m.parameters, ", ")));
  return {o.filter_name, reported != 0};
}

Plan plan_from_checkpoint_config(const nlohmann::json& doc, const std::string& file) {
  if (!doc.is_object())
    throw io::InputError(file, 0, fmt::format("expected a JSON object, got {}", doc.type_name()));
  const auto fp = doc.find("fingerprint");
  if (fp == doc.end() || !fp->is_string())
    throw io::InputError(file, 0, "\"fingerprint\" is missing or not a string");
  try {
    const nlohmann::json& config = doc.at("config");
    std::optional<UserFilterInfo> user;
    if (config.contains("user_filter"))
      user = UserFilterInfo{config.at("user_filter").at("name").get<std::string>(),
                            config.at("user_filter").at("adaptive").get<bool>()};
    const Scenario s = scenario_from_config(config, file);
    // The record must give its own fingerprint before any of its values is used: an altered
    // configuration (a checksum, not a signature: docs/robustness.md) is refused here.
    if (plan_fingerprint(s, user ? &*user : nullptr) != fp->get<std::string>())
      throw io::InputError(file, 0,
                           "checkpoints written by another version of cmkf, or altered: the "
                           "recorded configuration does not give the recorded fingerprint");
    return make_plan(s, user ? &*user : nullptr);
  } catch (const io::InputError& e) {
    if (e.file() == file) throw;
    throw io::InputError(file, 0, e.reason());
  } catch (const nlohmann::json::exception& e) {
    throw io::InputError(file, 0, fmt::format("unreadable configuration: {}", e.what()));
  } catch (const cmkf::Error& e) {
    throw io::InputError(file, 0, fmt::format("unusable configuration: {}", e.what()));
  }
}

std::string run_range(const Plan& plan, std::int64_t chunk) {
  return fmt::format("runs {}-{}", plan.first_run(chunk),
                     plan.first_run(chunk) + plan.chunk_size(chunk) - 1);
}

}  // namespace cmkf::mc::detail

namespace cmkf::mc {

io::PlannedCampaign planned_campaign(const Scenario& s) {
  const detail::Plan p = detail::make_plan(s);
  const auto refuse = [](const std::string& what) {
    throw io::InputError("<configuration>", 0,
                         what +
                             ": `cmkf plan` predicts Gaussian noise mismatches of a filter "
                             "with fixed noise parameters only (docs/math.md, \"Planning a "
                             "campaign\")");
  };
  if (p.adaptive)
    refuse(fmt::format("filter.estimator = \"{}\" adapts its noise parameters (use \"fixed\")",
                       p.estimator));
  io::PlannedCampaign out;
  out.info = p.info;
  out.white_start = p.white_start;
  out.source = s.source;
  if (s.model) {
    const ModelSpec& m = *s.model;
    out.filter_P0 = m.filter_P0;
    // The initial offset x0 - filter_x0 enters as a second moment: its effect decays with the
    // filter's transient, long before the evaluation windows.
    const Eigen::VectorXd offset = m.x0 - m.filter_x0;
    out.error_P0 = m.P0 + offset * offset.transpose();
    // e_0 = x_0 - filter_x0 with x_0 ~ N(x0, P0): Cov(x_0, e_0) = P0.
    out.truth_mean0 = m.x0;
    out.truth_P0 = out.truth_error_P0 = m.P0;
    return out;
  }
  if (s.truth.vrw_shape != seed::NoiseShape::Gaussian) refuse("truth.vrw_shape is not gaussian");
  if (s.truth.fix_delay != 0) refuse(fmt::format("truth.fix_delay = {}", s.truth.fix_delay));
  // The filter starts from the first fix (seed::initial_state_from_fix): its initial error is
  // the fix noise and the truth's stationary bias.
  const seed::FilterParameters fp = s.filter_parameters();
  out.filter_P0 = seed::initial_state_from_fix(fp, Vector<4>::Zero()).P;
  out.error_P0 = Eigen::MatrixXd::Zero(6, 6);
  // The truth's bias starts stationary with mean zero and is the filter's initial bias error;
  // its position and velocity follow the trajectory (not a mean the plan needs: they do not
  // enter a mismatch of the bias time constant).
  out.truth_mean0 = Eigen::VectorXd::Constant(6, std::numeric_limits<double>::quiet_NaN());
  out.truth_P0 = Eigen::MatrixXd::Zero(6, 6);
  for (int a = 0; a < 2; ++a) {
    const double bias_var = s.truth.sigma_ss[static_cast<std::size_t>(a)] *
                            s.truth.sigma_ss[static_cast<std::size_t>(a)];
    out.error_P0(3 * a, 3 * a) = s.truth.R_diag[static_cast<std::size_t>(2 * a)];
    out.error_P0(3 * a + 1, 3 * a + 1) = s.truth.R_diag[static_cast<std::size_t>(2 * a + 1)];
    out.error_P0(3 * a + 2, 3 * a + 2) = bias_var;
    out.truth_mean0(3 * a + 2) = 0.0;
    out.truth_P0(3 * a + 2, 3 * a + 2) = bias_var;
  }
  out.truth_error_P0 = out.truth_P0;
  return out;
}

}  // namespace cmkf::mc
