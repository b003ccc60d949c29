#include "cmkf/montecarlo/scenario.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cmkf/estimator_registry.hpp"
#include "cmkf/format/estimator_name.hpp"
#include "cmkf/format/text_file.hpp"
#include "cmkf/montecarlo/model_spec.hpp"
#include "input_bounds.hpp"
#include "model_file.hpp"
#include "scenario_tables.hpp"
#include "seed_estimators.hpp"
#include "toml_reader.hpp"

namespace cmkf::mc {

namespace {

// Upper bounds of the seed scenario's physical keys (docs/cli.md, "What is validated"): far beyond
// any accelerometer or position fix, and small enough that the simulated quantities, their
// squares and the filter's covariance stay finite over the longest run (2^40 steps). A value
// like 1e300 would overflow them in the middle of a campaign.
constexpr double kMaxPsd = 1e6;        // S_v, S_v0: (m/s)^2 / s
constexpr double kMaxSigma = 1e6;      // sigma_ss: m/s^2
constexpr double kMaxVariance = 1e12;  // R_diag: m^2 and (m/s)^2
using detail::kMaxTime;                // tau, profile.period, dt: s (input_bounds.hpp)
constexpr double kMaxRadius = 1e9;     // profile.radius: m
constexpr double kMinPeriod = 1e-3;    // profile.period: s (the profile's acceleration r w^2)

}  // namespace

namespace detail {

void apply_override(toml::table& root, const std::string& assignment, int index) {
  const std::string src = override_source(static_cast<std::size_t>(index));
  // One option is one key: a line break would let TOML read further keys from the value.
  if (assignment.find_first_of("\n\r") != std::string::npos)
    throw io::InputError(src, 1,
                         "a --set option must be one line (KEY=VALUE), it holds a line break");
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw io::InputError(src, 1, fmt::format("expected KEY=VALUE, got '{}'", assignment));
  const std::string key = assignment.substr(0, eq);
  const std::string value = assignment.substr(eq + 1);
  toml::table parsed;
  try {
    parsed = toml::parse("v = " + value, std::string_view(src));
  } catch (const toml::parse_error& e) {
    throw io::InputError(src, 1,
                         fmt::format("value of {} is not a TOML value: {}", key, e.description()));
  }
  // Walk the dotted path, creating tables as needed.
  toml::table* t = &root;
  std::size_t start = 0;
  for (;;) {
    const auto dot = key.find('.', start);
    const std::string part = key.substr(start, dot == std::string::npos ? dot : dot - start);
    if (part.empty()) throw io::InputError(src, 1, fmt::format("malformed key '{}'", key));
    if (dot == std::string::npos) {
      // Move (not copy) the parsed value: toml++ keeps source positions only on moves, and
      // errors in the value must point at this --set option.
      parsed.get("v")->visit(
          [&](auto&& parsed_value) { t->insert_or_assign(part, std::move(parsed_value)); });
      return;
    }
    toml::node* n = t->get(part);
    if (!n) {
      // A table parsed from this option (not a default-constructed one), so that it carries
      // the source `--set[index]`, line 1: an unknown table is then reported at this option.
      toml::table created = toml::parse("t = {}", std::string_view(src));
      created.get("t")->visit([&](auto&& table) { t->insert_or_assign(part, std::move(table)); });
      n = t->get(part);
    }
    if (!n->is_table())
      throw io::InputError(src, 1, fmt::format("'{}' in key '{}' is not a table", part, key));
    t = n->as_table();
    start = dot + 1;
  }
}

const toml::node& estimator_node(const toml::node& key, std::size_t i) {
  return key.is_array() ? *key.as_array()->get(i) : key;
}

namespace {

void read_estimator_options(TableReader& r, FilterConfig& f) {
  const std::string& prefix = r.prefix();
  if (const toml::table* t = r.table("gls")) {
    TableReader g(*t, prefix + "gls.", r.source());
    std::int64_t v = 0;
    if (g.integer("lags", v, 0, kMaxConfigGlsLags)) f.gls.lags = static_cast<int>(v);
    g.finish();
  }
  if (const toml::table* t = r.table("als")) {
    TableReader a(*t, prefix + "als.", r.source());
    std::int64_t v = 0;
    if (a.integer("lags", v, 0, kMaxConfigAlsLags)) f.als.lags = static_cast<int>(v);
    if (a.integer("solve_every", v, 1, kMaxConfigAlsSolveEvery))
      f.als.solve_every = static_cast<int>(v);
    a.finish();
  }
  if (const toml::table* t = r.table("sage_husa")) {
    TableReader h(*t, prefix + "sage_husa.", r.source());
    double b = 0.0;
    if (h.number("fading", b, 0.0, true, 1.0)) {
      if (!(b < 1.0))
        fail_at(*t->get("fading"), r.source(),
                fmt::format("{}sage_husa.fading must be in (0, 1), got {}", prefix, b));
      f.sage_husa.fading = b;
    }
    h.finish();
  }
  if (const toml::table* t = r.table("vb")) {
    TableReader v(*t, prefix + "vb.", r.source());
    v.number("tau", f.vb.tau, 0.0, true, kMaxConfigVbTau);
    v.number("rho", f.vb.rho, 0.0, true, 1.0);
    std::int64_t it = 0;
    if (v.integer("iterations", it, 1, kMaxConfigVbIterations))
      f.vb.iterations = static_cast<int>(it);
    v.finish();
  }
}

bool lists(const FilterConfig& f, const char* name) {
  return std::find(f.estimators.begin(), f.estimators.end(), name) != f.estimators.end();
}

}  // namespace

nlohmann::json estimator_options_to_json(const FilterConfig& f) {
  nlohmann::json j = nlohmann::json::object();
  if (lists(f, "gls")) j["gls"] = {{"lags", f.gls.lags}};
  if (lists(f, "als")) j["als"] = {{"lags", f.als.lags}, {"solve_every", f.als.solve_every}};
  if (lists(f, "sage_husa")) j["sage_husa"] = {{"fading", f.sage_husa.fading}};
  if (lists(f, "vb"))
    j["vb"] = {{"tau", f.vb.tau}, {"rho", f.vb.rho}, {"iterations", f.vb.iterations}};
  return j;
}

void estimator_options_from_json(const nlohmann::json& filter, FilterConfig& f) {
  if (filter.contains("gls")) f.gls.lags = filter.at("gls").at("lags").get<int>();
  if (filter.contains("als")) {
    f.als.lags = filter.at("als").at("lags").get<int>();
    f.als.solve_every = filter.at("als").at("solve_every").get<int>();
  }
  if (filter.contains("sage_husa"))
    f.sage_husa.fading = filter.at("sage_husa").at("fading").get<double>();
  if (filter.contains("vb")) {
    const auto& v = filter.at("vb");
    f.vb.tau = v.at("tau").get<double>();
    f.vb.rho = v.at("rho").get<double>();
    f.vb.iterations = v.at("iterations").get<int>();
  }
}

MultirateFilterOptions multirate_options(const FilterConfig& f) {
  MultirateFilterOptions o;
  o.gls = f.gls;
  o.als = f.als;
  o.sage_husa = f.sage_husa;
  o.vb = f.vb;
  return o;
}

void read_estimators(TableReader& r, const toml::table& t, FilterConfig& f,
                     std::vector<std::string>& notes) {
  read_estimator_options(r, f);
  std::vector<std::string> names;
  if (!r.string_or_list("estimator", names)) return;
  const auto& known = known_estimators();
  const toml::node& where = *t.get("estimator");
  // Covariance matching's old name runs as "cm", with one note however often it is given.
  const bool old_name =
      std::find(names.begin(), names.end(), io::kCovarianceMatchingOldName) != names.end();
  for (auto& name : names) name = io::current_estimator_name(name);
  const auto first = names.begin();
  for (std::size_t i = 0; i < names.size(); ++i) {
    const toml::node& at = estimator_node(where, i);
    if (std::find(known.begin(), known.end(), names[i]) == known.end())
      fail_at(at, r.source(),
              fmt::format("filter.estimator must be one of {}, got \"{}\"", fmt::join(known, ", "),
                          names[i]));
    if (std::find(first, first + static_cast<std::ptrdiff_t>(i), names[i]) !=
        first + static_cast<std::ptrdiff_t>(i))
      fail_at(at, r.source(),
              fmt::format("filter.estimator lists \"{}\" twice{}", names[i],
                          old_name && names[i] == io::kCovarianceMatchingName
                              ? " (\"seed\" is its old name)"
                              : ""));
  }
  if (old_name) notes.push_back(io::old_estimator_name_note());
  f.estimator = names.front();
  f.estimators = std::move(names);
}

void read_seed_truth(const toml::table& t, const std::string& prefix, const std::string& source,
                     seed::TruthParameters& p) {
  TableReader r(t, prefix, source);
  r.numbers("S_v", p.S_v, 0.0, false, kMaxPsd);
  r.numbers("sigma_ss", p.sigma_ss, 0.0, true, kMaxSigma);
  r.numbers("tau", p.tau, 0.0, true, kMaxTime);
  r.numbers("R_diag", p.R_diag, 0.0, true, kMaxVariance);
  std::string shape;
  if (r.string("vrw_shape", shape)) {
    if (shape == "gaussian") {
      p.vrw_shape = seed::NoiseShape::Gaussian;
    } else if (shape == "student_t4") {
      p.vrw_shape = seed::NoiseShape::StudentT4;
    } else {
      fail_at(*t.get("vrw_shape"), source,
              fmt::format("{}vrw_shape must be \"gaussian\" or \"student_t4\", got \"{}\"", prefix,
                          shape));
    }
  }
  std::int64_t delay = 0;
  if (r.integer("fix_delay", delay, 0, 1000)) p.fix_delay = static_cast<int>(delay);
  if (const toml::table* pt = r.table("profile")) {
    TableReader pr(*pt, prefix + "profile.", source);
    pr.number("radius", p.profile.radius, 0.0, false, kMaxRadius);
    pr.number("period", p.profile.period, kMinPeriod, false, kMaxTime);
    pr.finish();
  }
  r.finish();
}

}  // namespace detail

namespace {

using detail::TableReader;

seed::QaForm parse_qa_form(const toml::node& n, const std::string& value, const std::string& src) {
  if (value == "note") return seed::QaForm::Note;
  if (value == "paper") return seed::QaForm::Paper;
  detail::fail_at(n, src,
                  fmt::format("filter.qa_form must be \"note\" or \"paper\", got \"{}\"", value));
}

void read_truth(TableReader& top, Scenario& s) {
  if (const toml::table* t = top.table("truth"))
    detail::read_seed_truth(*t, "truth.", top.source(), s.truth);
}

void read_filter(TableReader& top, Scenario& s) {
  const toml::table* t = top.table("filter");
  if (!t) return;
  TableReader r(*t, "filter.", top.source());
  r.numbers("S_v0", s.filter.S_v0, 0.0, true, kMaxPsd);
  r.numbers("sigma_ss", s.filter.sigma_ss, 0.0, true, kMaxSigma);
  r.numbers("tau", s.filter.tau, 0.0, true, kMaxTime);
  r.numbers("R_diag", s.filter.R_diag, 0.0, true, kMaxVariance);
  detail::read_estimators(r, *t, s.filter, s.notes);
  std::string qa;
  if (r.string("qa_form", qa))
    s.filter.qa_form = parse_qa_form(*t->get("qa_form"), qa, top.source());
  r.finish();
}

// The two forms of a scenario file, chosen by the presence of a `[model]` table: the seed
// scenario's keys (scenario.hpp) or a model file (model_spec.hpp, docs/model-files.md). Each
// reader consumes its tables and returns the checks to run once every key was read.
using Validation = std::function<void(Scenario&)>;
struct ScenarioForm {
  const char* marker;  ///< the top-level table that selects the form (nullptr: the default)
  Validation (*read)(TableReader& top, const toml::table& root, Scenario& s);
};

Validation read_seed_form(TableReader& top, const toml::table&, Scenario& s) {
  read_truth(top, s);
  read_filter(top, s);
  return [](Scenario&) {};
}

Validation read_model_form(TableReader& top, const toml::table& root, Scenario& s) {
  auto parsed = std::make_shared<detail::ParsedModel>(detail::read_model_file(top, root, s));
  return [parsed](Scenario& sc) {
    detail::validate_model(*parsed, sc);
    sc.model = std::make_shared<const ModelSpec>(std::move(parsed->spec));
  };
}

constexpr ScenarioForm kForms[] = {{"model", read_model_form}, {nullptr, read_seed_form}};

const ScenarioForm& scenario_form(const toml::table& root) {
  for (const auto& f : kForms)
    if (!f.marker || root.contains(f.marker)) return f;
  return kForms[std::size(kForms) - 1];
}

// Location of a key for errors found after the whole table was read (file:line of the key's
// value when present, else the file with line 0).
io::InputError error_at(const toml::table& root, const std::string& table, const std::string& key,
                        const std::string& source, const std::string& what) {
  const toml::node* n = nullptr;
  if (const toml::table* t = table.empty() ? &root : root[table].as_table()) n = t->get(key);
  if (!n) return io::InputError(source, 0, what);
  return io::InputError(detail::source_name(n->source(), source),
                        static_cast<long>(n->source().begin.line), what);
}

void read_campaign(TableReader& top, Scenario& s) {
  const toml::table* t = top.table("campaign");
  if (!t) return;
  TableReader r(*t, "campaign.", top.source());
  constexpr std::int64_t kMax = std::numeric_limits<std::int64_t>::max();
  r.integer("runs", s.campaign.runs, kMinCampaignRuns, kMaxCampaignRuns);
  std::int64_t seed = 0;
  if (r.integer("seed", seed, 0, kMax)) s.campaign.seed = static_cast<std::uint64_t>(seed);
  r.integer("record_every", s.campaign.record_every, 1, kMax);
  s.campaign.checkpoints_given = r.number_list("checkpoints", s.campaign.checkpoints, 0.0, true);
  r.integer("raw_runs", s.campaign.raw_runs, 0, kMax);
  r.integer("raw_every", s.campaign.raw_every, 1, kMax);
  r.number("block", s.campaign.block, 0.0, true);
  s.campaign.chunk_runs_given = r.integer("chunk_runs", s.campaign.chunk_runs, 1, kMaxChunkRuns);
  r.finish();
}

// Checks that need the whole configuration (duration, dt), and fills in the defaults that
// depend on it.
void resolve_campaign(const toml::table& root, Scenario& s) {
  CampaignConfig& c = s.campaign;
  const std::string& src = s.source;
  if (c.checkpoints_given) {
    for (std::size_t i = 0; i < c.checkpoints.size(); ++i) {
      // Each checkpoint is its own step (a relative tolerance for decimal multiples of dt).
      const double step = s.dt * (1.0 - 1e-9);
      if (i > 0 && !(c.checkpoints[i] - c.checkpoints[i - 1] >= step))
        throw error_at(root, "campaign", "checkpoints", src,
                       fmt::format("campaign.checkpoints must be increasing by one step (dt = {} "
                                   "s) at least, but [{}] = {} follows [{}] = {}",
                                   s.dt, i, c.checkpoints[i], i - 1, c.checkpoints[i - 1]));
      if (i == 0 && !(c.checkpoints[0] >= step))
        throw error_at(root, "campaign", "checkpoints", src,
                       fmt::format("campaign.checkpoints[0] = {} s is before the first step (dt "
                                   "= {} s)",
                                   c.checkpoints[0], s.dt));
      // A relative tolerance admits a checkpoint printed as the duration's decimal value.
      if (c.checkpoints[i] > s.duration * (1.0 + 1e-12))
        throw error_at(root, "campaign", "checkpoints", src,
                       fmt::format("campaign.checkpoints[{}] = {} s is beyond the duration {} s", i,
                                   c.checkpoints[i], s.duration));
    }
  } else {
    c.checkpoints.clear();
    for (double t : default_checkpoints())
      if (t <= s.duration * (1.0 + 1e-12)) c.checkpoints.push_back(t);
    // The last checkpoint is the end of the run, so that the final estimate and the parameter
    // checks describe the whole record (docs/cli.md, "Monte Carlo campaigns").
    if (c.checkpoints.empty() || s.duration - c.checkpoints.back() >= s.dt * (1.0 - 1e-9))
      c.checkpoints.push_back(s.duration);
  }
  if (c.block < s.dt * (1.0 - 1e-12))
    throw error_at(
        root, "campaign", "block", src,
        fmt::format("campaign.block = {} s is shorter than one step (dt = {} s)", c.block, s.dt));
  if (!c.chunk_runs_given) {
    // About 256 chunks (more beyond 65 536 runs), 4 to 256 runs each: enough chunks to balance
    // threads and shards, few enough checkpoint files, and a per-chunk memory (the chunk's
    // runs.csv and blocks.csv text) that stays bounded however many runs there are.
    c.chunk_runs = std::clamp<std::int64_t>((c.runs + 255) / 256, 4, 256);
  }
  // A chunk larger than the campaign is the campaign (and would only hold unused memory).
  c.chunk_runs = std::min(c.chunk_runs, c.runs);
}

}  // namespace

const std::vector<double>& default_checkpoints() {
  static const std::vector<double> t{60.0, 300.0, 600.0, 1200.0, 1800.0, 2400.0, 3000.0, 3600.0};
  return t;
}

const std::vector<std::string>& known_estimators() { return estimator_names(); }

const std::string& seed_scenario_toml() {
  static const std::string text =
      R"(# The seed scenario: Moghe, Zanetti & Akella, "Covariance matching filter for IMU error
# estimation" (simulation section), with the corrections of docs/math.md (Q_a uses T^3/4).
dt = 0.1            # s, IMU and fix period
duration = 3600.0   # s

[truth]
S_v = [1e-6, 1e-6]              # VRW PSD per axis, m^2/s^3
sigma_ss = [1e-3, 1e-3]         # steady-state bias std, m/s^2 (Q_b = 5.55e-11 at dt = 0.1)
tau = [3600.0, 3600.0]          # bias time constant, s
R_diag = [1e-8, 1e-6, 1e-8, 1e-6]  # fix noise: r_x (m^2), v_x (m^2/s^2), r_y, v_y
vrw_shape = "gaussian"          # fault injection: "student_t4" (heavy-tailed VRW, same variance)
fix_delay = 0                   # fault injection: fixes reported this many steps late

[truth.profile]
radius = 0.5        # m, table radius
period = 20.0       # s per revolution

[filter]
S_v0 = [2e-6, 2e-6]             # initial S_v guess, m^2/s^3
sigma_ss = [1e-3, 1e-3]
tau = [3600.0, 3600.0]
R_diag = [1e-8, 1e-6, 1e-8, 1e-6]
estimator = "cm"                # "cm" (covariance matching), "ml" (maximum likelihood),
                                # "fixed" (hold S_v0), the baselines "gls", "als",
                                # "sage_husa", or a list: a paired comparison
qa_form = "note"                # "note" (T^3/4) or "paper" (T^3/3)

[campaign]          # read by `cmkf campaign`
runs = 100
seed = 1
record_every = 10   # ensemble.csv every 10 steps (1 s)
raw_runs = 5        # raw/run_NNNN.csv for runs 0..4
raw_every = 10      # raw rows every 10 steps (1 s)
block = 60.0        # s, blocks.csv block length
# checkpoints = [60.0, 300.0, 600.0, 1200.0, 1800.0, 2400.0, 3000.0, 3600.0]  # default,
#               clipped to the duration
# chunk_runs = 4    # default clamp(ceil(runs / 256), 4, 256)
)";
  return text;
}

