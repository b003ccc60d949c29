#pragma once
/// @file allan.hpp
/// `cmkf allan`: the overlapping Allan deviation of every axis of an IMU recording
/// (cmkf/verification/allan.hpp), its VRW coefficient N (N^2 comparable with S_v) and bias
/// instability; writes DIR/allan.json, DIR/allan.csv and DIR/allan.svg (docs/math.md, "Allan
/// deviation").
#include <cstdint>
#include <string>
#include <vector>

#include "cmkf/format/command_summary.hpp"

namespace cmkf::reports {

struct AllanCommandOptions {
  std::string imu;                      ///< the recording's path
  std::string imu_sha256;               ///< SHA-256 of the bytes the samples were parsed from
  double dt = 0.0;                      ///< its sample period, s
  std::vector<std::string> axes;        ///< one name per axis ("x", "y")
  std::vector<std::vector<double>> dv;  ///< per axis, the delta-v samples, m/s
  std::vector<double> taus;             ///< extra tau (s), each a whole multiple of dt
  double confidence = 0.95;
  std::string out;
};

/// @throws io::InputError (`<command line>:0: ...`) for a tau that is not a whole multiple of
///         dt or is beyond half the record, a confidence outside (0, 1), too few samples.
/// The summary's message gives each axis's N and bias instability.
io::CommandSummary run_allan(const AllanCommandOptions& options);

}  // namespace cmkf::reports
