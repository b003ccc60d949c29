#pragma once
/// @file file_records.hpp
/// Integrity records of a campaign directory's data files (`campaign.json` "files"): for each
/// file its path relative to the directory, its size in bytes, its number of lines and its
/// SHA-256. The campaign writer records them once the files are in place; every reader checks
/// them before it reads a byte of data, so that a missing, cut or altered file is a located
/// input error and never data a verdict could rest on (docs/architecture.md, "Integrity").
#include <cstdint>
#include <filesystem>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "cmkf/format/sha256.hpp"

namespace cmkf::io {

struct FileRecord {
  std::string name;          ///< relative to the campaign directory, '/'-separated
  std::uintmax_t bytes = 0;  ///< size
  std::uintmax_t lines = 0;  ///< number of '\n'
  std::string sha256;        ///< 64 lowercase hex digits
};

/// The record of DIR/name as it is on disk now.
/// @throws InputError located at DIR/name if the file cannot be read.
FileRecord record_file(const std::filesystem::path& dir, const std::string& name);

/// The record of a file's bytes taken piece by piece (record_file reads them back through it;
/// RecordedWriter takes them as they are written).
class FileRecorder {
 public:
  explicit FileRecorder(std::string name);
  void add(std::string_view bytes);
  /// The record of everything added. Call once.
  FileRecord finish();

 private:
  FileRecord record_;
  Sha256 hash_;
};

/// A text file written through this writer keeps its record (size, lines, SHA-256) as it is
/// written: what record_file would measure of it once on disk, for the folder's JSON to list
/// before the folder is committed.
class RecordedWriter {
 public:
  RecordedWriter(std::ostream& out, std::string name) : out_(out), record_(std::move(name)) {}
  RecordedWriter& write(std::string_view text);
  /// The record of everything written. Call once, at the end.
  FileRecord record() { return record_.finish(); }

 private:
  std::ostream& out_;
  FileRecorder record_;
};

/// {"name", "bytes", "lines", "sha256"} per file, in the given order.
nlohmann::json file_records_json(const std::vector<FileRecord>& records);

/// The records of a campaign.json document (its "files" array), validated in shape.
/// @throws InputError located at `where` (campaign.json's display name) if "files" is missing,
///         not an array of records, or names a path outside the directory.
std::vector<FileRecord> file_records_from_json(const nlohmann::json& campaign,
                                               const std::string& where);

/// The data files now in DIR, as names relative to it: ensemble.csv, runs.csv and blocks.csv
/// where present, then raw/*.csv in name order.
std::vector<std::string> data_files_present(const std::filesystem::path& dir);

/// Checks `records` against the files in DIR: each must exist with the recorded size, lines
/// and SHA-256. `where` is the file that holds the records (named in messages) and `what` says
/// what a difference means.
/// @throws InputError located at DIR/NAME (line 0) naming what differs.
void check_records(const std::filesystem::path& dir, const std::vector<FileRecord>& records,
                   const std::string& where, std::string_view what);

/// The tie of DIR/run.json (the execution's record) to the folder's root file `root`
/// (campaign.json, estimate.json): run.json's string `key` must be `root_sha256`, the SHA-256 of
/// `root` as it is now, so that an edit of the root file (which holds every other record) is
/// refused.
/// @throws InputError located at run.json's line of `key` if it is missing or differs, or
///         `DIR/run.json:0:` if run.json cannot be read.
void check_run_tie(const std::filesystem::path& dir, std::string_view key, std::string_view root,
                   const std::string& root_sha256);

/// Checks every file record of `campaign` (the parsed campaign.json of DIR) against the files
/// in DIR: each must exist with the recorded size and SHA-256, and every data file present
/// (data_files_present) must be recorded, so that no reader can pick up a file the campaign
/// did not write.
/// @throws InputError located at DIR/NAME (line 0) naming what differs.
void check_file_records(const std::filesystem::path& dir, const nlohmann::json& campaign,
                        const std::string& where);

/// Rewrites DIR/campaign.json with the records of data_files_present(DIR), and ties DIR/run.json
/// to the new bytes (writing one without host, times or throughput when there is none). For
/// tools that build a campaign folder other than through
/// `cmkf campaign` (tests, converters); the campaign writer records its own list.
/// @throws InputError if campaign.json (or run.json) cannot be read or parsed.
void seal_campaign_files(const std::filesystem::path& dir);

}  // namespace cmkf::io
