#include "cmkf/format/campaign_format.hpp"

#include <filesystem>

#include "cmkf/format/file_records.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cmkf/format/csv.hpp"
#include "cmkf/format/estimator_name.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/format/json_file.hpp"
#include "cmkf/format/output_dir.hpp"
#include "cmkf/format/text_file.hpp"

namespace cmkf::io {

std::int64_t step_at(double t, double dt) {
  const double x = t / dt;
  return static_cast<std::int64_t>(std::floor(x + 1e-9 * std::max(1.0, x)));
}

void supersede_judgement(OutputDir& out, bool evidence) {
  if (evidence) out.remove_on_commit(std::string(files::kEvidenceJson));
  for (const std::string_view name : files::kReportOutputs) out.remove_on_commit(std::string(name));
}

std::string files::raw_file_name(std::int64_t run) { return fmt::format("run_{:04d}.csv", run); }

namespace col {
std::string err_mean(std::string_view s) { return fmt::format("err_mean_{}", s); }
std::string err_rms(std::string_view s) { return fmt::format("err_rms_{}", s); }
std::string sd_mean(std::string_view s) { return fmt::format("sd_mean_{}", s); }
std::string nees_comp_mean(std::string_view s) { return fmt::format("nees_comp_mean_{}", s); }
std::string theta_mean(std::string_view p) { return fmt::format("theta_mean_{}", p); }
std::string theta_sd(std::string_view p) { return fmt::format("theta_sd_{}", p); }
std::string theta_q05(std::string_view p) { return fmt::format("theta_q05_{}", p); }
std::string theta_q50(std::string_view p) { return fmt::format("theta_q50_{}", p); }
std::string theta_q95(std::string_view p) { return fmt::format("theta_q95_{}", p); }
std::string theta_admissible_frac(std::string_view p) {
  return fmt::format("theta_admissible_frac_{}", p);
}
std::string theta_min(std::string_view p) { return fmt::format("theta_min_{}", p); }
std::string theta_max(std::string_view p) { return fmt::format("theta_max_{}", p); }
std::string final_err(std::string_view s) { return fmt::format("final_err_{}", s); }
std::string final_sd(std::string_view s) { return fmt::format("final_sd_{}", s); }
std::string theta_at(std::string_view p, double c) {
  return fmt::format("theta_{}@{}", p, format_double(c));
}
std::string theta_raw_at(std::string_view p, double c) {
  return fmt::format("theta_raw_{}@{}", p, format_double(c));
}
std::string rho(std::string_view j, int lag) { return fmt::format("rho_{}_{}", j, lag); }
std::string kurt(std::string_view j) { return fmt::format("kurt_{}", j); }
std::string nees_comp_avg(std::string_view s) { return fmt::format("nees_comp_avg_{}", s); }
std::string raw_true(std::string_view s) { return fmt::format("true_{}", s); }
std::string raw_est(std::string_view s) { return fmt::format("est_{}", s); }
std::string raw_sd(std::string_view s) { return fmt::format("sd_{}", s); }
std::string raw_theta(std::string_view p) { return fmt::format("theta_{}", p); }
std::string raw_theta_raw(std::string_view p) { return fmt::format("theta_raw_{}", p); }
}  // namespace col

namespace {
// Appends ",name" (two appends: GCC 12 misreports `"," + std::string` under -Werror=restrict).
void add(std::string& h, const std::string& name) {
  h.push_back(',');
  h += name;
}

using Column = std::string (*)(std::string_view);

// Appends, per name in turn, its columns `cols` in their order.
void add_per(std::string& h, const std::vector<std::string>& names,
             std::initializer_list<Column> cols) {
  for (const auto& n : names)
    for (const Column c : cols) add(h, c(n));
}
}  // namespace

std::string ensemble_header(const CampaignLayout& l) {
  std::string h = "step,t,runs,nees_mean,nis_mean";
  add_per(h, l.states, {col::err_mean, col::err_rms, col::sd_mean, col::nees_comp_mean});
  add_per(h, l.parameters,
          {col::theta_mean, col::theta_sd, col::theta_q05, col::theta_q50, col::theta_q95,
           col::theta_admissible_frac});
  add_per(h, l.parameters, {col::theta_min, col::theta_max});
  return h;
}

std::string runs_header(const CampaignLayout& l, const std::vector<double>& checkpoints) {
  std::string h = "run,seed,inadmissible_steps,nees_avg,nis_avg";
  add_per(h, l.states, {col::final_err, col::final_sd});
  for (double c : checkpoints) {
    for (const auto& p : l.parameters) add(h, col::theta_at(p, c));
    for (const auto& p : l.parameters) add(h, col::theta_raw_at(p, c));
  }
  for (const auto& j : l.measurements)
    for (int L = 1; L <= l.lags; ++L) add(h, col::rho(j, L));
  h += ",white_steps";
  for (const auto& j : l.measurements) add(h, col::kurt(j));
  return h;
}

std::string blocks_header(const CampaignLayout& l) {
  std::string h = "run,block,t_start,t_end,nees_avg,nis_avg";
  for (const auto& s : l.states) add(h, col::nees_comp_avg(s));
  h += ",steps";
  return h;
}

std::string raw_header(const CampaignLayout& l) {
  std::string h = "t";
  for (const auto& s : l.states) add(h, col::raw_true(s));
  for (const auto& s : l.states) add(h, col::raw_est(s));
  for (const auto& s : l.states) add(h, col::raw_sd(s));
  for (const auto& p : l.parameters) add(h, col::raw_theta(p));
  for (const auto& p : l.parameters) add(h, col::raw_theta_raw(p));
  h += ",nees,nis";
  for (const auto& e : l.raw_extra) add(h, e);
  return h;
}

// ---- JSON ---------------------------------------------------------------------------------

nlohmann::json matrix_to_json(const Eigen::MatrixXd& m) {
  nlohmann::json a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index k = 0; k < m.cols(); ++k) row.push_back(m(i, k));
    a.push_back(std::move(row));
  }
  return a;
}

