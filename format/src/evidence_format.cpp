#include "cmkf/format/evidence_format.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cmkf/format/input_error.hpp"
#include "cmkf/format/json_file.hpp"

namespace cmkf::io {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

nlohmann::json opt(const std::optional<double>& v) { return v ? num(*v) : nlohmann::json(); }

nlohmann::json nums(const std::vector<double>& v) {
  nlohmann::json a = nlohmann::json::array();
  for (double x : v) a.push_back(num(x));
  return a;
}

std::string window_text(const Requirement& r) {
  if (r.windows.empty()) return "";
  return fmt::format("[{:g}, {:g}] s", r.windows.front().first, r.windows.back().second);
}

// ---- reading: every key is required and typed; a message names its JSON path ---------------

class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const std::string& what) const { throw InputError(file_, 0, what); }

  const nlohmann::json& at(const nlohmann::json& j, const std::string& key,
                           const std::string& where) const {
    if (!j.is_object()) fail(fmt::format("'{}' must be an object", where.empty() ? "/" : where));
    if (!j.contains(key)) fail(fmt::format("missing key '{}{}'", where, key));
    return j.at(key);
  }
  const nlohmann::json& array(const nlohmann::json& j, const std::string& key,
                              const std::string& where) const {
    const auto& v = at(j, key, where);
    if (!v.is_array()) fail(fmt::format("'{}{}' must be an array", where, key));
    return v;
  }
  std::string text(const nlohmann::json& j, const std::string& key,
                   const std::string& where) const {
    const auto& v = at(j, key, where);
    if (!v.is_string()) fail(fmt::format("'{}{}' must be a string", where, key));
    return v.get<std::string>();
  }
  bool boolean(const nlohmann::json& j, const std::string& key, const std::string& where) const {
    const auto& v = at(j, key, where);
    if (!v.is_boolean()) fail(fmt::format("'{}{}' must be true or false", where, key));
    return v.get<bool>();
  }
  // A number, or null (undefined) read as NaN when `nullable`.
  double number(const nlohmann::json& v, const std::string& what, bool nullable) const {
    if (nullable && v.is_null()) return kNaN;
    if (!v.is_number())
      fail(fmt::format("'{}' must be a number{}", what, nullable ? " or null" : ""));
    const double x = v.get<double>();
    if (!std::isfinite(x)) fail(fmt::format("'{}' is not finite", what));
    return x;
  }
  double number(const nlohmann::json& j, const std::string& key, const std::string& where,
                bool nullable) const {
    return number(at(j, key, where), where + key, nullable);
  }
  std::optional<double> optional(const nlohmann::json& j, const std::string& key,
                                 const std::string& where) const {
    const double v = number(j, key, where, true);
    return std::isnan(v) ? std::nullopt : std::optional<double>(v);
  }
  std::vector<double> numbers(const nlohmann::json& j, const std::string& key,
                              const std::string& where, bool nullable) const {
    const auto& a = array(j, key, where);
    std::vector<double> out;
    for (std::size_t i = 0; i < a.size(); ++i)
      out.push_back(number(a[i], fmt::format("{}{}[{}]", where, key, i), nullable));
    return out;
  }
  std::vector<std::string> texts(const nlohmann::json& j, const std::string& key,
                                 const std::string& where) const {
    const auto& a = array(j, key, where);
    std::vector<std::string> out;
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (!a[i].is_string()) fail(fmt::format("'{}{}[{}]' must be a string", where, key, i));
      out.push_back(a[i].get<std::string>());
    }
    return out;
  }
  // A per-checkpoint array: as many entries as checkpoints.
  std::vector<double> series(const nlohmann::json& j, const std::string& key,
                             const std::string& where, std::size_t size, bool nullable) const {
    auto v = numbers(j, key, where, nullable);
    if (v.size() != size)
      fail(fmt::format("'{}{}' has {} entries, expected {}", where, key, v.size(), size));
    return v;
  }

 private:
  std::string file_;
};

// The string members of `out` read from their keys of j, in the order given (the first one
// missing or mistyped is the one a message names).
template <typename T>
void read_texts(const Reader& rd, const nlohmann::json& j, const std::string& w, T& out,
                std::initializer_list<std::pair<std::string T::*, const char*>> fields) {
  for (const auto& [member, key] : fields) out.*member = rd.text(j, key, w);
}

