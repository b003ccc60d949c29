#pragma once
/// @file commands.hpp
/// The CLI's subcommands as functions (the `cmkf` executable is a thin CLI11 front end), so
/// tests can run them in-process. Each returns the process exit code and throws io::InputError for
/// bad input.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace cmkf::mc {

struct SimulateOptions {
  std::string scenario = "seed";
  std::vector<std::string> sets;
  std::uint64_t seed = 0;
  std::uint64_t run = 0;
  std::optional<double> duration;
  int fix_every = 1;  ///< a fix (and a truth row) every k-th IMU row
  std::string out;
};
/// Writes DIR/imu.csv, DIR/fixes.csv, DIR/truth.csv and DIR/simulation.json.
int run_simulate(const SimulateOptions& o);

struct EstimateOptions {
  std::string imu;
  std::string fixes;
  std::string config = "seed";  ///< "seed" (built-in defaults) or a TOML file
  std::vector<std::string> sets;
  std::string out;
  bool quiet = false;
};
/// Writes DIR/history.csv and DIR/estimate.json; prints the final estimate unless quiet.
int run_estimate(const EstimateOptions& o);

}  // namespace cmkf::mc
