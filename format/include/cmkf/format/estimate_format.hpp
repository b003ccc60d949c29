#pragma once
/// @file estimate_format.hpp
/// The folder `cmkf estimate` writes and `cmkf verify` / `cmkf report` read (README, "The
/// CLI"): estimate.json (format kEstimateFormat, with the records of its data files, as
/// campaign.json has: file_records.hpp), history.csv (one row per fix: the estimate, state and
/// its sd, NIS) and innovations.csv (one row per fix after the first: the NIS, the normalised
/// innovations w = L^-1 nu with S = L L^T, the innovations nu and their sd sqrt(S_jj), and
/// whether the innovation gate edited the fix).
#include <cstdint>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

#include "cmkf/format/file_records.hpp"
#include "cmkf/format/sha256.hpp"

namespace cmkf::io {

inline constexpr std::string_view kEstimateFormat = "cmkf-estimate-2";

namespace files {
inline constexpr std::string_view kEstimateJson = "estimate.json";
inline constexpr std::string_view kHistoryCsv = "history.csv";
inline constexpr std::string_view kInnovationsCsv = "innovations.csv";
}  // namespace files

/// innovations.csv's columns for the measurement components `measurements`:
/// t, nis, then w_<j> for each j, nu_<j> for each j, nu_sd_<j> for each j, then edited (1 for
/// a fix the innovation gate edited: its innovation is the prediction's, and it was not used).
std::vector<std::string> innovations_header(const std::vector<std::string>& measurements);

/// A text file written through this writer keeps its record (size, lines, SHA-256) as it is
/// written, for the folder's JSON to list (file_records.hpp) before the folder is committed.
class RecordedWriter {
 public:
  RecordedWriter(std::ostream& out, std::string name) : out_(out) {
    record_.name = std::move(name);
  }
  RecordedWriter& write(std::string_view text);
  /// The record of everything written. Call once, at the end.
  FileRecord record();

 private:
  std::ostream& out_;
  Sha256 hash_;
  FileRecord record_;
};

}  // namespace cmkf::io
