#pragma once
// Helpers shared by the `cmkf verify` tests (verify_tests): readers of the files a user writes
// (requirements, power results) must refuse a malformed one with a located io::InputError.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "cmkf/format/input_error.hpp"

namespace cmkf::verification::testing {

/// Writes `text` to `path` and expects `read(path)` to throw an io::InputError whose message
/// contains `where` ("file:line: what").
template <class Read>
void expect_read_error(const std::filesystem::path& path, const std::string& text,
                       const std::string& where, Read read) {
  std::ofstream(path) << text;
  try {
    read(path.string());
    ADD_FAILURE() << text;
  } catch (const io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(where), std::string::npos) << e.what();
  }
}

}  // namespace cmkf::verification::testing
