#pragma once
/// @file power.hpp
/// Power study summary: from the verdicts of many independent campaigns (distinct seeds) of a
/// correct filter and of filters with injected faults, the false-alarm rate and the detection
/// probability per fault class and magnitude, with exact Clopper-Pearson intervals.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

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
  std::vector<nlohmann::json> smallest_detected;
  nlohmann::json to_json() const;
};

/// Reads results.csv (strict header). @throws cmkf::io::InputError.
std::vector<PowerRecord> read_power_results(const std::string& path);
PowerSummary summarize_power(const std::vector<PowerRecord>& records, double alpha_family);

/// `cmkf power-summary RESULTS --out DIR`: writes DIR/power.json and DIR/power.csv.
int run_power_summary(const std::string& results, const std::string& out, double alpha_family);

}  // namespace cmkf::verification
