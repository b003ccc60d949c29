#pragma once
// The campaign directory as `cmkf verify` reads it: campaign.json (every name and size), and
// the ensemble, runs and blocks tables, with the accessors the checks use. Missing data is an
// io::InputError at its file and line, never a check that is "not applicable". An undefined
// value is accepted only from a run that diverged (docs/math.md, "Divergent runs"): the checks
// that use it fail.
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "cmkf/format/campaign_format.hpp"
#include "cmkf/format/csv.hpp"
#include "cmkf/format/file_records.hpp"

namespace cmkf::verification {

struct CampaignData {
  io::CampaignInfo info;
  io::FileRecord judged;  ///< campaign.json's record (the evidence's `judged`)
  io::CsvTable ensemble, runs, blocks;
  std::vector<double> checkpoints;  ///< campaign.json's checkpoints within the duration, s
  /// Per run, the start of the first block whose NEES, or NIS over a block with a measurement,
  /// is undefined (the filter's covariance or error stopped being finite or positive definite:
  /// the run diverged), or +inf.
  std::vector<double> diverged_from;

  int run_count() const { return static_cast<int>(info.runs); }
  /// Whether run r diverged at or before time t (by default, at any time).
  bool diverged(std::size_t r, double t = std::numeric_limits<double>::infinity()) const {
    return std::isfinite(diverged_from[r]) && diverged_from[r] <= t;
  }
  /// The runs that diverged at or before t, in order.
  std::vector<int> diverged_runs(double t = std::numeric_limits<double>::infinity()) const;
};

/// Reads DIR's campaign.json, ensemble.csv, runs.csv and blocks.csv.
/// @throws io::InputError for a missing or malformed file, or fewer than 2 runs.
CampaignData read_campaign_data(const std::filesystem::path& dir);

/// "[a, b] s", the window as the evidence shows it.
std::string window_text(double a, double b);

/// Per-run, duration-weighted average of a blocks.csv column over the blocks inside [a, b]; NaN
/// for a run that diverged and has an undefined value there.
/// @throws io::InputError if a value of a run that did not diverge is undefined, or a run has no
/// block inside the window.
std::vector<double> window_averages(const CampaignData& d, const std::string& column, double a,
                                    double b);

/// The ensemble.csv row recorded at t (nearest step within dt/2).
/// @throws io::InputError if the ensemble has no row there.
std::size_t ensemble_row(const CampaignData& d, double t);

/// A runs.csv column, one value per run (NaN only for a run that diverged).
/// @throws io::InputError if absent, or undefined for a run that did not diverge.
std::vector<double> run_column(const CampaignData& d, const std::string& name);

/// Measurements z_1 .. z_K received up to time t with one every measure_every base steps:
/// K = floor(t / (dt k)) (docs/math.md, "Multi-rate: the lifted system").
double measurements_until(double t, double dt, int measure_every);

}  // namespace cmkf::verification
