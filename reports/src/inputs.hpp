#pragma once
/// @file inputs.hpp
/// Reading a campaign directory into memory (internal to the reports module). Every file is read
/// once; its SHA-256 is taken from the same bytes that are parsed, so the manifest hashes exactly
/// what the report rests on. Names, sizes and columns come from campaign.json through
/// io::campaign_info_from_json and the column builders of campaign_format.hpp, evidence.json is
/// read by io::evidence_from_json (docs/architecture.md, "One campaign format"). Bad input
/// throws io::InputError located at FILE:LINE.
#include <cstddef>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cmkf/constants.hpp"
#include "cmkf/format/campaign_format.hpp"
#include "cmkf/format/csv.hpp"
#include "cmkf/format/evidence_format.hpp"
#include "cmkf/reports/report.hpp"
#include "json_doc.hpp"

namespace cmkf::reports::detail {

/// The power study's file, relative to the campaign directory (written by `cmkf power`).
inline constexpr std::string_view kPowerJson = "power/power.json";

/// The fixed column names of the campaign files. campaign_format.hpp builds the per-state,
/// per-measurement and per-parameter names (io::col) and writes these fixed ones only inside its
/// header builders; they are named here once for the readers of this module.
namespace fixed_col {
inline constexpr const char* kT = "t";        ///< ensemble.csv, raw: time [s]
inline constexpr const char* kRuns = "runs";  ///< ensemble.csv: runs averaged on the row
inline constexpr const char* kNeesMean = "nees_mean";
inline constexpr const char* kNisMean = "nis_mean";
inline constexpr const char* kRun = "run";      ///< runs.csv, blocks.csv
inline constexpr const char* kBlock = "block";  ///< blocks.csv
inline constexpr const char* kTStart = "t_start";
inline constexpr const char* kTEnd = "t_end";
inline constexpr const char* kNeesAvg = "nees_avg";  ///< runs.csv, blocks.csv
inline constexpr const char* kNisAvg = "nis_avg";
}  // namespace fixed_col

/// One input file as hashed for the manifest.
struct InputFile {
  std::string relative;  ///< path relative to the campaign directory, '/'-separated
  std::string sha256;
  std::size_t bytes = 0;
};

/// A CSV table with columns looked up by name.
class Table {
 public:
  Table() = default;
  explicit Table(io::CsvTable table) : t_(std::move(table)) {}
  [[nodiscard]] bool has(const std::string& name) const;
  /// The column; @throws io::InputError `FILE:1: missing column 'NAME'`.
  [[nodiscard]] std::vector<double> col(const std::string& name) const;
  /// Checks that all the columns exist (so a missing column is reported before any output).
  void require(const std::vector<std::string>& names) const;
  [[nodiscard]] std::size_t rows() const { return t_.rows.size(); }
  [[nodiscard]] long line(std::size_t row) const { return t_.lines.at(row); }
  [[nodiscard]] const std::string& path() const { return t_.path; }

 private:
  io::CsvTable t_;
};

/// The columns kept from one raw/run_NNNN.csv.
struct RawRun {
  std::string relative;  ///< raw/run_NNNN.csv
  long run = 0;          ///< NNNN
  std::map<std::string, std::vector<double>> cols;
};

struct Campaign {
  std::shared_ptr<const JsonDoc> doc;  ///< campaign.json as written (config, build provenance)
  /// run.json: the execution that wrote it (host, start and end times, command, throughput),
  /// checked to belong to this campaign.json.
  std::shared_ptr<const JsonDoc> run;
  io::CampaignInfo info;               ///< names, sizes, matrices
  /// The seed scenario's Q_a form ("note": T^3/4, "paper": T^3/3) from config.filter.qa_form;
  /// read only for kind "seed", empty when not recorded.
  std::string qa_form;

  [[nodiscard]] bool is_seed() const { return info.kind == "seed"; }
  [[nodiscard]] const io::CampaignLayout& layout() const { return info.layout; }
};

struct PowerClass {
  std::string cls, label;
  double magnitude = kNaN, campaigns = kNaN, detections = kNaN, rate = kNaN, lower = kNaN,
         upper = kNaN;
};

/// power.json "thresholds": the magnitude detected with probability `level` (NaN: none).
struct PowerThresholdRow {
  std::string cls, direction, status;
  double level = kNaN, magnitude = kNaN, low = kNaN, high = kNaN;
};

struct Power {
  double alpha_family = kNaN, runs = kNaN, duration = kNaN;
  double fa_campaigns = kNaN, fa_alarms = kNaN, fa_rate = kNaN, fa_lower = kNaN, fa_upper = kNaN;
  /// Every correct filter's false-alarm cell (power.json "false_alarms"; detections = alarms).
  std::vector<PowerClass> false_alarms;
  std::vector<PowerClass> classes;
  std::vector<PowerThresholdRow> thresholds;
};

struct Inputs {
  std::filesystem::path dir;
  std::vector<InputFile> files;  ///< every file read, in reading order
  Campaign campaign;
  Table ensemble;
  Table runs;
  std::optional<Table> blocks;  ///< absent when the campaign wrote no blocks.csv
  std::vector<RawRun> raw;      ///< sorted by run; the first keeps every column
  io::Evidence evidence;
  std::string evidence_file;  ///< DIR/evidence.json as shown in messages
  std::optional<Power> power;

  [[nodiscard]] const io::CampaignLayout& layout() const { return campaign.info.layout; }
  [[nodiscard]] std::string verdict() const { return io::verdict_name(evidence); }
};

/// How load_inputs takes DIR/evidence.json.
enum class EvidenceCheck {
  /// Only as the verdict of the data now in DIR (verification::checked_evidence: recomputed,
  /// byte for byte): what every public entry point uses (docs/architecture.md, "Integrity").
  kRecomputed,
  /// Only the records of the data it judged: for the rendering tests, whose evidence is made
  /// in code and could not be recomputed from their made-up data.
  kJudgedRecords,
};

/// Reads DIR. Raw runs beyond `max_raw_runs` are neither read nor hashed.
/// @throws io::InputError (missing or malformed file, wrong format, missing column, evidence
///         that `check` refuses).
Inputs load_inputs(const std::filesystem::path& dir, std::size_t max_raw_runs, EvidenceCheck check);

/// write_report with the evidence taken as `check` says (write_report: kRecomputed).
ReportResult write_campaign_report(const std::filesystem::path& dir, const ReportOptions& options,
                                   EvidenceCheck check);

/// The convergence record of parameter `name` in the evidence, or null.
const io::ParameterConvergence* find_convergence(const io::Evidence& e, std::string_view name);

}  // namespace cmkf::reports::detail
