#pragma once
/// @file power.hpp
/// Power study summary: from the verdicts of many independent campaigns (distinct seeds) of a
/// correct filter and of filters with injected faults, the false-alarm rate and the detection
/// probability per fault class and magnitude, with exact Clopper-Pearson intervals.
#include <array>
#include <filesystem>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "cmkf/format/command_summary.hpp"

namespace cmkf::verification {

/// One campaign's outcome: results.csv row `class,magnitude,label,seed,runs,duration,failed`.
struct PowerRecord {
  /// "correct" for the reference (fixed) filter; any class starting with "correct" is a correct
  /// filter too (e.g. "correct_ml", the adaptive one at the true model): a false-alarm cell.
  std::string fault_class;
  double magnitude = 1.0;
  std::string label;
  std::uint64_t seed = 0;
  int runs = 0;
  double duration = 0.0;
  bool failed = false;  ///< the verdict was "fail" (an alarm)
};

struct PowerCell {
  std::string fault_class, label;
  double magnitude = 1.0;
  std::int64_t campaigns = 0, alarms = 0;
  double rate = 0.0, lower = 0.0, upper = 0.0;  ///< 95% Clopper-Pearson
};

/// The detection levels whose magnitude the summary locates.
inline constexpr std::array<double, 2> kPowerLevels{0.5, 0.99};

/// The fault magnitude detected with probability `level`, per class and direction (below or
/// above 1), from the measured curve: the rate is interpolated linearly in log |magnitude|
/// between the last cell below the level and the first at or above it, walking out from 1.
/// The same interpolation on the curves of the Clopper-Pearson bounds gives the interval: the
/// upper bound's curve crosses nearest 1, the lower bound's farthest; [low, high] orders them by
/// magnitude, and an end is NaN where that curve does not reach the level within the
/// magnitudes measured.
struct PowerThreshold {
  std::string fault_class, direction;  ///< direction "below" (magnitude < 1) or "above"
  double level = 0.5;
  /// "interpolated"; "at most" (the cell nearest 1 already reaches the level: the threshold
  /// is at most its magnitude, not located); "not reached" (no cell reaches it).
  std::string status;
  double magnitude = 0.0, low = 0.0, high = 0.0;  ///< NaN where not defined
};

/// The smallest magnitude of one fault class and direction detected with rate >= 0.99.
struct SmallestDetected {
  std::string fault_class;
  std::string direction;  ///< "below" (magnitude < 1) or "above"
  double magnitude = 0.0, rate = 0.0;
  std::string label;
};

struct PowerSummary {
  double alpha_family = 0.01;
  int runs = 0;
  double duration = 0.0;
  PowerCell false_alarm;  ///< the "correct" class
  /// Every correct-filter class ("correct", "correct_ml", ...), in input order.
  std::vector<PowerCell> false_alarms;
  std::vector<PowerCell> classes;  ///< faults, in input order
  /// Per class and direction (below / above 1), the smallest |log magnitude| detected with
  /// rate >= 0.99, or none.
  std::vector<SmallestDetected> smallest_detected;
  std::vector<PowerThreshold> thresholds;  ///< per class, direction and level (kPowerLevels)
  nlohmann::json to_json() const;
};

/// Reads results.csv (strict header). @throws cmkf::io::InputError.
std::vector<PowerRecord> read_power_results(const std::string& path);
PowerSummary summarize_power(const std::vector<PowerRecord>& records, double alpha_family);

struct PowerSummaryCommandOptions {
  std::string results;         ///< results.csv of a power study (ci/power-study)
  std::string out;             ///< the output directory
  double alpha_family = 0.01;  ///< the verdicts' family-wise alpha
};
/// `cmkf power-summary RESULTS --out DIR`: writes DIR/power.json and DIR/power.csv; the
/// summary's message lists the rates.
io::CommandSummary run_power_summary(const PowerSummaryCommandOptions& options);

}  // namespace cmkf::verification