seed::FilterParameters Scenario::filter_parameters() const {
  seed::FilterParameters p;
  p.dt = dt;
  p.tau = filter.tau;
  p.sigma_ss = filter.sigma_ss;
  p.R_diag = filter.R_diag;
  p.qa_form = filter.qa_form;
  return p;
}

std::string override_source(std::size_t index) { return fmt::format("--set[{}]", index); }

std::int64_t Scenario::steps() const { return std::llround(duration / dt); }

Scenario parse_scenario(const std::string& toml_text, const std::string& source,
                        const std::vector<std::string>& sets) {
  toml::table root;
  try {
    root = toml::parse(toml_text, std::string_view(source));
  } catch (const toml::parse_error& e) {
    throw io::InputError(source, static_cast<long>(e.source().begin.line),
                         std::string(e.description()));
  }
  for (std::size_t i = 0; i < sets.size(); ++i)
    detail::apply_override(root, sets[i], static_cast<int>(i + 1));

  Scenario s;
  s.source = source;
  s.overrides = sets;
  TableReader top(root, "", source);
  top.number("dt", s.dt, 0.0, true, kMaxTime);
  top.number("duration", s.duration, 0.0, true);
  read_campaign(top, s);
  const auto validate = scenario_form(root).read(top, root, s);
  top.finish();
  s.truth.dt = s.dt;
  const auto duration_error = [&](const std::string& what) {
    const toml::node* n = root.get("duration");
    return io::InputError(n ? detail::source_name(n->source(), source) : source,
                          n ? static_cast<long>(n->source().begin.line) : 0, what);
  };
  if (!(s.duration / s.dt <= static_cast<double>(kMaxSteps)))
    throw duration_error(
        fmt::format("duration {} s at dt {} s is {:.3g} steps; at most 2^40 = {} are allowed",
                    s.duration, s.dt, s.duration / s.dt, kMaxSteps));
  if (s.steps() < 3)
    throw duration_error(
        fmt::format("duration {} s at dt {} s gives {} steps; at least 3 are needed", s.duration,
                    s.dt, s.steps()));
  resolve_campaign(root, s);
  // Checks that need every key (observability, identifiability, input files) come last: an
  // unknown or mistyped key is reported before any of that work.
  validate(s);
  return s;
}