Requirement requirement_from_json(const Reader& rd, const nlohmann::json& j, const std::string& w) {
  Requirement r;
  read_texts(rd, j, w, r,
             {{&Requirement::id, "id"},
              {&Requirement::statement, "statement"},
              {&Requirement::method, "method"},
              {&Requirement::check, "check"},
              {&Requirement::level, "level"},
              {&Requirement::applies_to, "applies_to"}});
  const auto& ws = rd.array(j, "windows", w);
  for (std::size_t i = 0; i < ws.size(); ++i) {
    const std::string what = fmt::format("{}windows[{}]", w, i);
    if (!ws[i].is_array() || ws[i].size() != 2)
      rd.fail(fmt::format("'{}' must be [start, end]", what));
    r.windows.emplace_back(rd.number(ws[i][0], what, false), rd.number(ws[i][1], what, false));
  }
  return r;
}

CheckResult check_from_json(const Reader& rd, const nlohmann::json& j, const std::string& w) {
  CheckResult c;
  read_texts(rd, j, w, c, {{&CheckResult::id, "id"}, {&CheckResult::requirement, "requirement"}});
  c.applicable = rd.boolean(j, "applicable", w);
  c.not_verified = rd.boolean(j, "not_verified", w);
  if (c.applicable && c.not_verified)
    rd.fail(fmt::format("'{}' is applicable and not verified at once", w));
  c.passed = rd.boolean(j, "passed", w);
  // A check that was not evaluated has no statistic or p-values (null).
  c.statistic = rd.number(j, "statistic", w, !c.applicable);
  c.p_value = rd.number(j, "p_value", w, !c.applicable);
  c.p_adjusted = rd.number(j, "p_adjusted", w, !c.applicable);
  if (!c.applicable) {
    if (std::isnan(c.statistic)) c.statistic = 0.0;
    if (std::isnan(c.p_value)) c.p_value = 1.0;
    if (std::isnan(c.p_adjusted)) c.p_adjusted = 1.0;
  }
  for (double p : {c.p_value, c.p_adjusted})
    if (!(p >= 0.0 && p <= 1.0)) rd.fail(fmt::format("'{}' p-values must lie in [0, 1]", w));
  c.dof = rd.optional(j, "dof", w);
  c.lower = rd.optional(j, "lower", w);
  c.upper = rd.optional(j, "upper", w);
  read_texts(rd, j, w, c,
             {{&CheckResult::window, "window"},
              {&CheckResult::note, "note"},
              {&CheckResult::figure, "figure"}});
  return c;
}

ParameterConvergence convergence_from_json(const Reader& rd, const nlohmann::json& j,
                                           const std::string& w, std::size_t n) {
  ParameterConvergence c;
  c.parameter = rd.text(j, "parameter", w);
  // The summaries are null at a checkpoint where every run has diverged (no defined estimate).
  c.rms_error = rd.series(j, "rms_error", w, n, true);
  c.predicted_sd = rd.series(j, "predicted_sd", w, n, true);
  c.mean = rd.series(j, "mean", w, n, true);
  c.mc_sd = rd.series(j, "mc_sd", w, n, true);
  c.crb_sd = rd.series(j, "crb_sd", w, n, true);
  c.efficiency = rd.series(j, "efficiency", w, n, true);
  const auto& ex = rd.array(j, "exceedance", w);
  if (ex.size() != n)
    rd.fail(fmt::format("'{}exceedance' has {} entries, expected {}", w, ex.size(), n));
  for (std::size_t i = 0; i < ex.size(); ++i) {
    const std::string we = fmt::format("{}exceedance[{}].", w, i);
    c.exceedance.push_back({rd.number(ex[i], "t", we, false),
                            rd.number(ex[i], "epsilon", we, false), rd.number(ex[i], "p", we, true),
                            rd.number(ex[i], "lower", we, true),
                            rd.number(ex[i], "upper", we, true)});
  }
  return c;
}

}  // namespace

std::string Evidence::file_text() const { return to_json().dump(2) + "\n"; }

