#include "synthetic_campaign.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>

#include "cmkf/constants.hpp"
#include "cmkf/format/csv.hpp"
#include "cmkf/format/file_records.hpp"
#include "cmkf/format/sha256.hpp"

namespace cmkf::reports::testing {

namespace fs = std::filesystem;
using nlohmann::json;

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void write_file(const fs::path& p, const std::string& text) {
  if (p.has_parent_path()) fs::create_directories(p.parent_path());
  std::ofstream out(p, std::ios::binary);
  out << text;
}

SyntheticCampaign seed_campaign() {
  SyntheticCampaign s;
  s.kind = "seed";
  s.name = "seed";
  s.layout.states = {"r_x", "v_x", "b_x", "r_y", "v_y", "b_y"};
  s.layout.measurements = {"r_x", "v_x", "r_y", "v_y"};
  s.layout.parameters = {"S_v_x", "S_v_y"};
  s.layout.raw_extra = {"acc_err_x", "acc_err_y"};
  s.theta_true = {1e-6, 1e-6};
  s.theta0 = {2e-6, 2e-6};
  s.filter_R_differs = true;
  s.config = {{"source", "seed"},
              {"overrides", json::array({"filter.R_diag=[2e-8,1e-6,1e-8,1e-6]"})},
              {"dt", s.dt},
              {"duration", s.duration},
              {"truth",
               {{"S_v", {1e-6, 1e-6}},
                {"sigma_ss", {1e-3, 1e-3}},
                {"tau", {3600.0, 3600.0}},
                {"R_diag", {1e-8, 1e-6, 1e-8, 1e-6}},
                {"profile", {{"radius", 1.0}, {"period", 60.0}}},
                {"vrw_shape", "gaussian"},
                {"fix_delay", 0}}},
              {"filter",
               {{"S_v0", {2e-6, 2e-6}},
                {"sigma_ss", {1e-3, 1e-3}},
                {"tau", {3600.0, 3600.0}},
                {"R_diag", {2e-8, 1e-6, 1e-8, 1e-6}},
                {"estimator", "cm"},
                {"qa_form", "note"}}},
              {"campaign",
               {{"runs", s.runs},
                {"seed", 7},
                {"record_every", 50},
                {"checkpoints", {150.0, 300.0, 600.0}},
                {"raw_runs", s.raw_runs},
                {"block", 200.0}}}};
  return s;
}

SyntheticCampaign model_campaign() {
  SyntheticCampaign s;
  s.kind = "model";
  s.name = "tracker";
  s.layout.states = {"pos", "vel", "drift"};
  s.layout.measurements = {"pos_fix"};
  s.layout.parameters = {"q_acc", "q_drift"};
  s.layout.raw_extra = {};
  s.layout.lags = 3;
  s.theta_true = {0.04, 2e-4};
  s.theta0 = {0.1, 1e-3};
  s.filter_R_differs = true;
  s.estimator = "ml";
  s.measure_every = 2;
  s.config = {{"source", "models/tracker.toml"}, {"campaign", {{"raw_runs", 3}, {"block", 200.0}}}};
  return s;
}

io::CampaignInfo campaign_info(const SyntheticCampaign& s) {
  io::CampaignInfo c;
  c.kind = s.kind;
  c.name = s.name;
  c.layout = s.layout;
  c.dt = s.dt;
  c.duration = s.duration;
  c.steps = std::llround(s.duration / s.dt);
  c.measure_every = s.measure_every;
  c.runs = s.runs;
  c.seed = s.seed;
  c.estimator = s.estimator;
  c.adaptive = s.adaptive;
  c.checkpoints = s.checkpoints;
  c.config = std::make_shared<const nlohmann::json>(s.config);
  const Eigen::Index n = s.layout.n(), m = s.layout.m(), p = s.layout.p();
  io::ModelMatrices t;
  t.F = Eigen::MatrixXd::Identity(n, n);
  for (Eigen::Index i = 0; i + 1 < n; ++i) t.F(i, i + 1) = s.dt;
  t.B = Eigen::MatrixXd(n, 0);
  t.H = Eigen::MatrixXd::Zero(m, n);
  for (Eigen::Index j = 0; j < m; ++j) t.H(j, j % n) = 1.0;
  t.Q0 = 1e-9 * Eigen::MatrixXd::Identity(n, n);
  for (Eigen::Index i = 0; i < p; ++i) {
    Eigen::MatrixXd phi = Eigen::MatrixXd::Zero(n, n);
    phi(i % n, i % n) = s.dt;
    t.Phi.push_back(phi);
  }
  t.R = 1e-2 * Eigen::MatrixXd::Identity(m, m);
  t.theta = Eigen::Map<const Eigen::VectorXd>(s.theta_true.data(), p);
  io::ModelMatrices f = t;
  f.theta = Eigen::Map<const Eigen::VectorXd>(s.theta0.data(), p);
  if (s.filter_R_differs) f.R(0, 0) *= 2.0;
  c.truth = t;
  c.filter = f;
  return c;
}

namespace {

// One CSV line from the format's header: each column's value from `values` (0 when absent,
// an empty cell for NaN).
std::string csv_line(const std::string& header, const std::map<std::string, double>& values) {
  std::string line;
  std::stringstream ss(header);
  std::string name;
  bool first = true;
  while (std::getline(ss, name, ',')) {
    if (!first) line += ',';
    first = false;
    const auto it = values.find(name);
    const double v = it == values.end() ? 0.0 : it->second;
    if (!std::isnan(v)) line += io::format_double(v);
  }
  return line + "\n";
}

double state_sd(std::size_t k) { return k % 3 == 0 ? 1e-4 : (k % 3 == 1 ? 1e-3 : 1e-5); }

}  // namespace

void write_campaign(const fs::path& dir, const SyntheticCampaign& s) {
  std::mt19937_64 rng(s.data_seed);
  std::normal_distribution<double> g(0.0, 1.0);
  const io::CampaignInfo info = campaign_info(s);
  const io::CampaignLayout& l = s.layout;
  const double n = l.n(), m = l.m(), runs = s.runs;

  json campaign = {{"format", io::kCampaignFormat},
                   {"runs", s.runs},
                   {"seed", s.seed},
                   {"config", s.config},
                   {"model", info.model_json()},
                   {"provenance",
                    {{"git_commit", "0123456789abcdef0123456789abcdef01234567"},
                     {"git_dirty", false},
                     {"compiler", "GNU 12.2.0"},
                     {"flags", "-O2"},
                     {"build_type", "Release"},
                     {"dependencies", {{"eigen", "3.4.0"}, {"fmt", "9.1.0"}}},
                     {"future_key", "kept"}}},
                   {"shard", nullptr}};
  const std::string campaign_text = campaign.dump(2) + "\n";
  write_file(dir / io::files::kCampaignJson, campaign_text);
  const json run = {{"format", io::kRunFormat},
                    {"host", "ci-runner"},
                    {"start_time", "2026-01-02T03:04:05Z"},
                    {"end_time", "2026-01-02T03:14:05Z"},
                    {"command", json::array({"cmkf", "campaign", "--scenario", s.name, "--seed",
                                             "7", "--runs", "20", "--out", "out dir"})},
                    {"campaign_json_sha256", io::sha256_hex(campaign_text)}};
  write_file(dir / io::files::kRunJson, run.dump(2) + "\n");

  // ensemble.csv
  const std::string eh = io::ensemble_header(l);
  std::string ens = eh + "\n";
  for (double t = 0.0; t <= s.duration + 1e-9; t += s.record) {
    std::map<std::string, double> v;
    v["step"] = std::round(t / s.dt);
    v["t"] = t;
    v["runs"] = runs;
    // Sample averages of chi2 values: mean dof, sd sqrt(2 dof / N).
    v["nees_mean"] =
        s.fail && t < s.duration / 3.0 ? 3.3 * n + g(rng) : n + std::sqrt(2.0 * n / runs) * g(rng);
    v["nis_mean"] = t == 0.0 ? kNaN : m + std::sqrt(2.0 * m / runs) * g(rng);
    for (std::size_t k = 0; k < l.states.size(); ++k) {
      const auto& st = l.states[k];
      v[io::col::err_mean(st)] = state_sd(k) * g(rng) / std::sqrt(runs);
      v[io::col::err_rms(st)] = state_sd(k);
      v[io::col::sd_mean(st)] = state_sd(k);
      v[io::col::nees_comp_mean(st)] = 1.0 + std::sqrt(2.0 / runs) * g(rng);
    }
    for (std::size_t i = 0; i < l.parameters.size(); ++i) {
      const auto& p = l.parameters[i];
      const double truth = s.theta_true[i];
      const double spread = 0.32 * truth * std::sqrt(600.0 / std::max(t, 10.0));
      const double mean = truth + (t < 1.0 ? truth : spread * 0.1 * g(rng));
      v[io::col::theta_mean(p)] = mean;
      v[io::col::theta_sd(p)] = spread;
      v[io::col::theta_q05(p)] = std::max(0.0, mean - 1.645 * spread);
      v[io::col::theta_q50(p)] = mean;
      v[io::col::theta_q95(p)] = mean + 1.645 * spread;
      v[io::col::theta_admissible_frac(p)] = 0.95;
      v[io::col::theta_min(p)] = std::max(0.0, mean - 3 * spread);
      v[io::col::theta_max(p)] = mean + 3 * spread;
    }
    ens += csv_line(eh, v);
  }
  write_file(dir / io::files::kEnsembleCsv, ens);

  // runs.csv; the raw estimates at the checkpoints are kept for the evidence.
  std::vector<std::vector<std::vector<double>>> raw_at(
      l.parameters.size(), std::vector<std::vector<double>>(s.checkpoints.size()));
  const std::string rh = io::runs_header(l, s.checkpoints);
  std::string rcsv = rh + "\n";
  for (int r = 0; r < s.runs; ++r) {
    std::map<std::string, double> v;
    v["run"] = r;
    v["seed"] = 1000 + r;
    v["inadmissible_steps"] = r % 3;
    v["nees_avg"] = n + 0.3 * g(rng);
    v["nis_avg"] = m + 0.2 * g(rng);
    for (std::size_t k = 0; k < l.states.size(); ++k) {
      v[io::col::final_err(l.states[k])] = state_sd(k) * g(rng);
      v[io::col::final_sd(l.states[k])] = state_sd(k);
    }
    for (std::size_t c = 0; c < s.checkpoints.size(); ++c)
      for (std::size_t i = 0; i < l.parameters.size(); ++i) {
        const double truth = s.theta_true[i];
        const double x = s.adaptive
                             ? truth * (1.0 + 0.3 * std::sqrt(150.0 / s.checkpoints[c]) * g(rng))
                             : s.theta0[i];
        v[io::col::theta_at(l.parameters[i], s.checkpoints[c])] = x;
        v[io::col::theta_raw_at(l.parameters[i], s.checkpoints[c])] = x;
        raw_at[i][c].push_back(x);
      }
    for (const auto& j : l.measurements) {
      for (int lag = 1; lag <= l.lags; ++lag) v[io::col::rho(j, lag)] = 0.01 * g(rng);
      v[io::col::kurt(j)] = 0.1 * g(rng);
    }
    v["white_steps"] = 1000;
    rcsv += csv_line(rh, v);
  }
  write_file(dir / io::files::kRunsCsv, rcsv);

  if (s.blocks) {
    const std::string bh = io::blocks_header(l);
    std::string b = bh + "\n";
    for (int r = 0; r < s.runs; ++r)
      for (int k = 0; k < 3; ++k) {
        std::map<std::string, double> v;
        v["run"] = r;
        v["block"] = k;
        v["t_start"] = 200.0 * k;
        v["t_end"] = 200.0 * (k + 1);
        v["nees_avg"] = n + 0.5 * g(rng);
        v["nis_avg"] = m + 0.3 * g(rng);
        for (const auto& st : l.states) v[io::col::nees_comp_avg(st)] = 1.0 + 0.1 * g(rng);
        v["steps"] = 2000;
        b += csv_line(bh, v);
      }
    write_file(dir / io::files::kBlocksCsv, b);
  }

  const std::string xh = io::raw_header(l);
  for (int r = 0; r < s.raw_runs; ++r) {
    std::string raw = xh + "\n";
    for (double t = 0.0; t <= s.duration + 1e-9; t += s.raw_dt) {
      std::map<std::string, double> v;
      v["t"] = t;
      for (std::size_t k = 0; k < l.states.size(); ++k) {
        const double truth = std::sin(0.1 * t + static_cast<double>(k));
        v[io::col::raw_true(l.states[k])] = truth;
        v[io::col::raw_est(l.states[k])] = truth + state_sd(k) * g(rng);
        v[io::col::raw_sd(l.states[k])] = state_sd(k);
      }
      for (std::size_t i = 0; i < l.parameters.size(); ++i) {
        const double est = s.theta_true[i] * (1.0 + std::exp(-t / 100.0) + 0.1 * g(rng));
        v[io::col::raw_theta(l.parameters[i])] = est;
        v[io::col::raw_theta_raw(l.parameters[i])] = est;
      }
      v["nees"] = n;
      v["nis"] = m;
      for (const auto& e : l.raw_extra) v[e] = 3.2e-3 * g(rng);
      raw += csv_line(xh, v);
    }
    write_file(dir / io::files::kRawDir / io::files::raw_file_name(r), raw);
  }

  // evidence.json
  const bool seed = s.kind == "seed";
  io::Evidence e;
  e.pass = !s.fail;
  e.alpha_family = 0.01;
  e.failed_requirements = s.fail ? std::vector<std::string>{"R-NEES"} : std::vector<std::string>{};
  e.message = s.fail ? "1 requirement failed" : "all requirements met";
  e.runs = s.runs;
  e.estimator = s.estimator;
  e.model = s.name;
  e.model_kind = s.kind;
  const std::vector<std::pair<double, double>> window{{200.0, 600.0}};
  e.requirements = {
      {"R-NEES",
       "The filter's state covariance is consistent with its errors." + s.statement_suffix,
       "Monte Carlo", "nees_window", window, "0.0025", "all"},
      {"R-NIS", "Innovations are consistent with their covariance.", "Monte Carlo", "nis_window",
       window, "0.0025", "all"},
      {"R-WHITE", "Innovations are white.", "Monte Carlo", "whiteness", {}, "0.0025", "all"},
      {"R-SV",
       "The noise-parameter estimate converges in probability.",
       "Monte Carlo",
       "sv_exceedance",
       {},
       "0.0025",
       "adaptive"}};
  auto test = [&](const char* id, const char* req, double stat, std::optional<double> dof,
                  double lo, double hi, double p, bool passed, std::string fig) {
    io::CheckResult t;
    t.id = id;
    t.requirement = req;
    t.statistic = stat;
    t.dof = dof;
    t.lower = lo;
    t.upper = hi;
    t.p_value = p;
    t.p_adjusted = std::min(1.0, 4.0 * p);
    t.passed = passed;
    t.window = "[200, 600] s";
    t.note = "two-sided t test over per-run window averages";
    t.figure = std::move(fig);
    e.tests.push_back(t);
  };
  test("T-NEES-window", "R-NEES", s.fail ? 9.5 : 6.1, n, 5.5, 6.5, s.fail ? 1e-6 : 0.4, !s.fail,
       "nees");
  test("T-NEES-early", "R-NEES", 6.0, n, 5.5, 6.5, 0.9, true, "window-averages");
  test("T-NIS-window", "R-NIS", 4.02, m, 3.7, 4.3, 0.7, true, "nis");
  test("T-WHITE-lag1", "R-WHITE", 0.003, std::nullopt, -0.02, 0.02, 0.6, true, "whiteness");
  // The seed's evidence names the parameter figures sv_*; a model's the generic ids.
  test("T-SV-exceed-600", "R-SV", 0.1, std::nullopt, 0.02, 0.3, 0.2, true,
       seed ? "sv_exceedance" : "theta_exceedance");
  test("T-NEES-comp-1", "R-NEES", 1.02, 1.0, 0.9, 1.1, 0.5, true, "nees_comp");
  test("T-SV-rate", "R-SV", -0.5, 1.0, -0.6, -0.4, 0.9, true, seed ? "sv_rate" : "theta_rate");
  {
    // A test `cmkf verify` could not run: passed, not applicable, no numbers.
    io::CheckResult t;
    t.id = "T-NIS-late";
    t.requirement = "R-NIS";
    t.statistic = kNaN;
    t.p_value = kNaN;
    t.p_adjusted = kNaN;
    t.applicable = false;
    t.passed = true;
    t.window = "[900, 1200] s";
    t.note = "not applicable: window beyond the campaign";
    e.tests.push_back(t);
  }
  e.parameters = l.parameters;
  e.checkpoints = s.checkpoints;
  for (std::size_t i = 0; i < l.parameters.size(); ++i) {
    io::ParameterConvergence c;
    c.parameter = l.parameters[i];
    const double truth = s.theta_true[i];
    for (std::size_t k = 0; k < s.checkpoints.size(); ++k) {
      const auto& x = raw_at[i][k];
      double mean = 0.0, var = 0.0, ms = 0.0;
      const bool constant =
          std::all_of(x.begin(), x.end(), [&](double y) { return y == x.front(); });
      for (double y : x) mean += y;
      mean /= static_cast<double>(x.size());
      for (double y : x) {
        var += (y - mean) * (y - mean);
        ms += (y - truth) * (y - truth);
      }
      var /= static_cast<double>(x.size() - 1);
      const double sd = constant ? 0.0 : std::sqrt(var);
      const double predicted = 0.3 * truth * std::sqrt(150.0 / s.checkpoints[k]);
      const double crb = 0.9 * predicted;
      c.rms_error.push_back(std::sqrt(ms / static_cast<double>(x.size())));
      c.predicted_sd.push_back(predicted);
      c.mean.push_back(constant ? x.front() : mean);
      c.mc_sd.push_back(sd);
      c.crb_sd.push_back(crb);
      c.efficiency.push_back(sd > 0.0 ? crb * crb / (sd * sd) : kNaN);
      const double t = s.checkpoints[k];
      c.exceedance.push_back(
          {t, 0.5 * truth, 0.3 * 150.0 / t, 0.1 * 150.0 / t, std::min(1.0, 0.6 * 150.0 / t)});
    }
    e.theta_true.push_back(truth);
    e.theta_final_mean.push_back(c.mean.back());
    e.theta_final_std.push_back(c.mc_sd.back());
    e.theta_predicted_std.push_back(c.predicted_sd.back());
    e.theta_crb_std.push_back(c.crb_sd.back());
    e.convergence.push_back(std::move(c));
  }
  e.consistency.window_length = 300.0;
  e.consistency.alpha_each = 0.0025;
  e.consistency.consistent_from = 0.0;
  e.consistency.note = "consistent from the first window";
  e.consistency.windows = {{0.0, 300.0, n, 0.5, m, 0.6, true},
                           {300.0, 600.0, n, 0.4, m, 0.7, true}};
  io::seal_campaign_files(dir);  // the data files' records, as `cmkf campaign` writes them
  e.requirements_source = "synthetic";
  write_file(dir / io::files::kEvidenceJson, e.file_text());
  rejudge(dir);

  if (s.power) {
    json power = {
        {"alpha_family", 0.01},
        {"campaign_size", {{"runs", 20}, {"duration", 600}}},
        {"false_alarm",
         {{"campaigns", 50}, {"alarms", 1}, {"rate", 0.02}, {"lower", 0.0005}, {"upper", 0.106}}},
        {"classes", json::array()}};
    for (const char* cls : {"fix_delay", "vrw_shape"})
      for (double mag : {1.0, 2.0, 4.0})
        power["classes"].push_back({{"class", cls},
                                    {"magnitude", mag},
                                    {"label", fmt::format("{} x{}", cls, mag)},
                                    {"campaigns", 20},
                                    {"detections", static_cast<int>(5 * mag)},
                                    {"rate", 0.25 * mag},
                                    {"lower", 0.2 * mag},
                                    {"upper", std::min(1.0, 0.3 * mag)}});
    write_file(dir / "power/power.json", power.dump(2) + "\n");
  }
}

void rejudge(const std::filesystem::path& dir) {
  const std::filesystem::path path = dir / io::files::kEvidenceJson;
  json ev = json::parse(read_file(path));
  ev["judged"]["files"] =
      io::file_records_json({io::record_file(dir, std::string(io::files::kCampaignJson))});
  write_file(path, ev.dump(2) + "\n");
}

}  // namespace cmkf::reports::testing
