#pragma once
// The campaign directory on disk: atomic writes, the process lock, the checkpoint files of
// DIR/.chunks/ and the refusal to overwrite a campaign (campaign.hpp, "Exactness").
#include <cstdint>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "campaign_engine.hpp"

namespace cmkf::mc::detail {

/// DIR/.chunks: chunk_NNNNNN.bin checkpoints, config.json and the lock.
inline constexpr std::string_view kChunksDir = ".chunks";

std::string chunk_name(std::int64_t i);

/// @throws io::InputError naming the file if it cannot be read (or is not JSON).
std::string read_file(const std::filesystem::path& p);
/// A campaign folder's JSON file (campaign.json, .chunks/config.json): an object, or an
/// io::InputError naming the file.
nlohmann::json read_json(const std::filesystem::path& p);
/// j[key], a string. @throws io::InputError naming p if it is absent or not a string.
std::string required_text(const nlohmann::json& j, const char* key, const std::filesystem::path& p);

/// Writes `data` to `target` atomically: a temporary name in the same directory, then rename.
void write_atomic(const std::filesystem::path& target, const std::string& data);

/// The first place where two configurations differ, as "key: A vs B" (for two fingerprints
/// that differ: with equal configurations, it says that another version wrote them).
std::string first_difference(const nlohmann::json& a, const nlohmann::json& b);

/// Exclusive lock on DIR/.chunks/lock for the process's lifetime (released by the kernel even
/// after kill -9), so that two processes never write one campaign.
class DirLock {
 public:
  /// @throws io::InputError if the directory is in use by another process.
  explicit DirLock(const std::filesystem::path& file);
  ~DirLock();
  DirLock(const DirLock&) = delete;
  DirLock& operator=(const DirLock&) = delete;

 private:
  int fd_ = -1;
};

/// Chunk files in a .chunks directory, by index.
std::map<std::int64_t, std::filesystem::path> list_chunks(const std::filesystem::path& dir);

/// Header check of an existing chunk file (the full checksum is verified when it is folded).
void check_chunk_header(const std::filesystem::path& p, const Plan& plan, std::int64_t index);

/// @throws io::InputError if `dir` already holds (part of) a campaign.
void check_no_campaign(const std::filesystem::path& dir);

}  // namespace cmkf::mc::detail