nlohmann::json vector_to_json(const Eigen::VectorXd& v) {
  nlohmann::json a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v[i]);
  return a;
}

namespace {

double finite_number(const nlohmann::json& j, const std::string& what, const std::string& file) {
  if (!j.is_number()) throw InputError(file, 0, fmt::format("'{}' must hold numbers", what));
  const double v = j.get<double>();
  if (!std::isfinite(v)) throw InputError(file, 0, fmt::format("'{}' is not finite", what));
  return v;
}

const nlohmann::json& member(const nlohmann::json& j, const std::string& key,
                             const std::string& where, const std::string& file) {
  if (!j.is_object() || !j.contains(key))
    throw InputError(file, 0, fmt::format("missing key '{}{}'", where, key));
  return j.at(key);
}

std::vector<std::string> names(const nlohmann::json& j, const std::string& what,
                               const std::string& file, bool allow_empty) {
  if (!j.is_array()) throw InputError(file, 0, fmt::format("'{}' must be an array of names", what));
  std::vector<std::string> out;
  for (const auto& e : j) {
    if (!e.is_string() || e.get<std::string>().empty())
      throw InputError(file, 0, fmt::format("'{}' must hold non-empty strings", what));
    out.push_back(e.get<std::string>());
  }
  if (out.empty() && !allow_empty) throw InputError(file, 0, fmt::format("'{}' is empty", what));
  return out;
}

ModelMatrices side_from_json(const nlohmann::json& j, const std::string& where,
                             const std::string& file, const CampaignLayout& l, int inputs) {
  ModelMatrices m;
  auto mat = [&](const char* key, Eigen::Index rows, Eigen::Index cols) {
    const std::string what = where + key;
    Eigen::MatrixXd v = matrix_from_json(member(j, key, where, file), what, file);
    // An input matrix of a model without inputs is n x 0: written as n empty rows or [].
    if (cols == 0 && v.size() == 0) return Eigen::MatrixXd(rows, 0);
    if (v.rows() != rows || v.cols() != cols)
      throw InputError(file, 0,
                       fmt::format("'{}' must be {}x{}, got {}x{}", what, rows, cols, v.rows(),
                                   v.cols()));
    return v;
  };
  const Eigen::Index n = l.n(), mm = l.m();
  m.F = mat("F", n, n);
  m.B = mat("B", n, inputs);
  m.H = mat("H", mm, n);
  m.Q0 = mat("Q0", n, n);
  m.R = mat("R", mm, mm);
  const auto& phi = member(j, "Phi", where, file);
  if (!phi.is_array() || static_cast<int>(phi.size()) != l.p())
    throw InputError(file, 0, fmt::format("'{}Phi' must hold {} matrices", where, l.p()));
  for (std::size_t i = 0; i < phi.size(); ++i) {
    const std::string what = fmt::format("{}Phi[{}]", where, i);
    Eigen::MatrixXd v = matrix_from_json(phi[i], what, file);
    if (v.rows() != n || v.cols() != n)
      throw InputError(file, 0, fmt::format("'{}' must be {}x{}", what, n, n));
    m.Phi.push_back(std::move(v));
  }
  m.theta = vector_from_json(member(j, "theta", where, file), where + "theta", file);
  if (m.theta.size() != l.p())
    throw InputError(file, 0, fmt::format("'{}theta' must have {} entries", where, l.p()));
  return m;
}

nlohmann::json side_to_json(const ModelMatrices& m) {
  nlohmann::json phi = nlohmann::json::array();
  for (const auto& p : m.Phi) phi.push_back(matrix_to_json(p));
  return {{"F", matrix_to_json(m.F)}, {"B", matrix_to_json(m.B)},   {"H", matrix_to_json(m.H)},
          {"Q0", matrix_to_json(m.Q0)}, {"Phi", phi},               {"R", matrix_to_json(m.R)},
          {"theta", vector_to_json(m.theta)}};
}

}  // namespace

