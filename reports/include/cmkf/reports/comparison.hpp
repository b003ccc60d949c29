#pragma once
/// @file comparison.hpp
/// The paired estimator comparison: several campaigns of the same model and truth that differ
/// only in the noise-parameter estimator (`cmkf campaign --set 'filter.estimator=["cm","ml"]'`
/// runs them on the same simulated data into OUT/<estimator>), compared against each other and
/// against the Cramér-Rao bound, per noise parameter of the model (names from campaign.json's
/// layout). Writes, into the output directory,
///   - comparison.json: per estimator its name, directory (relative to the output directory),
///     verdict, failed requirements, the time from which NEES and NIS are consistent, and per
///     parameter and checkpoint the Monte Carlo mean of the raw estimate, the relative bias
///     (mean / truth − 1) with its standard error, the Monte Carlo relative standard deviation
///     (with an interval), the CRB relative standard deviation, the efficiency (CRB variance /
///     Monte Carlo variance, with an interval) and the estimator's own predicted standard
///     deviation; plus the campaigns' common seed, runs, model, dt, measurement rate,
///     duration, true parameters and checkpoints and the SHA-256 of every input file;
///   - comparison.csv: the same numbers, one row per estimator × parameter × checkpoint;
///   - comparison.md / comparison.html: a summary table, a table per estimator and the figures
///     (the HTML is self-contained like report.html: inline CSS and SVG, no scripts);
///   - figures/compare_theta_spread.svg (relative spread of each estimate against time,
///     log-log, with the CRB funnel) and figures/compare_efficiency.svg (efficiency against
///     time, line at 1), one panel per parameter.
///
/// The Monte Carlo mean and spread are recomputed from each campaign's runs.csv (columns
/// io::col::theta_raw_at(parameter, t)); the CRB, the estimator's own prediction and the
/// consistency onset come from its evidence.json (`cmkf verify`). Same inputs give the same
/// bytes: no clock, locale or host enters the output, and directories are recorded relative to
/// the output directory. Nothing partial is left behind on failure (io::OutputDir).
#include <filesystem>
#include <string>
#include <vector>

#include "cmkf/format/command_summary.hpp"

namespace cmkf::reports {

struct ComparisonOptions {
  /// Two-sided confidence level of the intervals on the Monte Carlo spread and the efficiency
  /// (chi-square intervals of a normal sample variance with N − 1 degrees of freedom) and on the
  /// log-log slope of the spread. Must lie in (0, 1).
  double confidence = 0.95;
  /// The targets an efficient adaptive estimator is expected to meet, shown next to the
  /// measured values (they decide nothing: the verdicts are the campaigns' requirements):
  /// relative standard deviation at the last checkpoint within this multiple of the CRB ...
  double sd_ratio_target = 1.1;
  /// ... |relative bias| at the last checkpoint below this ...
  double bias_target = 0.02;
  /// ... and NEES/NIS consistent from this time [s] on.
  double consistent_by = 600.0;
};

struct ComparisonResult {
  std::filesystem::path json;           ///< OUT/comparison.json
  std::filesystem::path csv;            ///< OUT/comparison.csv
  std::filesystem::path markdown;       ///< OUT/comparison.md
  std::filesystem::path html;           ///< OUT/comparison.html
  std::vector<std::string> figures;     ///< figure ids (figures/<id>.svg)
  std::vector<std::string> estimators;  ///< labels, in the order of the campaign directories
  /// Non-fatal issues an auditor should hear about: evidence.json's recorded mean or spread
  /// disagreeing with runs.csv (stale evidence), campaigns whose CRB differ, missing optional
  /// sections (consistency).
  std::vector<std::string> warnings;
  /// Drawing notes from the plotting module (points skipped, e.g. a zero spread on a log axis).
  std::vector<std::string> render_warnings;
  std::string message;  ///< one-line summary
};

/// Compares the campaigns in `campaign_dirs` (at least two, each with campaign.json, runs.csv,
/// ensemble.csv and evidence.json) and writes the comparison into `out` (see the file comment).
/// @throws cmkf::io::InputError for bad input, located at FILE:LINE: a missing or malformed file,
/// campaigns that are not paired (a different seed, runs, model names, dt, duration, measurement
/// rate, truth or checkpoints in campaign.json: located at the value in the differing file,
/// naming the key), fewer than two
/// directories or one given twice (`<command line>:0`). Nothing is written then.
/// @throws cmkf::Error for unusable options.
ComparisonResult write_comparison(const std::filesystem::path& out,
                                  const std::vector<std::filesystem::path>& campaign_dirs,
                                  const ComparisonOptions& options = {});

/// Options of the `cmkf compare --out OUT DIR...` subcommand.
struct CompareCommandOptions {
  std::string out;                ///< output directory
  std::vector<std::string> dirs;  ///< the campaign directories, in table order
  ComparisonOptions compare{};
};

/// `cmkf compare`: writes the comparison. The summary's message names comparison.html, its
/// warnings are ComparisonResult::warnings.
/// @throws cmkf::io::InputError for bad input.
io::CommandSummary run_compare(const CompareCommandOptions& options);

}  // namespace cmkf::reports
