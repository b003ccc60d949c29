#include "cmkf/format/file_records.hpp"

#include <algorithm>
#include <array>
#include <fstream>
#include <nlohmann/json.hpp>
#include <system_error>
#include <utility>

#include "cmkf/format/campaign_format.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/format/json_file.hpp"
#include "cmkf/format/sha256.hpp"
#include "cmkf/format/text_file.hpp"

namespace cmkf::io {

namespace fs = std::filesystem;

namespace {

std::string display(const fs::path& dir, const std::string& name) {
  return (dir / fs::path(name)).generic_string();
}

// A recorded name must stay inside the directory: relative, no "..", not empty.
bool safe_name(const std::string& name) {
  if (name.empty() || name.front() == '/' || name.find('\\') != std::string::npos) return false;
  for (const auto& part : fs::path(name)) {
    if (part == ".." || part == "." || part.empty()) return false;
  }
  return true;
}

}  // namespace

FileRecord record_file(const fs::path& dir, const std::string& name) {
  const fs::path path = dir / fs::path(name);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(display(dir, name), 0, "cannot read the file");
  FileRecorder r(name);
  std::array<char, 1 << 16> buf{};
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    const auto got = static_cast<std::size_t>(in.gcount());
    if (got == 0) break;
    r.add(std::string_view(buf.data(), got));
  }
  if (in.bad()) throw InputError(display(dir, name), 0, "read error");
  return r.finish();
}

FileRecorder::FileRecorder(std::string name) { record_.name = std::move(name); }

void FileRecorder::add(std::string_view bytes) {
  hash_.update(bytes);
  record_.bytes += bytes.size();
  record_.lines += static_cast<std::uintmax_t>(std::count(bytes.begin(), bytes.end(), '\n'));
}

FileRecord FileRecorder::finish() {
  record_.sha256 = hash_.hex_digest();
  return std::move(record_);
}

RecordedWriter& RecordedWriter::write(std::string_view text) {
  out_.write(text.data(), static_cast<std::streamsize>(text.size()));
  record_.add(text);
  return *this;
}

nlohmann::json file_records_json(const std::vector<FileRecord>& records) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& r : records)
    a.push_back({{"name", r.name}, {"bytes", r.bytes}, {"lines", r.lines}, {"sha256", r.sha256}});
  return a;
}

std::vector<FileRecord> file_records_from_json(const nlohmann::json& campaign,
                                               const std::string& where) {
  if (!campaign.is_object() || !campaign.contains("files"))
    throw InputError(where, 0, "no \"files\" records: the data files cannot be checked");
  const nlohmann::json& files = campaign.at("files");
  if (!files.is_array() || files.empty())
    throw InputError(where, 0, "\"files\" must be a non-empty array of file records");
  std::vector<FileRecord> out;
  for (std::size_t i = 0; i < files.size(); ++i) {
    const nlohmann::json& f = files[i];
    const auto bad = [&](const std::string& what) {
      return InputError(where, 0, fmt::format("files[{}]: {}", i, what));
    };
    if (!f.is_object() || f.size() != 4) throw bad("must be {name, bytes, lines, sha256}");
    for (const char* key : {"name", "bytes", "lines", "sha256"})
      if (!f.contains(key)) throw bad(fmt::format("\"{}\" is missing", key));
    if (!f["name"].is_string() || !safe_name(f["name"].get<std::string>()))
      throw bad("\"name\" must be a path inside the campaign directory");
    if (!f["bytes"].is_number_unsigned() || !f["lines"].is_number_unsigned())
      throw bad("\"bytes\" and \"lines\" must be non-negative integers");
    const auto& h = f["sha256"];
    if (!h.is_string() || h.get<std::string>().size() != 64 ||
        h.get<std::string>().find_first_not_of("0123456789abcdef") != std::string::npos)
      throw bad("\"sha256\" must be 64 lowercase hex digits");
    out.push_back({f["name"].get<std::string>(), f["bytes"].get<std::uintmax_t>(),
                   f["lines"].get<std::uintmax_t>(), h.get<std::string>()});
  }
  return out;
}

