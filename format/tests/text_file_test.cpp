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

// `read` is refused with an io::InputError at `file`, line `line` (0: the file as a whole),
// whose reason contains `fragment`.
template <typename Read>
void expect_refused_at(Read&& read, const std::string& file, long line,
                       const std::string& fragment = "") {
  try {
    read();
    ADD_FAILURE() << "accepted " << file;
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), file);
    EXPECT_EQ(e.line(), line);
    EXPECT_NE(e.reason().find(fragment), std::string::npos) << e.what();
  }
}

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
  expect_refused_at([&] { cmkf::io::check_file_size(p.string(), 1999); }, p.string(), 0,
                    "larger than 1999 bytes");
  fs::remove(p);
}

TEST(TextFile, AnEndlessDeviceIsRefusedAtTheBound) {
  // /dev/zero never ends: a model file's `input.file` or a --scenario could name it.
  expect_refused_at([] { (void)cmkf::io::read_text_file("/dev/zero", std::size_t{1} << 20); },
                    "/dev/zero", 0, "larger than 1048576 bytes");
}

TEST(TextFile, DirectoryAndMissingFileAreRefusedAtTheirPath) {
  EXPECT_THROW((void)cmkf::io::read_text_file(fs::temp_directory_path().string()), InputError);
  EXPECT_THROW((void)cmkf::io::read_text_file("/nonexistent/cmkf.toml"), InputError);
}

TEST(JsonText, SyntaxErrorsAreLocatedAtTheirLine) {
  expect_refused_at([] { (void)cmkf::io::parse_json_text("{\n\"a\": 1,\n\"b\": }\n", "x.json"); },
                    "x.json", 3);
}

TEST(JsonText, ANumberBeyondDoubleIsAnInputErrorNotAnInternalOne) {
  // nlohmann::json refuses 1e999 with out_of_range, not parse_error.
  expect_refused_at([] { (void)cmkf::io::parse_json_text("{\"runs\": 1e999}", "campaign.json"); },
                    "campaign.json", 0);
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
    SCOPED_TRACE("--out " + out.string());
    expect_refused_at([&] { cmkf::io::refuse_output_in_inputs(out.string(), inputs); },
                      "<command line>", 0, fragment);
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
