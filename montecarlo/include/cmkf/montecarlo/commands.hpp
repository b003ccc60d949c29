#pragma once
/// @file commands.hpp
/// The CLI's subcommands as functions (the `cmkf` executable is a thin CLI11 front end), so
/// tests can run them in-process. Each takes its Options, returns an io::CommandSummary (what it
/// did, for the front end to print) and throws io::InputError for bad input.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "cmkf/filter_under_test.hpp"
#include "cmkf/format/command_summary.hpp"

namespace cmkf::mc {

struct SimulateOptions {
  std::string scenario = "seed";
  std::vector<std::string> sets;
  std::uint64_t seed = 0;
  std::uint64_t run = 0;
  std::optional<double> duration;
  int fix_every = 1;  ///< a fix (and a truth row) every k-th IMU row
  /// Each fix but the first and the last is left out of fixes.csv with this probability (a
  /// recording with dropouts; truth.csv keeps every row), drawn from its own stream of
  /// (seed, run). 0 <= drop_fixes < 1.
  double drop_fixes = 0.0;
  /// A model file: each measured cell but those of the first and the last row is left empty
  /// with this probability (partial measurements; a row left with no cell is a missing epoch),
  /// drawn from its own stream of (seed, run). 0 <= drop < 1.
  double drop = 0.0;
  std::string out;
};
/// The seed form: writes DIR/imu.csv, DIR/fixes.csv, DIR/truth.csv and DIR/simulation.json.
/// A model file (docs/model-files.md, "Recordings"): DIR/measurements.csv, DIR/inputs.csv (a
/// model with inputs), DIR/truth.csv and DIR/simulation.json, the data of campaign run `run`.
io::CommandSummary run_simulate(const SimulateOptions& o);

struct EstimateOptions {
  std::string imu;  ///< the seed form's files
  std::string fixes;
  std::string measurements;  ///< a model file's recording (model_recording.hpp)
  std::string inputs;        ///< its inputs (empty: none)
  /// "seed" (built-in defaults), a seed-form TOML, or a model file (then --measurements).
  std::string config = "seed";
  std::vector<std::string> sets;
  std::string out;
  /// The innovation gate (docs/cli.md, "Missing and edited fixes"): a fix whose NIS exceeds the
  /// chi-square(m) quantile 1 - gate is edited (0 < gate < 1); unset: no gate.
  std::optional<double> gate;
  std::vector<std::string> command;  ///< argv, recorded in run.json
  /// A model file's recording only: a user's filter instead of the built-in one of
  /// filter.estimator (docs/verify-your-filter.md, "On a recording"), recorded under
  /// filter_name (required with it). Its parameters() are written as theta, without a
  /// standard error (the suite has no theory of a user's estimator).
  cmkf::FilterFactory filter_factory;
  std::string filter_name;
};
/// Writes DIR/history.csv, innovations.csv, estimate.json and run.json (tied to estimate.json),
/// and removes the evidence and report of earlier data in DIR. The summary's message is the final
/// estimate and its standard error.
io::CommandSummary run_estimate(const EstimateOptions& o);

}  // namespace cmkf::mc
