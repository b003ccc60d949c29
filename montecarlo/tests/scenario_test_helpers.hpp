#pragma once
// Shared by the scenario and [campaign] tests: parses TOML text (source "case.toml") with --set
// overlays and expects one io::InputError line starting "WHERE: " and containing `fragment`.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "cmkf/format/input_error.hpp"
#include "cmkf/montecarlo/scenario.hpp"

namespace cmkf::mc::testing {

inline void expect_input_error(const std::string& toml, const std::vector<std::string>& sets,
                               const std::string& where, const std::string& fragment) {
  try {
    (void)parse_scenario(toml, "case.toml", sets);
    FAIL() << "accepted; expected error at " << where << " containing '" << fragment << "'";
  } catch (const io::InputError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind(where + ": ", 0), 0u) << what;
    EXPECT_NE(what.find(fragment), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << "multi-line message: " << what;
  }
}

// One located error: the TOML text, the --set overlays, "WHERE" and the fragment.
struct InputErrorCase {
  std::string toml;
  std::vector<std::string> sets;
  std::string where;
  std::string fragment;
};

// A located error in case.toml itself (no --set): the TOML text, its line, the fragment.
struct FileErrorCase {
  std::string toml;
  int line;
  std::string fragment;
};

// expect_input_error for each case, at "case.toml:LINE", in order.
inline void expect_file_errors(const std::vector<FileErrorCase>& cases) {
  for (const auto& c : cases) {
    const std::string where = "case.toml:" + std::to_string(c.line);
    SCOPED_TRACE(where + ": " + c.fragment);
    expect_input_error(c.toml, {}, where, c.fragment);
  }
}

// expect_input_error for each case, in order.
inline void expect_input_errors(const std::vector<InputErrorCase>& cases) {
  for (const auto& c : cases) {
    SCOPED_TRACE(c.where + ": " + c.fragment);
    expect_input_error(c.toml, c.sets, c.where, c.fragment);
  }
}

}  // namespace cmkf::mc::testing
