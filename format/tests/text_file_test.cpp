// Reading a user's file whole (text_file.hpp) and its JSON (json_file.hpp): refusals located
// at the path, never an unbounded read or an exception other than io::InputError.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "cmkf/format/input_error.hpp"
#include "cmkf/format/json_file.hpp"
#include "cmkf/format/text_file.hpp"

namespace {

namespace fs = std::filesystem;
using cmkf::io::InputError;

TEST(TextFile, ReadsTheBytesAsTheyAre) {
  const fs::path p = fs::temp_directory_path() / ("cmkf_text_" + std::to_string(::getpid()));
  std::string bytes = "a,b\r\n1,2\n";
  bytes.push_back('\0');
  bytes += "tail";
  std::ofstream(p, std::ios::binary) << bytes;
  EXPECT_EQ(cmkf::io::read_text_file(p.string()), bytes);
  fs::remove(p);
}

TEST(TextFile, AFileAboveTheSizeBoundIsRefusedBeforeItIsRead) {
  const fs::path p = fs::temp_directory_path() / ("cmkf_size_" + std::to_string(::getpid()));
  std::ofstream(p, std::ios::binary) << std::string(2000, 'x');
  EXPECT_NO_THROW(cmkf::io::check_file_size(p.string(), 2000));
  try {
    cmkf::io::check_file_size(p.string(), 1999);
    FAIL() << "accepted 2000 bytes against a bound of 1999";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), p.string());
    EXPECT_EQ(e.line(), 0);
    EXPECT_NE(e.reason().find("larger than 1999 bytes"), std::string::npos) << e.what();
  }
  fs::remove(p);
}

TEST(TextFile, AnEndlessDeviceIsRefusedAtTheBound) {
  // /dev/zero never ends: a model file's `input.file` or a --scenario could name it.
  try {
    (void)cmkf::io::read_text_file("/dev/zero", std::size_t{1} << 20);
    FAIL() << "read /dev/zero to the end";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "/dev/zero");
    EXPECT_EQ(e.line(), 0);
    EXPECT_NE(e.reason().find("larger than 1048576 bytes"), std::string::npos) << e.what();
  }
}

TEST(TextFile, DirectoryAndMissingFileAreRefusedAtTheirPath) {
  EXPECT_THROW((void)cmkf::io::read_text_file(fs::temp_directory_path().string()), InputError);
  EXPECT_THROW((void)cmkf::io::read_text_file("/nonexistent/cmkf.toml"), InputError);
}

TEST(JsonText, SyntaxErrorsAreLocatedAtTheirLine) {
  try {
    (void)cmkf::io::parse_json_text("{\n\"a\": 1,\n\"b\": }\n", "x.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "x.json");
    EXPECT_EQ(e.line(), 3);
  }
}

TEST(JsonText, ANumberBeyondDoubleIsAnInputErrorNotAnInternalOne) {
  // nlohmann::json refuses 1e999 with out_of_range, not parse_error.
  try {
    (void)cmkf::io::parse_json_text("{\"runs\": 1e999}", "campaign.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "campaign.json");
    EXPECT_EQ(e.line(), 0);
  }
}

}  // namespace