nlohmann::json Evidence::to_json() const {
  nlohmann::json j;
  j["format"] = kEvidenceFormat;
  j["verdict"] = verdict_name(*this);
  j["alpha_family"] = alpha_family;
  // Holm controls the family-wise error rate at alpha under any dependence between the tests.
  j["designed_false_alarm"] = alpha_family;
  j["message"] = message;
  j["runs"] = runs;
  j["estimator"] = estimator;
  j["model"] = model;
  j["model_kind"] = model_kind;
  j["failed_requirements"] = failed_requirements;
  j["unverified_requirements"] = unverified_requirements;
  j["requirements"] = nlohmann::json::array();
  for (const auto& r : requirements) {
    nlohmann::json w = nlohmann::json::array();
    for (auto [a, b] : r.windows) w.push_back({a, b});
    j["requirements"].push_back({{"id", r.id},
                                 {"statement", r.statement},
                                 {"method", r.method},
                                 {"check", r.check},
                                 {"windows", w},
                                 {"window", window_text(r)},
                                 {"level", r.level},
                                 {"applies_to", r.applies_to}});
  }
  j["tests"] = nlohmann::json::array();
  for (const auto& t : tests) {
    const nlohmann::json none;
    j["tests"].push_back({{"id", t.id},
                          {"requirement", t.requirement},
                          {"statistic", t.applicable ? num(t.statistic) : none},
                          {"dof", opt(t.dof)},
                          {"lower", opt(t.lower)},
                          {"upper", opt(t.upper)},
                          {"p_value", t.applicable ? num(t.p_value) : none},
                          {"p_adjusted", t.applicable ? num(t.p_adjusted) : none},
                          {"applicable", t.applicable},
                          {"not_verified", t.not_verified},
                          {"passed", t.passed},
                          {"window", t.window},
                          {"note", t.note},
                          {"figure", t.figure}});
  }
  nlohmann::json est = {{"parameters", parameters},
                        {"theta_true", nums(theta_true)},
                        {"theta_final_mean", nums(theta_final_mean)},
                        {"theta_final_std", nums(theta_final_std)},
                        {"theta_predicted_std", nums(theta_predicted_std)},
                        {"theta_crb_std", nums(theta_crb_std)}};
  if (model_kind == "seed") {
    // Format 1's names for the seed's two S_v parameters, kept for readers of the seed.
    est["S_v_true"] = est["theta_true"];
    est["S_v_final_mean"] = est["theta_final_mean"];
    est["S_v_final_std"] = est["theta_final_std"];
    est["S_v_predicted_std"] = est["theta_predicted_std"];
    est["S_v_crb_std"] = est["theta_crb_std"];
  }
  j["estimates"] = est;
  nlohmann::json conv;
  conv["checkpoints"] = checkpoints;
  conv["parameters"] = nlohmann::json::array();
  for (const auto& a : convergence) {
    nlohmann::json ex = nlohmann::json::array();
    for (const auto& e : a.exceedance)
      ex.push_back(
          {{"t", e.t}, {"epsilon", e.epsilon}, {"p", e.p}, {"lower", e.lower}, {"upper", e.upper}});
    conv["parameters"].push_back({{"parameter", a.parameter},
                                  {"rms_error", nums(a.rms_error)},
                                  {"predicted_sd", nums(a.predicted_sd)},
                                  {"mean", nums(a.mean)},
                                  {"mc_sd", nums(a.mc_sd)},
                                  {"crb_sd", nums(a.crb_sd)},
                                  {"efficiency", nums(a.efficiency)},
                                  {"exceedance", ex}});
  }
  j["convergence"] = conv;
  nlohmann::json cw = nlohmann::json::array();
  for (const auto& w : consistency.windows)
    cw.push_back({{"t_start", w.t_start},
                  {"t_end", w.t_end},
                  {"nees", num(w.nees)},
                  {"nees_p", num(w.nees_p)},
                  {"nis", num(w.nis)},
                  {"nis_p", num(w.nis_p)},
                  {"passed", w.passed}});
  j["consistency"] = {{"window_length", consistency.window_length},
                      {"alpha_each", consistency.alpha_each},
                      {"consistent_from", opt(consistency.consistent_from)},
                      {"note", consistency.note},
                      {"windows", cw}};
  if (model_kind == "recording")
    j["editing"] = {{"missing_fixes", editing.missing_fixes},
                    {"gate_probability", editing.gate_probability},
                    {"edited_fixes", editing.edited_t.size()},
                    {"edited_t", editing.edited_t}};
  j["judged"] = {{"files", file_records_json(judged)}};
  j["requirements_applied"] = {{"source", requirements_source},
                               {"sha256", requirements_sha256},
                               {"toml", requirements_toml}};
  return j;
}