void check_records(const fs::path& dir, const std::vector<FileRecord>& records,
                   const std::string& where, std::string_view what) {
  // The file that holds the records, as messages name it (campaign.json, estimate.json,
  // evidence.json).
  const std::string holder = fs::path(where).filename().string();
  for (const FileRecord& want : records) {
    const fs::path path = dir / fs::path(want.name);
    std::error_code ec;
    if (!fs::is_regular_file(path, ec))
      throw InputError(
          display(dir, want.name), 0,
          fmt::format("missing: {} records this data file (bytes {})", holder, want.bytes));
    const std::uintmax_t size = fs::file_size(path, ec);
    if (ec || size != want.bytes)
      throw InputError(
          display(dir, want.name), 0,
          fmt::format("{} bytes, {} records {}: {}", ec ? 0 : size, holder, want.bytes, what));
    const FileRecord got = record_file(dir, want.name);
    if (got.sha256 != want.sha256 || got.lines != want.lines)
      throw InputError(display(dir, want.name), 0,
                       fmt::format("SHA-256 {} does not match {}'s {}: {}", got.sha256, holder,
                                   want.sha256, what));
  }
}

void check_file_records(const fs::path& dir, const nlohmann::json& campaign,
                        const std::string& where) {
  const std::vector<FileRecord> records = file_records_from_json(campaign, where);
  const std::string holder = fs::path(where).filename().string();
  for (const std::string& name : data_files_present(dir))
    if (std::none_of(records.begin(), records.end(),
                     [&](const FileRecord& r) { return r.name == name; }))
      throw InputError(display(dir, name), 0,
                       fmt::format("not recorded in {}: the command that wrote this folder did "
                                   "not write this data file",
                                   holder));
  check_records(dir, records, where,
                holder == files::kCampaignJson
                    ? "the file was cut or altered after the campaign wrote it"
                    : "the file was cut or altered after cmkf estimate wrote it");
}

void check_run_tie(const fs::path& dir, std::string_view key, std::string_view root,
                   const std::string& root_sha256) {
  const fs::path path = dir / files::kRunJson;
  const std::string text = read_text_file(path.string());
  const nlohmann::json run = parse_json_text(text, path.string());
  const std::string quoted = fmt::format("\"{}\"", key);
  // The line of the key, for the message (1 when the key is absent).
  const std::size_t at = text.find(quoted);
  const auto line = static_cast<std::size_t>(
      1 + std::count(text.begin(),
                     text.begin() + static_cast<std::ptrdiff_t>(at == std::string::npos ? 0 : at),
                     '\n'));
  if (!run.is_object() || !run.contains(key) || !run.at(std::string(key)).is_string())
    throw InputError(
        path.string(), line,
        fmt::format("no {} record: run.json ties the folder's {} by its SHA-256", quoted, root));
  const std::string tie = run.at(std::string(key)).get<std::string>();
  if (tie != root_sha256)
    throw InputError(path.string(), line,
                     fmt::format("this run.json belongs to another {} (it records SHA-256 {}, {} "
                                 "has {}): {} was altered after it was written",
                                 root, tie, root, root_sha256, root));
}

std::vector<std::string> data_files_present(const fs::path& dir) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto name : {files::kEnsembleCsv, files::kRunsCsv, files::kBlocksCsv})
    if (fs::is_regular_file(dir / name, ec)) names.emplace_back(name);
  std::vector<std::string> raw;
  if (fs::is_directory(dir / files::kRawDir, ec))
    for (const auto& e : fs::directory_iterator(dir / files::kRawDir, ec))
      if (e.path().extension() == ".csv")
        raw.push_back(std::string(files::kRawDir) + "/" + e.path().filename().string());
  std::sort(raw.begin(), raw.end());
  names.insert(names.end(), raw.begin(), raw.end());
  return names;
}

namespace {

void write_whole(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  if (!out) throw InputError(path.string(), 0, "cannot write the file");
}

}  // namespace

void seal_campaign_files(const fs::path& dir) {
  const fs::path json_path = dir / files::kCampaignJson;
  nlohmann::json j = read_json_file(json_path.string());
  std::vector<FileRecord> records;
  for (const std::string& name : data_files_present(dir)) records.push_back(record_file(dir, name));
  j["files"] = file_records_json(records);
  const std::string text = j.dump(2) + "\n";
  write_whole(json_path, text);
  const fs::path run_path = dir / files::kRunJson;
  // A folder built without an execution gets the record of one, as readers require it.
  nlohmann::json run = {{"format", kRunFormat},
                        {"host", ""},
                        {"start_time", nullptr},
                        {"end_time", nullptr},
                        {"command", "io::seal_campaign_files"}};
  if (fs::exists(run_path)) {
    run = read_json_file(run_path.string());
    if (!run.is_object()) throw InputError(run_path.string(), 0, "expected a JSON object");
  }
  run["campaign_json_sha256"] = sha256_hex(text);
  write_whole(run_path, run.dump(2) + "\n");
}

}  // namespace cmkf::io
