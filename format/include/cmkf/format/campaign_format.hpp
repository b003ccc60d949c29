#pragma once
/// @file campaign_format.hpp
/// The campaign directory format, defined once: file names, every column name of
/// `ensemble.csv`, `runs.csv`, `blocks.csv` and `raw/run_NNNN.csv`, and the `campaign.json`
/// description of the model (names, sizes, matrices) that `cmkf verify`, `cmkf report` and
/// `cmkf compare` read. The campaign writer and every reader include this header, so a column
/// is named in one place (docs/architecture.md, "One campaign format").
///
/// Column scheme for a model with states s, measurement components j and noise parameters p
/// (names from the model):
///   ensemble.csv  step,t,runs,nees_mean,nis_mean, per s err_mean_s,err_rms_s,sd_mean_s,
///                 nees_comp_mean_s, per p theta_mean_p,theta_sd_p,theta_q05_p,theta_q50_p,
///                 theta_q95_p,theta_admissible_frac_p, per p theta_min_p,theta_max_p
///   runs.csv      run,seed,inadmissible_steps,nees_avg,nis_avg, per s final_err_s,final_sd_s,
///                 per checkpoint c: per p theta_p@c, per p theta_raw_p@c; per j and lag L
///                 rho_j_L, white_steps, per j kurt_j
///   blocks.csv    run,block,t_start,t_end,nees_avg,nis_avg, per s nees_comp_avg_s, steps
///   raw           t, per s true_s, per s est_s, per s sd_s, per p theta_p, per p theta_raw_p,
///                 nees, nis, then the model's extra columns (the seed: acc_err_x, acc_err_y)
#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <string_view>
#include <vector>

namespace cmkf::io {

/// Format tag of campaign.json (2: generic model description and theta_* columns; 3: integrity
/// records of the data files; 4: deterministic, the same bytes for the same configuration and
/// build, with what differs from one execution to the next in run.json; 5: covariance matching
/// recorded as "cm", estimator_name.hpp).
inline constexpr std::string_view kCampaignFormat = "cmkf-campaign-5";
/// The previous format, still read: format 5 but for covariance matching's old name "seed",
/// which campaign_info_from_json reads as "cm" (in `model.estimator` and `config`).
inline constexpr std::string_view kCampaignFormatOldEstimatorName = "cmkf-campaign-4";
/// Format tag of run.json: one execution's record (host, start and end times, command,
/// throughput, the shards merged), tied to its campaign.json by that file's SHA-256.
inline constexpr std::string_view kRunFormat = "cmkf-run-1";

/// The step in force at time t on a grid of step dt: the last k with k dt <= t, to a relative
/// 1e-9 of a step, so that t = 0.3 at dt = 0.1 is step 3 although 0.3 / 0.1 is a few ulps
/// below 3. The campaign's checkpoints and blocks, and every reader of them, use this rule.
std::int64_t step_at(double t, double dt);

/// Innovation autocorrelation lags 1..kWhitenessLags kept per run (runs.csv rho_j_L).
inline constexpr int kWhitenessLags = 5;

namespace files {
inline constexpr std::string_view kCampaignJson = "campaign.json";
inline constexpr std::string_view kRunJson = "run.json";
inline constexpr std::string_view kEnsembleCsv = "ensemble.csv";
inline constexpr std::string_view kRunsCsv = "runs.csv";
inline constexpr std::string_view kBlocksCsv = "blocks.csv";
inline constexpr std::string_view kEvidenceJson = "evidence.json";
inline constexpr std::string_view kRawDir = "raw";
// The report's outputs (`cmkf report`, reports/include/cmkf/reports/report.hpp).
inline constexpr std::string_view kReportHtml = "report.html";
inline constexpr std::string_view kReportMd = "report.md";
inline constexpr std::string_view kReportPdf = "report.pdf";
inline constexpr std::string_view kManifest = "manifest.sha256";
inline constexpr std::string_view kFiguresDir = "figures";
/// What the report made from a folder's evidence: stale, and removed, once the evidence is
/// made again (`cmkf verify`; docs/architecture.md, "Integrity").
inline constexpr std::string_view kReportOutputs[] = {kReportHtml, kReportMd, kReportPdf, kManifest,
                                                      kFiguresDir};
/// raw/run_NNNN.csv (the name inside kRawDir).
std::string raw_file_name(std::int64_t run);
}  // namespace files

class OutputDir;
/// What `out`'s commit replaces no longer holds for the outputs made from it: the commit
/// removes the report's (kReportOutputs) and, when `evidence`, evidence.json too (new data: a
/// campaign's or an estimate's; new evidence: `cmkf verify`).
void supersede_judgement(OutputDir& out, bool evidence);

/// Names of what a campaign records: they fix the columns of every file.
struct CampaignLayout {
  std::vector<std::string> states;        ///< n state names (NEES has n dof)
  std::vector<std::string> measurements;  ///< m measurement components (NIS has m dof)
  std::vector<std::string> parameters;    ///< p noise parameters theta
  std::vector<std::string> raw_extra;     ///< model-specific raw columns (seed: acc_err_x, ...)
  int lags = kWhitenessLags;