std::string verdict_name(const Evidence& e) {
  return e.pass ? "pass" : e.incomplete ? "incomplete" : "fail";
}

std::string verdict_label(const Evidence& e) {
  return e.pass ? "PASS" : e.incomplete ? "INCOMPLETE" : "FAIL";
}

bool requirement_failed(const Evidence& e, const std::string& requirement) {
  return std::find(e.failed_requirements.begin(), e.failed_requirements.end(), requirement) !=
         e.failed_requirements.end();
}

Evidence evidence_from_json(const nlohmann::json& j, const std::string& file) {
  const Reader rd(file);
  if (!j.is_object()) rd.fail("evidence.json must be a JSON object");
  const auto& tag = rd.at(j, "format", "");
  if (!tag.is_string() || tag.get<std::string>() != kEvidenceFormat)
    rd.fail(fmt::format("not evidence of format {} (format {}); rerun `cmkf verify`",
                        kEvidenceFormat, tag.dump()));
  Evidence e;
  const std::string verdict = rd.text(j, "verdict", "");
  if (verdict != "pass" && verdict != "fail" && verdict != "incomplete")
    rd.fail(
        fmt::format("'verdict' must be \"pass\", \"fail\" or \"incomplete\", got \"{}\"", verdict));
  e.pass = verdict == "pass";
  e.incomplete = verdict == "incomplete";
  e.alpha_family = rd.number(j, "alpha_family", "", false);
  if (!(e.alpha_family > 0.0 && e.alpha_family < 0.5))
    rd.fail("'alpha_family' must be in (0, 0.5)");
  e.message = rd.text(j, "message", "");
  const auto& runs = rd.at(j, "runs", "");
  if (!runs.is_number_integer() || runs.get<std::int64_t>() < 0)
    rd.fail("'runs' must be a non-negative integer");
  e.runs = runs.get<std::int64_t>();
  e.estimator = rd.text(j, "estimator", "");
  e.model = rd.text(j, "model", "");
  e.model_kind = rd.text(j, "model_kind", "");
  if (e.model_kind != "seed" && e.model_kind != "model" && e.model_kind != "recording")
    rd.fail(fmt::format("'model_kind' must be \"seed\", \"model\" or \"recording\", got \"{}\"",
                        e.model_kind));
  e.failed_requirements = rd.texts(j, "failed_requirements", "");
  e.unverified_requirements = rd.texts(j, "unverified_requirements", "");
  if (e.incomplete != (e.failed_requirements.empty() && !e.unverified_requirements.empty()))
    rd.fail(
        "'verdict' is \"incomplete\" exactly when no requirement failed and some were not "
        "verified ('failed_requirements', 'unverified_requirements')");
  if (e.model_kind == "recording") {
    const auto& ed = rd.at(j, "editing", "");
    const auto& missing = rd.at(ed, "missing_fixes", "editing.");
    if (!missing.is_number_integer() || missing.get<std::int64_t>() < 0)
      rd.fail("'editing.missing_fixes' must be a non-negative integer");
    e.editing.missing_fixes = missing.get<std::int64_t>();
    e.editing.gate_probability = rd.number(ed, "gate_probability", "editing.", false);
    if (!(e.editing.gate_probability >= 0.0 && e.editing.gate_probability < 1.0))
      rd.fail("'editing.gate_probability' must be in [0, 1)");
    e.editing.edited_t = rd.numbers(ed, "edited_t", "editing.", false);
    const auto& count = rd.at(ed, "edited_fixes", "editing.");
    if (!count.is_number_integer() ||
        count.get<std::int64_t>() != static_cast<std::int64_t>(e.editing.edited_t.size()))
      rd.fail("'editing.edited_fixes' must be the number of 'editing.edited_t' entries");
  }

  const auto& reqs = rd.array(j, "requirements", "");
  for (std::size_t i = 0; i < reqs.size(); ++i)
    e.requirements.push_back(
        requirement_from_json(rd, reqs[i], fmt::format("requirements[{}].", i)));
  const auto& tests = rd.array(j, "tests", "");
  for (std::size_t i = 0; i < tests.size(); ++i) {
    CheckResult c = check_from_json(rd, tests[i], fmt::format("tests[{}].", i));
    if (std::none_of(e.requirements.begin(), e.requirements.end(),
                     [&](const Requirement& r) { return r.id == c.requirement; }))
      rd.fail(fmt::format("'tests[{}].requirement' names an unknown requirement '{}'", i,
                          c.requirement));
    e.tests.push_back(std::move(c));
  }
  for (const auto* list : {&e.failed_requirements, &e.unverified_requirements})
    for (const auto& f : *list)
      if (std::none_of(e.requirements.begin(), e.requirements.end(),
                       [&](const Requirement& r) { return r.id == f; }))
        rd.fail(fmt::format(
            "'{}' names an unknown requirement '{}'",
            list == &e.failed_requirements ? "failed_requirements" : "unverified_requirements", f));

  const auto& est = rd.at(j, "estimates", "");
  e.parameters = rd.texts(est, "parameters", "estimates.");
  const std::size_t p = e.parameters.size();
  auto per_parameter = [&](const char* key, bool nullable) {
    auto v = rd.numbers(est, key, "estimates.", nullable);
    if (v.size() != p)
      rd.fail(
          fmt::format("'estimates.{}' has {} entries, the model {} parameters", key, v.size(), p));
    return v;
  };
  e.theta_true = per_parameter("theta_true", false);
  e.theta_final_mean = per_parameter("theta_final_mean", true);
  e.theta_final_std = per_parameter("theta_final_std", true);
  e.theta_predicted_std = per_parameter("theta_predicted_std", true);
  e.theta_crb_std = per_parameter("theta_crb_std", true);

  const auto& conv = rd.at(j, "convergence", "");
  e.checkpoints = rd.numbers(conv, "checkpoints", "convergence.", false);
  const auto& cp = rd.array(conv, "parameters", "convergence.");
  // One entry per parameter, or none for a filter that estimates no parameter.
  if (cp.size() != p && !cp.empty())
    rd.fail(fmt::format("'convergence.parameters' has {} entries, the model {} parameters",
                        cp.size(), p));
  for (std::size_t i = 0; i < cp.size(); ++i) {
    ParameterConvergence c = convergence_from_json(
        rd, cp[i], fmt::format("convergence.parameters[{}].", i), e.checkpoints.size());
    if (c.parameter != e.parameters[i])
      rd.fail(fmt::format("'convergence.parameters[{}].parameter' is '{}', expected '{}'", i,
                          c.parameter, e.parameters[i]));
    e.convergence.push_back(std::move(c));
  }

  const auto& con = rd.at(j, "consistency", "");
  const std::string wc = "consistency.";
  e.consistency.window_length = rd.number(con, "window_length", wc, false);
  e.consistency.alpha_each = rd.number(con, "alpha_each", wc, false);
  e.consistency.consistent_from = rd.optional(con, "consistent_from", wc);
  e.consistency.note = rd.text(con, "note", wc);
  const auto& ws = rd.array(con, "windows", wc);
  for (std::size_t i = 0; i < ws.size(); ++i) {
    const std::string w = fmt::format("consistency.windows[{}].", i);
    ConsistencyOnset::Window x;
    x.t_start = rd.number(ws[i], "t_start", w, false);
    x.t_end = rd.number(ws[i], "t_end", w, false);
    x.nees = rd.number(ws[i], "nees", w, true);
    x.nees_p = rd.number(ws[i], "nees_p", w, true);
    x.nis = rd.number(ws[i], "nis", w, true);
    x.nis_p = rd.number(ws[i], "nis_p", w, true);
    x.passed = rd.boolean(ws[i], "passed", w);
    e.consistency.windows.push_back(x);
  }
  // What the verdict was computed from (checked against the folder by its readers).
  e.judged = file_records_from_json(rd.at(j, "judged", ""), file);
  const auto& applied = rd.at(j, "requirements_applied", "");
  e.requirements_source = rd.text(applied, "source", "requirements_applied.");
  e.requirements_sha256 = rd.text(applied, "sha256", "requirements_applied.");
  e.requirements_toml = rd.text(applied, "toml", "requirements_applied.");
  return e;
}

Evidence read_evidence(const std::string& path) {
  return evidence_from_json(read_json_file(path), path);
}

}  // namespace cmkf::io
