#pragma once
// Shared by the campaign tests (seed scenario and model files): a scratch directory, a file's
// bytes, and the byte-identity of two campaigns' data files.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "cmkf/format/file_records.hpp"

namespace cmkf::mc::testing {

/// A fresh directory under the system's temporary directory, removed at scope exit.
class TempDir {
 public:
  TempDir(const std::string& prefix, const std::string& name)
      : path_(std::filesystem::temp_directory_path() /
              (prefix + name + "_" + std::to_string(::getpid()))) {
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::filesystem::path operator/(const std::string& s) const { return path_ / s; }

 private:
  std::filesystem::path path_;
};

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// The same data files (ensemble, runs, blocks and `raw_runs` raw files) with the same bytes.
inline void expect_same_outputs(const std::filesystem::path& a, const std::filesystem::path& b,
                                std::size_t raw_runs) {
  const auto files = cmkf::io::data_files_present(a);
  ASSERT_EQ(files, cmkf::io::data_files_present(b)) << a << " vs " << b;
  ASSERT_EQ(files.size(), 3 + raw_runs) << a;
  for (const auto& f : files)
    EXPECT_TRUE(slurp(a / f) == slurp(b / f)) << f << " differs between " << a << " and " << b;
  // campaign.json is deterministic too (what differs per execution is in run.json): the same
  // configuration gives the same bytes whatever the threads, shards, merge or resume.
  EXPECT_EQ(slurp(a / "campaign.json"), slurp(b / "campaign.json"))
      << "campaign.json differs between " << a << " and " << b;
  EXPECT_NE(slurp(a / "run.json"), "") << a;
}

}  // namespace cmkf::mc::testing
