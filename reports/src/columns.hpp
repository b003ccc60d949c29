#pragma once
/// @file columns.hpp
/// Every file and column name the report reads from a campaign directory, in one place, so that
/// a renamed column in the campaign writer is a one-line change here. The contract is the one
/// `cmkf campaign` writes (montecarlo module) and `cmkf verify` writes (verification module).
#include <fmt/format.h>
#include <array>

#include <string>
#include <string_view>

namespace cmkf::reports::columns {

// Files, relative to the campaign directory.
inline constexpr std::string_view kCampaignJson = "campaign.json";
inline constexpr std::string_view kEnsembleCsv = "ensemble.csv";
inline constexpr std::string_view kRunsCsv = "runs.csv";
inline constexpr std::string_view kBlocksCsv = "blocks.csv";
inline constexpr std::string_view kEvidenceJson = "evidence.json";
inline constexpr std::string_view kPowerJson = "power/power.json";
inline constexpr std::string_view kRawDir = "raw";
inline constexpr std::string_view kRawPrefix = "run_";  ///< raw/run_NNNN.csv
inline constexpr std::string_view kRawSuffix = ".csv";

inline constexpr std::string_view kCampaignFormat = "cmkf-campaign-1";
inline constexpr std::string_view kEvidenceFormat = "cmkf-evidence-1";

/// State order of the two-axis model, [r_x v_x b_x r_y v_y b_y] (the note, section 1).
inline constexpr std::array<std::string_view, 6> kStates = {"r_x", "v_x", "b_x",
                                                            "r_y", "v_y", "b_y"};
inline constexpr std::array<std::string_view, 2> kAxes = {"x", "y"};
/// Measured components (fixes), in the order of the innovation vector.
inline constexpr std::array<std::string_view, 4> kFixComponents = {"r_x", "v_x", "r_y", "v_y"};
/// runs.csv carries the innovation autocorrelation at lags 1..kMaxLag.
inline constexpr int kMaxLag = 5;
inline constexpr int kStateDim = 6;        ///< n, NEES degrees of freedom
inline constexpr int kMeasurementDim = 4;  ///< m, NIS degrees of freedom

// ensemble.csv
inline constexpr std::string_view kEnsT = "t";
inline constexpr std::string_view kEnsRuns = "runs";
inline constexpr std::string_view kEnsNees = "nees_mean";
inline constexpr std::string_view kEnsNis = "nis_mean";
inline std::string ens_err_mean(std::string_view s) { return fmt::format("err_mean_{}", s); }
inline std::string ens_err_rms(std::string_view s) { return fmt::format("err_rms_{}", s); }
inline std::string ens_sd_mean(std::string_view s) { return fmt::format("sd_mean_{}", s); }
inline std::string ens_nees_comp(std::string_view s) { return fmt::format("nees_comp_mean_{}", s); }
inline std::string ens_sv_mean(std::string_view a) { return fmt::format("Sv_mean_{}", a); }
inline std::string ens_sv_sd(std::string_view a) { return fmt::format("Sv_sd_{}", a); }
inline std::string ens_sv_q05(std::string_view a) { return fmt::format("Sv_q05_{}", a); }
inline std::string ens_sv_q50(std::string_view a) { return fmt::format("Sv_q50_{}", a); }
inline std::string ens_sv_q95(std::string_view a) { return fmt::format("Sv_q95_{}", a); }
inline std::string ens_sv_admissible(std::string_view a) {
  return fmt::format("Sv_admissible_frac_{}", a);
}

// runs.csv
inline constexpr std::string_view kRunsRun = "run";
inline constexpr std::string_view kRunsSeed = "seed";
inline constexpr std::string_view kRunsNees = "nees_avg";
inline constexpr std::string_view kRunsNis = "nis_avg";
/// Innovation autocorrelation of fix component j at lag L.
inline std::string runs_rho(std::string_view j, int lag) {
  return fmt::format("rho_{}_{}", j, lag);
}

// blocks.csv
inline constexpr std::string_view kBlocksRun = "run";
inline constexpr std::string_view kBlocksBlock = "block";
inline constexpr std::string_view kBlocksStart = "t_start";
inline constexpr std::string_view kBlocksEnd = "t_end";
inline constexpr std::string_view kBlocksNees = "nees_avg";
inline constexpr std::string_view kBlocksNis = "nis_avg";

// raw/run_NNNN.csv
inline constexpr std::string_view kRawT = "t";
inline std::string raw_true(std::string_view s) { return fmt::format("true_{}", s); }
inline std::string raw_est(std::string_view s) { return fmt::format("est_{}", s); }
inline std::string raw_sd(std::string_view s) { return fmt::format("sd_{}", s); }
inline std::string raw_sv(std::string_view a) { return fmt::format("Sv_{}", a); }
inline std::string raw_sv_raw(std::string_view a) { return fmt::format("Sv_raw_{}", a); }
inline std::string raw_acc_err(std::string_view a) { return fmt::format("acc_err_{}", a); }
inline constexpr std::string_view kRawNees = "nees";
inline constexpr std::string_view kRawNis = "nis";

}  // namespace cmkf::reports::columns
