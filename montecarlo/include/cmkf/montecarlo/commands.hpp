#pragma once
/// @file commands.hpp
/// The CLI's subcommands as functions (the `cmkf` executable is a thin CLI11 front end), so
/// tests can run them in-process. Each takes its Options, returns an io::CommandSummary (what it
/// did, for the front end to print) and throws io::InputError for bad input.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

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
  std::string out;
};
/// Writes DIR/imu.csv, DIR/fixes.csv, DIR/truth.csv and DIR/simulation.json.
io::CommandSummary run_simulate(const SimulateOptions& o);

struct EstimateOptions {
  std::string imu;
  std::string fixes;
  std::string config = "seed";  ///< "seed" (built-in defaults) or a TOML file
  std::vector<std::string> sets;
  std::string out;
  /// The innovation gate (docs/cli.md, "Missing and edited fixes"): a fix whose NIS exceeds the
  /// chi-square(m) quantile 1 - gate is edited (0 < gate < 1); unset: no gate.
  std::optional<double> gate;
  std::vector<std::string> command;  ///< argv, recorded in run.json
};
/// Writes DIR/history.csv, innovations.csv, estimate.json and run.json (tied to estimate.json),
/// and removes the evidence and report of earlier data in DIR. The summary's message is the final
/// estimate and its standard error.
io::CommandSummary run_estimate(const EstimateOptions& o);

}  // namespace cmkf::mc