ModelSpec parse_model_spec(const std::string& toml_text, const std::string& source,
                           const std::vector<std::string>& sets) {
  const Scenario s = parse_scenario(toml_text, source, sets);
  if (!s.model)
    throw io::InputError(source, 0,
                         "not a model file: it has no [model] table "
                         "(docs/model-files.md)");
  return *s.model;
}

void require_seed_form(const Scenario& s, const std::string& what) {
  if (s.model)
    throw io::InputError(s.source, 0,
                         fmt::format("{} needs a seed-form scenario, but this is a model file (it "
                                     "has a [model] table; docs/model-files.md)",
                                     what));
}

Scenario load_scenario(const std::string& name, const std::vector<std::string>& sets) {
  if (name == "seed") return parse_scenario(seed_scenario_toml(), "seed", sets);
  return parse_scenario(io::read_text_file(name), name, sets);
}

// The recorded [campaign] keys are the members' names (docs/cli.md, "Monte Carlo campaigns"):
// nlohmann's field list writes each as j["name"] = c.name.
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(CampaignConfig, runs, seed, record_every, checkpoints, raw_runs,
                                   raw_every, block, chunk_runs)

nlohmann::json campaign_to_json(const CampaignConfig& c) { return c; }

std::string to_string(seed::QaForm f) { return f == seed::QaForm::Note ? "note" : "paper"; }