  int n() const { return static_cast<int>(states.size()); }
  int m() const { return static_cast<int>(measurements.size()); }
  int p() const { return static_cast<int>(parameters.size()); }
};

namespace col {
// ensemble.csv
std::string err_mean(std::string_view state);
std::string err_rms(std::string_view state);
std::string sd_mean(std::string_view state);
std::string nees_comp_mean(std::string_view state);
std::string theta_mean(std::string_view param);
std::string theta_sd(std::string_view param);
std::string theta_q05(std::string_view param);
std::string theta_q50(std::string_view param);
std::string theta_q95(std::string_view param);
std::string theta_admissible_frac(std::string_view param);
std::string theta_min(std::string_view param);
std::string theta_max(std::string_view param);
// runs.csv (checkpoint c printed by format_double)
std::string final_err(std::string_view state);
std::string final_sd(std::string_view state);
std::string theta_at(std::string_view param, double checkpoint);
std::string theta_raw_at(std::string_view param, double checkpoint);
std::string rho(std::string_view measurement, int lag);
std::string kurt(std::string_view measurement);
// blocks.csv
std::string nees_comp_avg(std::string_view state);
// raw/run_NNNN.csv
std::string raw_true(std::string_view state);
std::string raw_est(std::string_view state);
std::string raw_sd(std::string_view state);
std::string raw_theta(std::string_view param);
std::string raw_theta_raw(std::string_view param);
}  // namespace col

/// Comma-separated header lines (no newline).
std::string ensemble_header(const CampaignLayout& l);
std::string runs_header(const CampaignLayout& l, const std::vector<double>& checkpoints);
std::string blocks_header(const CampaignLayout& l);
std::string raw_header(const CampaignLayout& l);

/// One side (truth or filter) of the model: x+ = F x + B u + xi, z = H x + eta,
/// Cov(xi) = Q0 + sum theta_i Phi_i, Cov(eta) = R, at the base rate dt.
struct ModelMatrices {
  Eigen::MatrixXd F, B, H, Q0, R;
  std::vector<Eigen::MatrixXd> Phi;
  Eigen::VectorXd theta;  ///< truth: the true theta; filter: theta0
};

/// What campaign.json says about the campaign, as every reader needs it.
struct CampaignInfo {
  std::string file;  ///< the campaign.json it was read from (for messages)
  std::string kind;  ///< "seed" (the built-in seed scenario) or "model" (a model file)
  std::string name;  ///< "seed" or the model file's stem
  CampaignLayout layout;
  double dt = 0.0;            ///< base step, s
  double duration = 0.0;      ///< s
  std::int64_t steps = 0;     ///< base steps per run
  int measure_every = 1;      ///< a measurement every k-th base step
  std::int64_t runs = 0;      ///< runs in the outputs
  std::uint64_t seed = 0;     ///< campaign seed
  std::string estimator;      ///< "cm", "ml", "fixed", another built-in, or a user filter's name
  bool adaptive = true;       ///< the filter estimates theta (false for "fixed")
  std::vector<double> checkpoints;  ///< s, the times of the theta columns of runs.csv
  ModelMatrices truth;   ///< the model the truth was simulated from (the seed: its LTI form)
  ModelMatrices filter;  ///< the filter's model; theta = theta0
  /// The resolved configuration as recorded (for display); null where campaign.json has none.
  std::shared_ptr<const nlohmann::json> config;

  /// The "model" object of campaign.json (layout, sizes, matrices, estimator).
  nlohmann::json model_json() const;
};

/// A campaign before it runs, as `cmkf plan` predicts it (docs/math.md, "Planning a
/// campaign"): what campaign.json will say, and what the filter starts from.
struct PlannedCampaign {
  CampaignInfo info;
  Eigen::MatrixXd filter_P0;     ///< the filter's initial covariance
  Eigen::MatrixXd error_P0;      ///< covariance of the filter's initial error
  /// The truth's initial state for a dynamics mismatch, whose truth states enter the error:
  Eigen::VectorXd truth_mean0;     ///< E x_0 (NaN where the scenario's trajectory sets it)
  Eigen::MatrixXd truth_P0;        ///< Cov(x_0)
  Eigen::MatrixXd truth_error_P0;  ///< Cov(x_0, e_0)
  std::int64_t white_start = 0;  ///< the whiteness window: the measured steps k > white_start
  std::string source;            ///< the scenario's source ("seed" or the TOML file)
};

struct FileRecord;
/// Reads and validates DIR/campaign.json's format, model and campaign fields, after checking
/// its integrity: DIR/run.json's tie to these bytes, then the records of every data file
/// (file_records.hpp). `record`, when given, receives campaign.json's own record (what a
/// verdict computed from it was computed from).
/// @throws io::InputError `FILE:0: ...` naming the missing or malformed key, or the file that
///         differs from its record.
CampaignInfo read_campaign_info(const std::string& campaign_json_path,
                                FileRecord* record = nullptr);
/// The same from a parsed document (the path is used in messages).
CampaignInfo campaign_info_from_json(const nlohmann::json& j, const std::string& file);

/// Matrix <-> JSON (array of rows); from_json validates shape and finiteness.
nlohmann::json matrix_to_json(const Eigen::MatrixXd& m);
Eigen::MatrixXd matrix_from_json(const nlohmann::json& j, const std::string& what,
                                 const std::string& file);
nlohmann::json vector_to_json(const Eigen::VectorXd& v);
Eigen::VectorXd vector_from_json(const nlohmann::json& j, const std::string& what,
                                 const std::string& file);

}  // namespace cmkf::io