Eigen::MatrixXd matrix_from_json(const nlohmann::json& j, const std::string& what,
                                 const std::string& file) {
  if (!j.is_array()) throw InputError(file, 0, fmt::format("'{}' must be an array of rows", what));
  const auto rows = static_cast<Eigen::Index>(j.size());
  Eigen::Index cols = -1;
  for (const auto& r : j) {
    if (!r.is_array()) throw InputError(file, 0, fmt::format("'{}' must be an array of rows", what));
    if (cols < 0) cols = static_cast<Eigen::Index>(r.size());
    if (static_cast<Eigen::Index>(r.size()) != cols)
      throw InputError(file, 0, fmt::format("'{}' has rows of different lengths", what));
  }
  Eigen::MatrixXd m(rows, std::max<Eigen::Index>(cols, 0));
  for (Eigen::Index i = 0; i < rows; ++i)
    for (Eigen::Index k = 0; k < m.cols(); ++k)
      m(i, k) = finite_number(j[static_cast<std::size_t>(i)][static_cast<std::size_t>(k)], what,
                              file);
  return m;
}

Eigen::VectorXd vector_from_json(const nlohmann::json& j, const std::string& what,
                                 const std::string& file) {
  if (!j.is_array()) throw InputError(file, 0, fmt::format("'{}' must be an array of numbers", what));
  Eigen::VectorXd v(static_cast<Eigen::Index>(j.size()));
  for (std::size_t i = 0; i < j.size(); ++i)
    v[static_cast<Eigen::Index>(i)] = finite_number(j[i], what, file);
  return v;
}

nlohmann::json CampaignInfo::model_json() const {
  nlohmann::json j;
  j["kind"] = kind;
  j["name"] = name;
  j["states"] = layout.states;
  j["measurements"] = layout.measurements;
  j["parameters"] = layout.parameters;
  j["raw_extra"] = layout.raw_extra;
  j["lags"] = layout.lags;
  j["inputs"] = static_cast<int>(truth.B.cols());
  j["dt"] = dt;
  j["duration"] = duration;
  j["steps"] = steps;
  j["measure_every"] = measure_every;
  j["estimator"] = estimator;
  j["adaptive"] = adaptive;
  j["checkpoints"] = checkpoints;
  j["truth"] = side_to_json(truth);
  j["filter"] = side_to_json(filter);
  return j;
}

namespace {

// A format-4 configuration as format 5 records it: filter.estimator (a name or a list) with
// covariance matching's old name read as "cm" (estimator_name.hpp).
nlohmann::json with_current_estimator_names(nlohmann::json config) {
  if (!config.is_object() || !config.contains("filter") || !config["filter"].is_object() ||
      !config["filter"].contains("estimator"))
    return config;
  nlohmann::json& e = config["filter"]["estimator"];
  const auto rename = [](nlohmann::json& name) {
    if (name.is_string()) name = current_estimator_name(name.get<std::string>());
  };
  if (e.is_array())
    for (auto& name : e) rename(name);
  else
    rename(e);
  return config;
}

}  // namespace

