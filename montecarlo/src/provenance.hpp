#pragma once
// Provenance recorded in campaign.json: build (git commit and dirty flag, compiler, flags,
// dependency versions; generated at build time) and run (host, UTC times, command line).
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace cmkf::mc::detail {

/// git_commit, git_dirty, compiler, flags, build_type, dependencies.
nlohmann::json build_provenance();
/// Current UTC time, ISO-8601 with seconds: 2026-12-13T11:25:00Z.
std::string utc_now();
std::string host_name();
/// argv as one line a POSIX shell reads back to the same words.
std::string shell_join(const std::vector<std::string>& argv);

}  // namespace cmkf::mc::detail
