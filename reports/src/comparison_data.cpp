// The paired comparison's data: each campaign read through the one format (campaign.json's
// model, evidence.json through io::evidence_from_json), its pairing with the first campaign
// checked, and per noise parameter and checkpoint the Monte Carlo mean and spread of the raw
// estimate (runs.csv) against the Cramér-Rao bound and the estimator's own prediction.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <tuple>

#include "cmkf/error.hpp"
#include "cmkf/format/csv.hpp"
#include "cmkf/format/input_error.hpp"
#include "comparison_model.hpp"
#include "json_doc.hpp"

namespace cmkf::reports::detail {

namespace fs = std::filesystem;
using io::InputError;

namespace {

constexpr const char* kNotPaired =
    "the compared campaigns must be paired (same seed, runs, model, truth, rates and "
    "checkpoints in campaign.json)";

// campaign.json values that paired campaigns share: the top-level seed and run count, and the
// model description's sizes, names, rates and truth (the filter side and the estimator are
// what the comparison varies).
constexpr std::array<const char*, 2> kPairedTop = {"seed", "runs"};
constexpr std::array<const char*, 9> kPairedModel = {
    "states", "measurements",  "parameters",  "dt",   "duration",
    "steps",  "measure_every", "checkpoints", "truth"};

// Throws at the first value (depth first, keys in sorted order) where `b` differs from `a`.
void require_same(const JsonView& a, const JsonView& b, const std::string& a_file) {
  if (a.json() == b.json()) return;
  if (a.is_object() && b.is_object()) {
    std::set<std::string> keys;
    for (auto it = a.json().begin(); it != a.json().end(); ++it) keys.insert(it.key());
    for (auto it = b.json().begin(); it != b.json().end(); ++it) keys.insert(it.key());
    for (const auto& k : keys) {
      if (!a.has(k)) b.at(k).fail(fmt::format("not in {}: {}", a_file, kNotPaired));
      if (!b.has(k)) b.fail(fmt::format("no key '{}', which {} has: {}", k, a_file, kNotPaired));
      require_same(a.at(k), b.at(k), a_file);
    }
    return;
  }
  if (a.is_array() && b.is_array() && a.size() == b.size()) {
    for (std::size_t i = 0; i < a.size(); ++i) require_same(a.at(i), b.at(i), a_file);
    return;
  }
  b.fail(fmt::format("{} here but {} in {}: {}", b.text(), a.text(), a_file, kNotPaired));
}

std::string relative_to(const fs::path& dir, const fs::path& base) {
  const fs::path rel = fs::absolute(dir).lexically_normal().lexically_relative(
      fs::absolute(base).lexically_normal());
  std::string s = (rel.empty() ? dir : rel).generic_string();
  while (s.size() > 1 && s.back() == '/') s.pop_back();
  return s;
}

// Mean and (n - 1) standard deviation, two passes in run order (as cmkf verify computes them).
// An estimate that is the same in every run (the fixed estimator) has exactly zero spread, not
// the rounding noise of the two passes.
std::pair<double, double> mean_sd(const std::vector<double>& v) {
  if (std::all_of(v.begin(), v.end(), [&](double e) { return e == v.front(); }))
    return {v.front(), 0.0};
  double mean = 0.0;
  for (const double e : v) mean += e;
  mean /= static_cast<double>(v.size());
  double var = 0.0;
  for (const double e : v) var += (e - mean) * (e - mean);
  var /= static_cast<double>(v.size() - 1);
  return {mean, std::sqrt(var)};
}

const std::vector<double>& sized(const std::vector<double>& v, std::size_t k,
                                 const std::string& what, const std::string& file) {
  if (v.size() != k)
    throw InputError(file, 0,
                     fmt::format("{} has {} values for {} checkpoints", what, v.size(), k));
  return v;
}

ParameterResult compare_parameter(const Entry& e, std::size_t index, double confidence,
                                  std::vector<std::string>& warnings) {
  const Inputs& in = e.in;
  ParameterResult r;
  r.parameter = in.layout().parameters[index];
  const auto* conv = find_convergence(in.evidence, r.parameter);
  if (!conv)
    throw InputError(in.evidence_file, 0,
                     fmt::format("convergence has no entry for parameter '{}'", r.parameter));
  const auto& checkpoints = in.campaign.info.checkpoints;
  const std::size_t k = checkpoints.size();
  const std::string what = fmt::format("convergence of '{}': ", r.parameter);
  const auto& crb = sized(conv->crb_sd, k, what + "crb_sd", in.evidence_file);
  const auto& predicted = sized(conv->predicted_sd, k, what + "predicted_sd", in.evidence_file);
  const auto& recorded_mean = conv->mean;
  const auto& recorded_sd = conv->mc_sd;
  const auto th = in.campaign.info.truth.theta;
  const double truth = th[static_cast<Eigen::Index>(index)];
  // Relative values need a non-zero truth.
  const double scale = truth != 0.0 ? truth : kNaN;
  for (std::size_t i = 0; i < k; ++i) {
    Point p;
    p.t = checkpoints[i];
    p.truth = truth;
    // Over the runs whose estimate is defined, as cmkf verify summarises them; the runs lost
    // to divergence are counted in RunHealth (docs/math.md, "Divergent runs").
    auto v = in.runs.col(io::col::theta_raw_at(r.parameter, p.t));
    std::erase_if(v, [](double x) { return !std::isfinite(x); });
    p.runs = static_cast<double>(v.size());
    if (v.size() >= 2) std::tie(p.mean, p.sd) = mean_sd(v);
    p.crb_sd = crb[i];
    p.predicted_sd = predicted[i];
    p.rel_bias = p.mean / scale - 1.0;
    p.rel_bias_se = p.sd / std::sqrt(p.runs) / std::abs(scale);
    p.rel_sd = p.sd / std::abs(scale);
    p.rel_crb = p.crb_sd / std::abs(scale);
    p.rel_predicted = p.predicted_sd / std::abs(scale);
    // Neither ratio means anything for an estimate that does not move (the fixed estimator).
    if (p.sd > 0.0) p.sd_over_crb = p.sd / p.crb_sd;
    if (p.sd > 0.0 && std::isfinite(p.crb_sd)) p.efficiency = p.crb_sd * p.crb_sd / (p.sd * p.sd);
    if (v.size() >= 2 && std::isfinite(p.sd)) {
      // (N - 1) s^2 / sigma^2 ~ chi2(N - 1): the region of s^2 / sigma^2 bounds sigma and the
      // efficiency crb^2 / sigma^2.
      const auto region =
          verification::chi2_average_region(static_cast<int>(v.size()) - 1, 1, 1.0 - confidence);
      p.rel_sd_lower = p.rel_sd / std::sqrt(region.upper);
      p.rel_sd_upper = p.rel_sd / std::sqrt(region.lower);
      p.efficiency_lower = p.efficiency * region.lower;
      p.efficiency_upper = p.efficiency * region.upper;
    }
    // Spreads are compared on the scale of the mean: cmkf verify's two passes leave rounding
    // noise where every run has the same estimate.
    const bool sd_differs =
        recorded_sd.size() == k &&
        !(std::abs(recorded_sd[i] - p.sd) <=
          1e-9 * std::max(std::abs(recorded_sd[i]), std::abs(p.sd)) + 1e-12 * std::abs(p.mean));
    if ((recorded_mean.size() == k && !same_value(recorded_mean[i], p.mean)) || sd_differs)
      warnings.push_back(fmt::format(
          "{}: convergence of {} at t = {} s records mean {} and sd {}, but runs.csv gives {} "
          "and {} (evidence.json older than runs.csv? rerun cmkf verify)",
          in.evidence_file, r.parameter, shortest(p.t),
          shortest(recorded_mean.size() == k ? recorded_mean[i] : kNaN),
          shortest(recorded_sd.size() == k ? recorded_sd[i] : kNaN), shortest(p.mean),
          shortest(p.sd)));
    r.points.push_back(p);
  }
  std::vector<double> t, sd;
  for (const auto& p : r.points)
    if (p.sd > 0.0 && std::isfinite(p.sd)) {
      t.push_back(p.t);
      sd.push_back(p.sd);
    }
  if (t.size() >= 3 && t.size() == r.points.size()) {
    try {
      r.slope = verification::loglog_slope(t, sd, confidence);
    } catch (const cmkf::Error&) {
      r.slope.reset();  // e.g. all checkpoints equal: no slope to show
    }
  }
  return r;
}

RunHealth run_health(const Entry& e) {
  const Inputs& in = e.in;
  const auto& info = in.campaign.info;
  RunHealth h;
  const auto refused = in.runs.col("inadmissible_steps");
  h.runs = static_cast<std::int64_t>(refused.size());
  double sum = 0.0;
  for (const double r : refused) {
    sum += r;
    if (r > 0.0) ++h.with_refusals;
  }
  if (h.runs > 0) h.refused_steps_mean = sum / static_cast<double>(h.runs);
  // A run whose NEES or NIS is undefined has diverged whatever its estimate (docs/math.md,
  // "Divergent runs"); a run without a measurement has no NIS.
  const auto nees = in.runs.col("nees_avg"), nis = in.runs.col("nis_avg");
  const bool measured = info.steps >= info.measure_every;
  std::vector<bool> divergent(refused.size(), false);
  for (std::size_t r = 0; r < nees.size() && r < nis.size() && r < divergent.size(); ++r)
    if (!std::isfinite(nees[r]) || (measured && !std::isfinite(nis[r]))) divergent[r] = true;
  for (std::size_t i = 0; i < info.layout.parameters.size() && !info.checkpoints.empty(); ++i) {
    const double truth = info.truth.theta(static_cast<Eigen::Index>(i));
    const auto raw =
        in.runs.col(io::col::theta_raw_at(info.layout.parameters[i], info.checkpoints.back()));
    for (std::size_t r = 0; r < raw.size() && r < divergent.size(); ++r) {
      const double v = raw[r];
      const bool off =
          !std::isfinite(v) || !(v > 0.0) ||
          (truth > 0.0 && (v > kDivergenceFactor * truth || v < truth / kDivergenceFactor));
      if (off) divergent[r] = true;
    }
  }
  h.divergent = std::count(divergent.begin(), divergent.end(), true);
  return h;
}

}  // namespace

bool same_value(double a, double b) {
  if (std::isnan(a) || std::isnan(b)) return std::isnan(a) && std::isnan(b);
  return std::abs(a - b) <= 1e-9 * std::max(std::abs(a), std::abs(b));
}

Entry load_entry(const fs::path& dir, const fs::path& out, double confidence,
                 std::vector<std::string>& warnings, EvidenceCheck check) {
  Entry e;
  e.in = load_inputs(dir, 0, check);
  e.dir = relative_to(dir, out);
  const Inputs& in = e.in;
  const auto& info = in.campaign.info;
  e.estimator = info.estimator;
  if (!in.evidence.estimator.empty() && in.evidence.estimator != info.estimator)
    throw InputError(in.evidence_file, 0,
                     fmt::format("estimator '{}', but campaign.json ran '{}' (stale "
                                 "evidence.json? rerun cmkf verify)",
                                 in.evidence.estimator, info.estimator));
  if (static_cast<std::int64_t>(in.runs.rows()) != info.runs)
    throw InputError(
        in.runs.path(), 0,
        fmt::format("{} runs, but campaign.json records {}", in.runs.rows(), info.runs));
  if (in.evidence.checkpoints != info.checkpoints)
    throw InputError(
        in.evidence_file, 0,
        fmt::format("convergence.checkpoints [{}] differ from campaign.json's [{}] "
                    "(stale evidence.json? rerun cmkf verify)",
                    fmt::join(in.evidence.checkpoints, ", "), fmt::join(info.checkpoints, ", ")));
  if (info.layout.parameters.empty())
    throw InputError(info.file, 0,
                     "the model has no noise parameters: there is no estimator to compare");
  for (std::size_t i = 0; i < info.layout.parameters.size(); ++i)
    e.parameters.push_back(compare_parameter(e, i, confidence, warnings));
  e.health = run_health(e);
  return e;
}

void require_paired(const Entry& a, const Entry& b) {
  const JsonView ra = JsonView::root(a.in.campaign.doc), rb = JsonView::root(b.in.campaign.doc);
  const std::string& a_file = a.in.campaign.doc->file;
  for (const char* k : kPairedTop) require_same(ra.at(k), rb.at(k), a_file);
  // The model description is campaign.json's "model" object (io::CampaignInfo::model_json).
  const JsonView ma = ra.at("model"), mb = rb.at("model");
  for (const char* k : kPairedModel) require_same(ma.at(k), mb.at(k), a_file);
}

Common common_of(const Entry& first) {
  const Inputs& in = first.in;
  const auto& info = in.campaign.info;
  const JsonView root = JsonView::root(in.campaign.doc);
  Common c;
  c.seed = root.at("seed").json();
  c.runs = root.at("runs").json();
  c.seed_text = root.at("seed").text();
  c.runs_text = root.at("runs").text();
  c.model = info.name;
  c.dt = info.dt;
  c.duration = info.duration;
  c.measure_every = info.measure_every;
  c.parameters = info.layout.parameters;
  c.truth.assign(info.truth.theta.data(), info.truth.theta.data() + info.truth.theta.size());
  c.checkpoints = info.checkpoints;
  c.n = info.layout.n();
  c.m = info.layout.m();
  return c;
}

std::optional<std::string> crb_mismatch(const Entry& first, const Entry& e, const Common& c) {
  // The bound depends on the truth only, so paired campaigns must agree on it.
  for (std::size_t a = 0; a < e.parameters.size(); ++a)
    for (std::size_t k = 0; k < c.checkpoints.size(); ++k) {
      const double mine = e.parameters[a].points[k].crb_sd;
      const double theirs = first.parameters[a].points[k].crb_sd;
      if (!same_value(mine, theirs))
        return fmt::format(
            "{}: the CRB of {} at t = {} s is {}, but {} in {} (the figures draw the first "
            "campaign's bound)",
            e.in.evidence_file, e.parameters[a].parameter, shortest(c.checkpoints[k]),
            shortest(mine), shortest(theirs), first.in.evidence_file);
    }
  return std::nullopt;
}

}  // namespace cmkf::reports::detail
