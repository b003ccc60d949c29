#include "provenance.hpp"

#include <unistd.h>

#include <ctime>
#include <nlohmann/json.hpp>

#include "cmkf_build_config.hpp"
#include "cmkf_git_info.hpp"

namespace cmkf::mc::detail {

nlohmann::json build_provenance() {
  return {{"git_commit", CMKF_GIT_COMMIT},
          {"git_dirty", CMKF_GIT_DIRTY},
          {"compiler", CMKF_COMPILER},
          {"flags", CMKF_CXX_FLAGS},
          {"build_type", CMKF_BUILD_TYPE},
          {"dependencies",
           {{"Eigen", CMKF_DEP_EIGEN},
            {"Boost", CMKF_DEP_BOOST},
            {"fmt", CMKF_DEP_FMT},
            {"toml++", CMKF_DEP_TOMLPP},
            {"nlohmann_json", CMKF_DEP_JSON},
            {"CLI11", CMKF_DEP_CLI11},
            {"Random123", CMKF_DEP_RANDOM123},
            {"SuiteSparse", CMKF_DEP_SUITESPARSE},
            {"MPI", CMKF_DEP_MPI}}}};
}

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

std::string host_name() {
  char buf[256] = {};
  if (::gethostname(buf, sizeof buf - 1) != 0) return "unknown";
  return buf;
}

std::string shell_join(const std::vector<std::string>& argv) {
  std::string out;
  for (const auto& a : argv) {
    if (!out.empty()) out += ' ';
    const bool plain = !a.empty() && a.find_first_not_of(
                                         "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMN"
                                         "OPQRSTUVWXYZ0123456789_-+=/.,:@%") == std::string::npos;
    if (plain) {
      out += a;
      continue;
    }
    out += '\'';
    for (char c : a) {
      if (c == '\'') {
        out += "'\\''";
      } else {
        out += c;
      }
    }
    out += '\'';
  }
  return out;
}

}  // namespace cmkf::mc::detail
