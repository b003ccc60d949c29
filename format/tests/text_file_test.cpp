// Reading a user's file whole (text_file.hpp) and its JSON (json_file.hpp), and the checks on
// input and output paths (input_paths.hpp): refusals located at the path, never an unbounded
// read, a blocking open or an exception other than io::InputError.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cmkf/format/input_error.hpp"
#include "cmkf/format/input_paths.hpp"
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

// A reader making several passes refuses what yields its bytes once, by its type and without
// opening it (a FIFO would block in open()); a regular file, a directory and a missing path
// are left to the opener's own messages.
TEST(InputPaths, OnlyARegularFileCanBeReadInSeveralPasses) {
  const fs::path dir = fs::temp_directory_path() / ("cmkf_paths_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "file.csv") << "t\n";
  ASSERT_EQ(::mkfifo((dir / "fifo").c_str(), 0600), 0);
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const std::string pipe_path = "/dev/fd/" + std::to_string(fds[0]);
  for (const std::string& p : {(dir / "fifo").string(), pipe_path, std::string("/dev/null")}) {
    try {
      cmkf::io::require_regular_file(p, "estimate");
      ADD_FAILURE() << "accepted " << p;
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), p);
      EXPECT_EQ(e.line(), 0);
      EXPECT_EQ(e.reason(),
                "not a regular file (a pipe or FIFO cannot be read in the several passes "
                "estimate makes; write it to a file first)");
    }
  }
  ::close(fds[0]);
  ::close(fds[1]);
  for (const fs::path& p : {dir / "file.csv", dir, dir / "missing.csv"})
    EXPECT_NO_THROW(cmkf::io::require_regular_file(p.string(), "estimate")) << p;
  fs::remove_all(dir);
}

// `cmkf merge` and `cmkf compare` write beside their inputs, never into one: an output equal
// to an input (however spelt) or inside one is refused; an input inside the output (a
// multi-estimator campaign compares OUT/<estimator> into OUT) is not.
TEST(InputPaths, AnOutputFolderIsNeitherAnInputNorInsideOne) {
  const fs::path dir = fs::temp_directory_path() / ("cmkf_out_" + std::to_string(::getpid()));
  fs::create_directories(dir / "camp");
  fs::create_directories(dir / "other");
  fs::create_symlink(dir / "camp", dir / "link");
  const std::vector<std::string> inputs{(dir / "camp").string(), (dir / "other").string()};
  const auto refused = [&](const fs::path& out, const std::string& fragment) {
    try {
      cmkf::io::refuse_output_in_inputs(out.string(), inputs);
      ADD_FAILURE() << "accepted --out " << out;
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), "<command line>");
      EXPECT_EQ(e.line(), 0);
      EXPECT_NE(e.reason().find(fragment), std::string::npos) << e.what();
    }
  };
  refused(dir / "camp", "is one of the inputs");
  refused(dir / "other" / "", "is one of the inputs");
  refused(dir / "other" / "x" / "..", "is one of the inputs");
  refused(dir / "link", "is one of the inputs");
  refused(dir / "camp" / "cmp", "is inside the input");
  refused(dir / "link" / "a" / "b", "is inside the input");
  EXPECT_NO_THROW(cmkf::io::refuse_output_in_inputs((dir / "cmp").string(), inputs));
  EXPECT_NO_THROW(cmkf::io::refuse_output_in_inputs((dir / "campaign").string(), inputs));
  EXPECT_NO_THROW(cmkf::io::refuse_output_in_inputs(
      dir.string(), {(dir / "camp").string(), (dir / "other").string()}));
  fs::remove_all(dir);
}

}  // namespace
