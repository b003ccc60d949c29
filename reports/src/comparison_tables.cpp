// The paired comparison as numbers: comparison.json and comparison.csv, and the formatting of
// its values for the documents (fmt: locale-independent).
#include <fmt/format.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "cmkf/format/csv.hpp"
#include "comparison_model.hpp"

namespace cmkf::reports::detail {

namespace {

using J = nlohmann::ordered_json;

J jnum(double v) { return std::isfinite(v) ? J(v) : J(); }

std::string csv_cell(double v) { return std::isfinite(v) ? io::format_double(v) : std::string(); }

std::string csv_text(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (const char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

}  // namespace

std::string na_or(double v, const char* spec) {
  return std::isfinite(v) ? fmt::format(fmt::runtime(spec), v) : std::string("n/a");
}
std::string percent(double v) { return na_or(100.0 * v, "{:.3g} %"); }
std::string bias_text(const Point& p) {
  if (!std::isfinite(p.rel_bias)) return "n/a";
  // No "-0.00 %": a bias that rounds to zero is shown unsigned-zero.
  const double b = std::abs(p.rel_bias) < 5e-5 ? 0.0 : p.rel_bias;
  // Fixed point while it reads (a diverged estimator's bias can be 1e36 %).
  if (std::abs(b) < 1e3 && std::abs(p.rel_bias_se) < 1e3)
    return fmt::format("{:+.2f} % ± {:.2f} %", 100.0 * b, 100.0 * p.rel_bias_se);
  return fmt::format("{:+.3g} % ± {:.3g} %", 100.0 * b, 100.0 * p.rel_bias_se);
}
std::string ratio(double v) { return na_or(v, "{:.3g}"); }
std::string seconds(double t) { return std::isfinite(t) ? shortest(t) + " s" : "n/a"; }

std::string per_parameter(const Entry& e, std::size_t i, std::string (*f)(const Point&)) {
  std::string s;
  for (const auto& p : e.parameters) {
    if (!s.empty()) s += "; ";
    s += f(p.points[i]);
  }
  return s;
}

std::string consistency_text(const io::ConsistencyOnset& c) {
  if (c.consistent_from)
    return fmt::format("{} (windows of {})", seconds(*c.consistent_from), seconds(c.window_length));
  if (c.windows.empty()) return "not tested: " + c.note;
  return "not within the campaign";
}

std::string health_text(const RunHealth& h) {
  return fmt::format("{} / {} refused ({} steps per run); {} divergent", h.with_refusals, h.runs,
                     na_or(h.refused_steps_mean, "{:.4g}"), h.divergent);
}

nlohmann::ordered_json comparison_json(const Common& c, const std::vector<Entry>& entries,
                                       const ComparisonOptions& o) {
  J j;
  j["format"] = kComparisonFormat;
  j["seed"] = J::parse(c.seed.dump());
  j["runs"] = J::parse(c.runs.dump());
  j["model"] = c.model;
  j["dt"] = jnum(c.dt);
  j["duration"] = jnum(c.duration);
  j["measure_every"] = c.measure_every;
  j["parameters"] = c.parameters;
  J truth = J::array();
  for (const double v : c.truth) truth.push_back(jnum(v));
  j["theta_true"] = truth;
  j["checkpoints"] = c.checkpoints;
  j["confidence"] = o.confidence;
  j["targets"] = {{"sd_ratio", o.sd_ratio_target},
                  {"abs_rel_bias", o.bias_target},
                  {"consistent_by", o.consistent_by}};
  j["estimators"] = J::array();
  for (const auto& e : entries) {
    const auto& ev = e.in.evidence;
    J je;
    je["name"] = e.label;
    je["estimator"] = e.estimator;
    je["dir"] = e.dir;
    je["verdict"] = e.in.verdict();
    je["failed_requirements"] = ev.failed_requirements;
    je["consistent_from"] =
        ev.consistency.consistent_from ? J(*ev.consistency.consistent_from) : J();
    je["consistency_window"] = jnum(ev.consistency.window_length);
    je["consistency_note"] = ev.consistency.note;
    je["runs_with_refused_estimates"] = e.health.with_refusals;
    je["refused_steps_per_run"] = jnum(e.health.refused_steps_mean);
    je["divergent_runs"] = e.health.divergent;
    je["parameters"] = J::array();
    for (const auto& pr : e.parameters) {
      J jp;
      jp["parameter"] = pr.parameter;
      jp["truth"] = jnum(pr.points.empty() ? kNaN : pr.points.front().truth);
      // The point estimate only: an OLS interval over checkpoints that share the runs is too
      // narrow; the valid test is each campaign's convergence-rate check (run bootstrap,
      // evidence.json).
      jp["spread_slope"] = pr.slope ? J{{"slope", jnum(pr.slope->slope)}} : J();
      jp["checkpoints"] = J::array();
      for (const auto& p : pr.points)
        jp["checkpoints"].push_back(
            {{"t", p.t},
             {"runs", jnum(p.runs)},
             {"mean", jnum(p.mean)},
             {"sd", jnum(p.sd)},
             {"rel_bias", jnum(p.rel_bias)},
             {"rel_bias_se", jnum(p.rel_bias_se)},
             {"mc_rel_sd", jnum(p.rel_sd)},
             {"mc_rel_sd_interval", J::array({jnum(p.rel_sd_lower), jnum(p.rel_sd_upper)})},
             {"crb_sd", jnum(p.crb_sd)},
             {"crb_rel_sd", jnum(p.rel_crb)},
             {"sd_over_crb", jnum(p.sd_over_crb)},
             {"efficiency", jnum(p.efficiency)},
             {"efficiency_interval",
              J::array({jnum(p.efficiency_lower), jnum(p.efficiency_upper)})},
             {"predicted_sd", jnum(p.predicted_sd)},
             {"predicted_rel_sd", jnum(p.rel_predicted)}});
      je["parameters"].push_back(std::move(jp));
    }
    j["estimators"].push_back(std::move(je));
  }
  j["inputs"] = J::array();
  for (const auto& e : entries)
    for (const auto& f : e.in.files)
      j["inputs"].push_back(
          {{"file", e.dir + "/" + f.relative}, {"sha256", f.sha256}, {"bytes", f.bytes}});
  return j;
}

std::string comparison_csv(const std::vector<Entry>& entries) {
  std::string s =
      "estimator,parameter,t,runs,truth,mean,sd,rel_bias,rel_bias_se,mc_rel_sd,mc_rel_sd_lower,"
      "mc_rel_sd_upper,crb_sd,crb_rel_sd,sd_over_crb,efficiency,efficiency_lower,"
      "efficiency_upper,predicted_sd,predicted_rel_sd\n";
  for (const auto& e : entries)
    for (const auto& pr : e.parameters)
      for (const auto& p : pr.points) {
        s += csv_text(e.label);
        s += ',';
        s += csv_text(pr.parameter);
        for (const double v :
             {p.t, p.runs, p.truth, p.mean, p.sd, p.rel_bias, p.rel_bias_se, p.rel_sd,
              p.rel_sd_lower, p.rel_sd_upper, p.crb_sd, p.rel_crb, p.sd_over_crb, p.efficiency,
              p.efficiency_lower, p.efficiency_upper, p.predicted_sd, p.rel_predicted}) {
          s += ',';
          s += csv_cell(v);
        }
        s += '\n';
      }
  return s;
}

}  // namespace cmkf::reports::detail
