#pragma once
/// @file test_dirs.hpp
/// The reports tests' scratch folders.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string_view>

namespace cmkf::reports::testing {

/// `<temp>/<prefix>_<test name>_<pid>`, removed if it exists: one per test and process, as the
/// tests may run in parallel processes.
inline std::filesystem::path fresh_test_dir(std::string_view prefix) {
  const std::filesystem::path p =
      std::filesystem::temp_directory_path() /
      fmt::format("{}_{}_{}", prefix,
                  ::testing::UnitTest::GetInstance()->current_test_info()->name(),
                  static_cast<long>(::getpid()));
  std::filesystem::remove_all(p);
  return p;
}

}  // namespace cmkf::reports::testing
