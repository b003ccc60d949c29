#pragma once
/// @file evidence_format.hpp
/// evidence.json, defined once: the type `cmkf verify` fills and writes and that `cmkf report`
/// and `cmkf compare` read back (docs/architecture.md, "One campaign format").
/// A number that is undefined (NaN: no prediction, no bound, a check not evaluated) is written
/// as null and read back as NaN.
#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "cmkf/format/file_records.hpp"

namespace cmkf::io {

/// Format tag of evidence.json (2: per-parameter estimates and convergence; 3: the records of
/// the data it judged and the requirements text it applied, so that a report can recompute it;
/// 4: covariance matching recorded as "cm", estimator_name.hpp). Only this format is read: a
/// report recomputes the evidence and requires these very bytes, so older evidence is made
/// again by `cmkf verify` (which reads a campaign.json of format 4).
inline constexpr std::string_view kEvidenceFormat = "cmkf-evidence-4";

/// Figures a check result points to (`CheckResult::figure`): the ids of the report's figures
/// that show the statistic, named here once for `cmkf verify` and `cmkf report`.
namespace figure {
inline constexpr std::string_view kNees = "nees";
inline constexpr std::string_view kNis = "nis";
inline constexpr std::string_view kNeesComponents = "nees_comp";
inline constexpr std::string_view kWhiteness = "whiteness";
inline constexpr std::string_view kTheta = "theta";
inline constexpr std::string_view kThetaRate = "theta_rate";
inline constexpr std::string_view kThetaExceedance = "theta_exceedance";
}  // namespace figure

/// A window bound as a requirements file gives it: seconds, or a fraction of the record's
/// duration (docs/cli.md, "Requirements").
struct WindowBound {
  double value = 0.0;
  bool of_record = false;
};

struct Requirement {
  std::string id;
  std::string statement;
  std::string method;
  std::string check;  ///< a row of the check table (verification/src/checks.*)
  /// s, on the record the evidence judged (the given bounds resolved against its duration)
  std::vector<std::pair<double, double>> windows;
  std::string level;
  std::string applies_to;  ///< "all" or "adaptive"
  long windows_line = 0;   ///< the line of `windows` in its file, for messages (not written)
  /// As the requirements file gives them (not written: evidence.json has the resolved ones).
  std::vector<std::pair<WindowBound, WindowBound>> given_windows{};
};

/// One check's result, as it appears in evidence.json.
struct CheckResult {
  std::string id;
  std::string requirement;
  double statistic = 0.0;
  std::optional<double> dof;
  std::optional<double> lower, upper;  ///< acceptance region at the Bonferroni level (display)
  double p_value = 1.0;
  double p_adjusted = 1.0;  ///< Holm-adjusted
  bool applicable = true;
  /// Not made although the requirement applies to this evidence (its `note` says why: a window
  /// beyond the record, an estimate outside its asymptotic regime, no prediction to test
  /// against): the verdict is then "incomplete". False for a check that is not applicable to
  /// this kind of evidence (a recording has no truth, a fixed filter no estimate).
  bool not_verified = false;
  bool passed = true;
  std::string window;
  std::string note;
  std::string figure;
};

/// Convergence of one noise parameter's estimate over the checkpoints.
struct ParameterConvergence {
  std::string parameter;             ///< the parameter's name (the seed: S_v_x, S_v_y)
  std::vector<double> rms_error;     ///< RMS of the raw estimate's error across runs
  std::vector<double> predicted_sd;  ///< the estimator's asymptotic sd (seed: Omega; ml: CRB;
                                     ///< NaN for an estimator without a prediction)
  std::vector<double> mean;          ///< Monte Carlo mean of the raw estimate
  std::vector<double> mc_sd;         ///< Monte Carlo sd of the raw estimate
  std::vector<double> crb_sd;        ///< Cramer-Rao bound sd (NaN where unidentifiable)
  std::vector<double> efficiency;    ///< crb_sd^2 / mc_sd^2 (NaN for "fixed")
  struct Exceedance {
    double t, epsilon, p, lower, upper;
  };
  std::vector<Exceedance> exceedance;
};

/// When the filter becomes consistent (a diagnostic, not a requirement).
struct ConsistencyOnset {
  struct Window {
    double t_start = 0, t_end = 0;
    double nees = 0, nees_p = 1, nis = 0, nis_p = 1;
    bool passed = false;
  };
  double window_length = 0;
  double alpha_each = 0;                  ///< per-test level: alpha_family / (2 windows)
  std::optional<double> consistent_from;  ///< start of the first window after which all pass
  std::string note;
  std::vector<Window> windows;
};

/// A recording's data editing (`cmkf verify ESTIMATE_DIR`): the epochs of the fixes' grid
/// without a fix, and the fixes the innovation gate edited (their times relative to the first
/// fix). The checks use every innovation, edited or not (docs/math.md, "Missing and edited
/// measurements").
struct RecordingEditing {
  std::int64_t missing_fixes = 0;
  double gate_probability = 0.0;  ///< 0: no gate
  std::vector<double> edited_t;   ///< s after the first fix
};

/// The verdict: "pass" only when every requirement that applies was verified and none failed;
/// "fail" when one failed (or nothing applicable was verified); "incomplete" when none failed
/// but some were not verified (`unverified_requirements`, their checks' notes say why).
struct Evidence {
  bool pass = false;
  bool incomplete = false;
  std::vector<std::string> unverified_requirements;
  double alpha_family = 0.01;
  std::vector<Requirement> requirements;
  std::vector<CheckResult> tests;
  std::vector<std::string> failed_requirements;
  std::string message;
  std::int64_t runs = 0;
  std::string estimator;
  std::string model;       ///< CampaignInfo::name
  std::string model_kind;  ///< CampaignInfo::kind ("seed" or "model"), or "recording"
  // Estimates at the last checkpoint, in parameter order.
  std::vector<std::string> parameters;
  std::vector<double> theta_true, theta_final_mean, theta_final_std, theta_predicted_std,
      theta_crb_std;
  std::vector<double> checkpoints;
  std::vector<ParameterConvergence> convergence;
  ConsistencyOnset consistency;
  RecordingEditing editing;  ///< model_kind "recording" only (written and read only there)
  /// The folder's root files the verdict was computed from, as they were then (campaign.json,
  /// or a recording's estimate.json): every data file is bound to them by their own records,
  /// so a report checks these before it shows the verdict (docs/architecture.md, "Integrity").
  std::vector<FileRecord> judged;
  /// The requirements applied: "builtin" or the file given, its text and the text's SHA-256.
  std::string requirements_source;
  std::string requirements_sha256;
  std::string requirements_toml;

  /// evidence.json. For the seed model (model_kind "seed") `estimates` also carries the
  /// S_v_* keys of format 1 (the same values as the theta_* arrays).
  nlohmann::json to_json() const;
  /// evidence.json's bytes: what `cmkf verify` writes, and what a reader that recomputes the
  /// evidence compares the file with.
  std::string file_text() const;
};

/// Reads evidence.json back. @throws io::InputError `FILE:0:` naming the malformed key.
Evidence evidence_from_json(const nlohmann::json& j, const std::string& file);

/// "pass", "fail" or "incomplete".
std::string verdict_name(const Evidence& e);
/// The same as the command line and the reports show it: "PASS", "FAIL" or "INCOMPLETE".
std::string verdict_label(const Evidence& e);

/// True when `requirement` (e.g. "REQ-NEES-01") is among the evidence's failed requirements.
bool requirement_failed(const Evidence& e, const std::string& requirement);
Evidence read_evidence(const std::string& path);

}  // namespace cmkf::io