nlohmann::json to_json(const Scenario& s) {
  nlohmann::json j;
  j["source"] = s.source;
  j["overrides"] = s.overrides;
  j["dt"] = s.dt;
  j["duration"] = s.duration;
  const nlohmann::json estimator = s.filter.estimators.size() > 1
                                       ? nlohmann::json(s.filter.estimators)
                                       : nlohmann::json(s.filter.estimator);
  if (s.model) {
    j["model"] = s.model->to_json();
    j["filter"] = {{"estimator", estimator}};
    j["filter"].update(detail::estimator_options_to_json(s.filter));
    return j;
  }
  j["truth"] = {
      {"S_v", s.truth.S_v},
      {"sigma_ss", s.truth.sigma_ss},
      {"tau", s.truth.tau},
      {"R_diag", s.truth.R_diag},
      {"vrw_shape", s.truth.vrw_shape == seed::NoiseShape::StudentT4 ? "student_t4" : "gaussian"},
      {"fix_delay", s.truth.fix_delay},
      {"profile", {{"radius", s.truth.profile.radius}, {"period", s.truth.profile.period}}}};
  j["filter"] = {{"S_v0", s.filter.S_v0},  {"sigma_ss", s.filter.sigma_ss},
                 {"tau", s.filter.tau},    {"R_diag", s.filter.R_diag},
                 {"estimator", estimator}, {"qa_form", to_string(s.filter.qa_form)}};
  j["filter"].update(detail::estimator_options_to_json(s.filter));
  return j;
}

}  // namespace cmkf::mc
