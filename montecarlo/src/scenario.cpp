#include "cmkf/montecarlo/scenario.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

#include "toml_reader.hpp"

namespace cmkf::mc {

namespace detail {

void apply_override(toml::table& root, const std::string& assignment, int index) {
  const std::string src = fmt::format("--set[{}]", index);
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError(src, 1, fmt::format("expected KEY=VALUE, got '{}'", assignment));
  const std::string key = assignment.substr(0, eq);
  const std::string value = assignment.substr(eq + 1);
  toml::table parsed;
  try {
    parsed = toml::parse("v = " + value, std::string_view(src));
  } catch (const toml::parse_error& e) {
    throw InputError(src, 1,
                     fmt::format("value of {} is not a TOML value: {}", key, e.description()));
  }
  // Walk the dotted path, creating tables as needed.
  toml::table* t = &root;
  std::size_t start = 0;
  for (;;) {
    const auto dot = key.find('.', start);
    const std::string part = key.substr(start, dot == std::string::npos ? dot : dot - start);
    if (part.empty()) throw InputError(src, 1, fmt::format("malformed key '{}'", key));
    if (dot == std::string::npos) {
      // Move (not copy) the parsed value: toml++ keeps source positions only on moves, and
      // errors in the value must point at this --set option.
      parsed.get("v")->visit(
          [&](auto&& parsed_value) { t->insert_or_assign(part, std::move(parsed_value)); });
      return;
    }
    toml::node* n = t->get(part);
    if (!n) {
      t->insert_or_assign(part, toml::table{});
      n = t->get(part);
    }
    if (!n->is_table())
      throw InputError(src, 1, fmt::format("'{}' in key '{}' is not a table", part, key));
    t = n->as_table();
    start = dot + 1;
  }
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
  const toml::table* t = top.table("truth");
  if (!t) return;
  TableReader r(*t, "truth.", top.source());
  r.numbers("S_v", s.truth.S_v, 0.0, false);
  r.numbers("sigma_ss", s.truth.sigma_ss, 0.0, true);
  r.numbers("tau", s.truth.tau, 0.0, true);
  r.numbers("R_diag", s.truth.R_diag, 0.0, true);
  if (const toml::table* p = r.table("profile")) {
    TableReader pr(*p, "truth.profile.", top.source());
    pr.number("radius", s.truth.profile.radius, 0.0, false);
    pr.number("period", s.truth.profile.period, 0.0, true);
    pr.finish();
  }
  r.finish();
}

void read_filter(TableReader& top, Scenario& s) {
  const toml::table* t = top.table("filter");
  if (!t) return;
  TableReader r(*t, "filter.", top.source());
  r.numbers("S_v0", s.filter.S_v0, 0.0, true);
  r.numbers("sigma_ss", s.filter.sigma_ss, 0.0, true);
  r.numbers("tau", s.filter.tau, 0.0, true);
  r.numbers("R_diag", s.filter.R_diag, 0.0, true);
  if (r.string("estimator", s.filter.estimator)) {
    const auto& known = known_estimators();
    if (std::find(known.begin(), known.end(), s.filter.estimator) == known.end())
      detail::fail_at(*t->get("estimator"), top.source(),
                      fmt::format("filter.estimator must be one of {}, got \"{}\"",
                                  fmt::join(known, ", "), s.filter.estimator));
  }
  std::string qa;
  if (r.string("qa_form", qa))
    s.filter.qa_form = parse_qa_form(*t->get("qa_form"), qa, top.source());
  r.finish();
}

}  // namespace

const std::vector<std::string>& known_estimators() {
  static const std::vector<std::string> names{"seed", "fixed"};
  return names;
}

const std::string& seed_scenario_toml() {
  static const std::string text =
      R"(# The seed scenario: Moghe, Zanetti & Akella, "Covariance matching filter for IMU error
# estimation" (simulation section), with the note's corrections (Q_a uses T^3/4).
dt = 0.1            # s, IMU and fix period
duration = 3600.0   # s

[truth]
S_v = [1e-6, 1e-6]              # VRW PSD per axis, m^2/s^3
sigma_ss = [1e-3, 1e-3]         # steady-state bias std, m/s^2 (Q_b = 5.55e-11 at dt = 0.1)
tau = [3600.0, 3600.0]          # bias time constant, s
R_diag = [1e-8, 1e-6, 1e-8, 1e-6]  # fix noise: r_x (m^2), v_x (m^2/s^2), r_y, v_y

[truth.profile]
radius = 0.5        # m, table radius
period = 20.0       # s per revolution

[filter]
S_v0 = [2e-6, 2e-6]             # initial S_v guess, m^2/s^3
sigma_ss = [1e-3, 1e-3]
tau = [3600.0, 3600.0]
R_diag = [1e-8, 1e-6, 1e-8, 1e-6]
estimator = "seed"              # "seed" (covariance matching) or "fixed" (hold S_v0)
qa_form = "note"                # "note" (T^3/4) or "paper" (T^3/3)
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

std::int64_t Scenario::steps() const { return std::llround(duration / dt); }

Scenario parse_scenario(const std::string& toml_text, const std::string& source,
                        const std::vector<std::string>& sets) {
  toml::table root;
  try {
    root = toml::parse(toml_text, std::string_view(source));
  } catch (const toml::parse_error& e) {
    throw InputError(source, static_cast<long>(e.source().begin.line),
                     std::string(e.description()));
  }
  for (std::size_t i = 0; i < sets.size(); ++i)
    detail::apply_override(root, sets[i], static_cast<int>(i + 1));

  Scenario s;
  s.source = source;
  s.overrides = sets;
  TableReader top(root, "", source);
  top.number("dt", s.dt, 0.0, true);
  top.number("duration", s.duration, 0.0, true);
  read_truth(top, s);
  read_filter(top, s);
  top.finish();
  s.truth.dt = s.dt;
  if (s.steps() < 3) {
    const toml::node* n = root.get("duration");
    throw InputError(n ? detail::source_name(n->source(), source) : source,
                     n ? static_cast<long>(n->source().begin.line) : 0,
                     fmt::format("duration {} s at dt {} s gives {} steps; at least 3 are needed",
                                 s.duration, s.dt, s.steps()));
  }
  return s;
}

Scenario load_scenario(const std::string& name, const std::vector<std::string>& sets) {
  if (name == "seed") return parse_scenario(seed_scenario_toml(), "seed", sets);
  std::ifstream in(name, std::ios::binary);
  if (!in) throw InputError(name, 0, "cannot open scenario file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_scenario(ss.str(), name, sets);
}

std::string to_string(seed::QaForm f) { return f == seed::QaForm::Note ? "note" : "paper"; }

nlohmann::json to_json(const Scenario& s) {
  nlohmann::json j;
  j["source"] = s.source;
  j["overrides"] = s.overrides;
  j["dt"] = s.dt;
  j["duration"] = s.duration;
  j["truth"] = {
      {"S_v", s.truth.S_v},
      {"sigma_ss", s.truth.sigma_ss},
      {"tau", s.truth.tau},
      {"R_diag", s.truth.R_diag},
      {"profile", {{"radius", s.truth.profile.radius}, {"period", s.truth.profile.period}}}};
  j["filter"] = {{"S_v0", s.filter.S_v0},
                 {"sigma_ss", s.filter.sigma_ss},
                 {"tau", s.filter.tau},
                 {"R_diag", s.filter.R_diag},
                 {"estimator", s.filter.estimator},
                 {"qa_form", to_string(s.filter.qa_form)}};
  return j;
}

}  // namespace cmkf::mc