CampaignInfo campaign_info_from_json(const nlohmann::json& j, const std::string& file) {
  if (!j.is_object()) throw InputError(file, 0, "campaign.json must be a JSON object");
  const auto& fmt_tag = member(j, "format", "", file);
  const bool old_name =
      fmt_tag.is_string() && fmt_tag.get<std::string>() == kCampaignFormatOldEstimatorName;
  if (!fmt_tag.is_string() || (fmt_tag.get<std::string>() != kCampaignFormat && !old_name))
    throw InputError(file, 0,
                     fmt::format("not a campaign of format {} (format {}); rerun the campaign",
                                 kCampaignFormat, fmt_tag.dump()));
  CampaignInfo c;
  c.file = file;
  const auto& runs = member(j, "runs", "", file);
  if (!runs.is_number_integer() || runs.get<std::int64_t>() < 1)
    throw InputError(file, 0, "'runs' must be a positive integer");
  c.runs = runs.get<std::int64_t>();
  const auto& seed = member(j, "seed", "", file);
  if (!seed.is_number_unsigned()) throw InputError(file, 0, "'seed' must be a non-negative integer");
  c.seed = seed.get<std::uint64_t>();
  if (j.contains("config"))
    c.config = std::make_shared<const nlohmann::json>(
        old_name ? with_current_estimator_names(j.at("config")) : j.at("config"));
  const auto& m = member(j, "model", "", file);
  const std::string w = "model.";
  auto str = [&](const char* key) {
    const auto& v = member(m, key, w, file);
    if (!v.is_string()) throw InputError(file, 0, fmt::format("'{}{}' must be a string", w, key));
    return v.get<std::string>();
  };
  auto num = [&](const char* key) { return finite_number(member(m, key, w, file), w + key, file); };
  auto integer = [&](const char* key, std::int64_t lo, std::int64_t hi) {
    const auto& v = member(m, key, w, file);
    if (!v.is_number_integer() || v.get<std::int64_t>() < lo || v.get<std::int64_t>() > hi)
      throw InputError(file, 0, fmt::format("'{}{}' must be an integer in [{}, {}]", w, key, lo, hi));
    return v.get<std::int64_t>();
  };
  c.kind = str("kind");
  if (c.kind != "seed" && c.kind != "model")
    throw InputError(file, 0, fmt::format("'model.kind' must be \"seed\" or \"model\", got \"{}\"",
                                          c.kind));
  c.name = str("name");
  c.layout.states = names(member(m, "states", w, file), "model.states", file, false);
  c.layout.measurements =
      names(member(m, "measurements", w, file), "model.measurements", file, false);
  c.layout.parameters = names(member(m, "parameters", w, file), "model.parameters", file, true);
  c.layout.raw_extra = names(member(m, "raw_extra", w, file), "model.raw_extra", file, true);
  c.layout.lags = static_cast<int>(integer("lags", 1, 1000));
  const int inputs = static_cast<int>(integer("inputs", 0, 100000));
  c.dt = num("dt");
  c.duration = num("duration");
  if (!(c.dt > 0.0) || !(c.duration > 0.0))
    throw InputError(file, 0, "'model.dt' and 'model.duration' must be > 0");
  c.steps = integer("steps", 1, std::int64_t{1} << 50);
  c.measure_every = static_cast<int>(integer("measure_every", 1, 1000000));
  c.estimator = old_name ? current_estimator_name(str("estimator")) : str("estimator");
  const auto& ad = member(m, "adaptive", w, file);
  if (!ad.is_boolean()) throw InputError(file, 0, "'model.adaptive' must be true or false");
  c.adaptive = ad.get<bool>();
  const Eigen::VectorXd cps =
      vector_from_json(member(m, "checkpoints", w, file), "model.checkpoints", file);
  c.checkpoints.assign(cps.data(), cps.data() + cps.size());
  for (std::size_t i = 1; i < c.checkpoints.size(); ++i)
    if (!(c.checkpoints[i] > c.checkpoints[i - 1]))
      throw InputError(file, 0, "'model.checkpoints' must increase strictly");
  c.truth = side_from_json(member(m, "truth", w, file), "model.truth.", file, c.layout, inputs);
  c.filter = side_from_json(member(m, "filter", w, file), "model.filter.", file, c.layout, inputs);
  return c;
}

CampaignInfo read_campaign_info(const std::string& path, FileRecord* record) {
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  const std::string name = std::filesystem::path(path).filename().string();
  // Hashed from the bytes that are parsed: the root record is checked against run.json's tie.
  const std::string text = read_text_file(path);
  const nlohmann::json j = parse_json_text(text, path);
  FileRecorder recorder(name);
  recorder.add(text);
  const FileRecord own = recorder.finish();
  CampaignInfo c = campaign_info_from_json(j, path);
  // Before any data file is read: every one the campaign wrote, as it wrote it; and the
  // records themselves (campaign.json) as the campaign wrote them.
  check_file_records(dir, j, path);
  check_run_tie(dir, "campaign_json_sha256", files::kCampaignJson, own.sha256);
  if (record != nullptr) *record = own;
  return c;
}

}  // namespace cmkf::io
