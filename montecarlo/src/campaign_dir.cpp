// The campaign directory on disk: atomic writes, the process lock, the checkpoint files of
// .chunks/ and the refusal to overwrite a campaign.
#include "campaign_dir.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "cmkf/format/campaign_format.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/format/json_file.hpp"
#include "cmkf/format/text_file.hpp"

namespace cmkf::mc::detail {

namespace fs = std::filesystem;

std::string chunk_name(std::int64_t i) { return fmt::format("chunk_{:06d}.bin", i); }

std::string read_file(const fs::path& p) { return io::read_text_file(p.string()); }

nlohmann::json read_json(const fs::path& p) {
  const nlohmann::json j = io::parse_json_text(read_file(p), p.string());
  if (!j.is_object())
    throw io::InputError(p.string(), 0,
                         fmt::format("expected a JSON object, got {}", j.type_name()));
  return j;
}

std::string required_text(const nlohmann::json& j, const char* key, const fs::path& p) {
  const auto it = j.find(key);
  if (it == j.end()) throw io::InputError(p.string(), 0, fmt::format("\"{}\" is missing", key));
  if (!it->is_string())
    throw io::InputError(p.string(), 0,
                         fmt::format("\"{}\" must be a string, got {}", key, it->type_name()));
  return it->get<std::string>();
}

// Writes `data` to `target` atomically: a temporary name in the same directory, then rename.
void write_atomic(const fs::path& target, const std::string& data) {
  const fs::path tmp =
      target.parent_path() / fmt::format(".{}.tmp-{}-{}", target.filename().string(), ::getpid(),
                                         std::hash<std::thread::id>{}(std::this_thread::get_id()));
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw io::InputError(tmp.string(), 0, "cannot open file for writing");
    out.write(data.data(), static_cast<std::streamsize>(data.size()));
    out.flush();
    if (!out) {
      out.close();
      std::error_code ec;
      fs::remove(tmp, ec);
      throw io::InputError(tmp.string(), 0, "write failed");
    }
  }
  std::error_code ec;
  fs::rename(tmp, target, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw io::InputError(target.string(), 0, "cannot move file into place: " + ec.message());
  }
}

// The first place where two configurations differ, as "key: A vs B".
std::string first_difference(const nlohmann::json& a, const nlohmann::json& b) {
  const nlohmann::json patch = nlohmann::json::diff(a, b);
  // Called where two fingerprints differ: with the same configuration recorded, what differs
  // is the version of cmkf that wrote them.
  if (patch.empty()) return "the same configuration, written by another version of cmkf";
  nlohmann::json::json_pointer ptr(patch[0].value("path", std::string()));
  // An element appended to an array has the path ".../-", present in neither document:
  // compare the arrays themselves.
  if (!a.contains(ptr) && !b.contains(ptr) && !ptr.empty()) ptr = ptr.parent_pointer();
  const auto shown = [&](const nlohmann::json& j) {
    if (!j.contains(ptr)) return std::string("(absent)");
    std::string d = j[ptr].dump();
    constexpr std::size_t kMax = 160;  // one readable line
    if (d.size() > kMax) d = d.substr(0, kMax) + "...";
    return d;
  };
  const std::string va = shown(a);
  const std::string vb = shown(b);
  std::string key = ptr.to_string();
  for (auto& ch : key)
    if (ch == '/') ch = '.';
  if (!key.empty() && key[0] == '.') key.erase(0, 1);
  return fmt::format("{}: {} vs {}", key, va, vb);
}

// Chunk files in a .chunks directory, by index.
std::map<std::int64_t, fs::path> list_chunks(const fs::path& dir) {
  std::map<std::int64_t, fs::path> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string n = e.path().filename().string();
    if (n.size() == 16 && n.rfind("chunk_", 0) == 0 && n.substr(12) == ".bin" &&
        n.substr(6, 6).find_first_not_of("0123456789") == std::string::npos)
      out.emplace(std::stoll(n.substr(6, 6)), e.path());
  }
  return out;
}

// Header check of an existing chunk file (the full checksum is verified when it is folded).
void check_chunk_header(const fs::path& p, const Plan& plan, std::int64_t index) {
  std::ifstream in(p, std::ios::binary);
  char head[36] = {};
  in.read(head, sizeof head);
  std::uint64_t hash = 0;
  std::int64_t idx = -1;
  std::memcpy(&hash, head + 12, sizeof hash);
  std::memcpy(&idx, head + 20, sizeof idx);
  if (!in || std::memcmp(head, "CMKFCHNK", 8) != 0)
    throw io::InputError(p.string(), 0,
                     "corrupt campaign checkpoint; delete it and rerun with --resume");
  if (hash != plan.fingerprint_hash || idx != index)
    throw io::InputError(p.string(), 0, "campaign checkpoint belongs to a different configuration");
}

void check_no_campaign(const fs::path& dir) {
  static constexpr std::string_view kOutputNames[] = {
      io::files::kCampaignJson, io::files::kEnsembleCsv, io::files::kRunsCsv,
      io::files::kBlocksCsv,    io::files::kRawDir,      kChunksDir};
  for (const std::string_view n : kOutputNames) {
    std::error_code ec;
    if (fs::exists(dir / n, ec))
      throw io::InputError(dir.string(), 0,
                       fmt::format("already holds a campaign (found {}); pass --resume to "
                                   "continue it, or choose another --out",
                                   n));
  }
}

DirLock::DirLock(const fs::path& file) {
  fd_ = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw io::InputError(file.string(), 0, "cannot create the campaign lock file");
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd_);
    fd_ = -1;
    throw io::InputError(file.parent_path().parent_path().string(), 0,
                         fmt::format("the campaign directory is in use by another cmkf process "
                                     "(it holds the lock {})",
                                     file.string()));
  }
}

DirLock::~DirLock() {
  if (fd_ >= 0) ::close(fd_);
}

}  // namespace cmkf::mc::detail
