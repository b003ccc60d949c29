#pragma once
/// @file estimate_format.hpp
/// The folder `cmkf estimate` writes and `cmkf verify` / `cmkf report` read (docs/cli.md, "The
/// CLI"): estimate.json (format kEstimateFormat, with the records of its data files, as
/// campaign.json has: file_records.hpp), history.csv (one row per fix: the estimate, state and
/// its sd, NIS) and innovations.csv (one row per fix after the first: the NIS, the normalised
/// innovations w = L^-1 nu with S = L L^T, the innovations nu and their sd sqrt(S_jj), and
/// whether the innovation gate edited the fix).
#include <cstdint>
#include <filesystem>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

#include "cmkf/format/file_records.hpp"

namespace cmkf::io {

/// Format tag of estimate.json (3: covariance matching recorded as "cm", estimator_name.hpp).
inline constexpr std::string_view kEstimateFormat = "cmkf-estimate-3";
/// The previous format, still read: format 3 but for covariance matching's old name "seed" in
/// "estimator", which its readers (`cmkf verify`, `cmkf report`) read as "cm".
inline constexpr std::string_view kEstimateFormatOldEstimatorName = "cmkf-estimate-2";

/// Format tag of estimate.json for a model file's recording (docs/model-files.md, "Recordings"):
/// the model's parameters by name (`parameters`, `theta`, `theta_sd`, ...) instead of the seed's
/// S_v, and innovations.csv with the cells of components not measured empty.
inline constexpr std::string_view kModelEstimateFormat = "cmkf-model-estimate-1";
/// Format tag of simulation.json of `cmkf simulate --scenario MODEL.toml`.
inline constexpr std::string_view kModelSimulationFormat = "cmkf-model-simulation-1";

namespace files {
inline constexpr std::string_view kEstimateJson = "estimate.json";
inline constexpr std::string_view kHistoryCsv = "history.csv";
inline constexpr std::string_view kInnovationsCsv = "innovations.csv";
}  // namespace files

/// Format tag of an estimate folder's run.json: the execution's record (host, times, command),
/// tied to estimate.json by that file's SHA-256 (`estimate_json_sha256`), as a campaign's
/// run.json is tied to its campaign.json.
inline constexpr std::string_view kEstimateRunFormat = "cmkf-estimate-run-1";

/// Whether DIR is a recording's estimate folder (estimate.json and no campaign.json) rather
/// than a campaign directory.
bool is_estimate_folder(const std::filesystem::path& dir);

/// innovations.csv's columns for the measurement components `measurements`:
/// t, nis, then w_<j> for each j, nu_<j> for each j, nu_sd_<j> for each j, then edited (1 for
/// a fix the innovation gate edited: its innovation is the prediction's, and it was not used).
std::vector<std::string> innovations_header(const std::vector<std::string>& measurements);

}  // namespace cmkf::io
