// io::OutputDir: nothing that looks complete is left by a command that fails, not even the
// empty directories it created (an empty raw/ made a later merge into the folder refuse).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "cmkf/format/input_error.hpp"
#include "cmkf/format/output_dir.hpp"

namespace {

namespace fs = std::filesystem;

struct Scratch {
  fs::path dir = fs::temp_directory_path() / ("cmkf_outdir_" + std::to_string(::getpid()));
  Scratch() { fs::remove_all(dir); }
  ~Scratch() { fs::remove_all(dir); }
};

TEST(OutputDir, CommitMovesEveryFileIntoPlace) {
  Scratch s;
  {
    cmkf::io::OutputDir out(s.dir / "a" / "b");
    out.open("x.csv") << "1\n";
    out.open("y.json") << "{}\n";
    out.commit();
  }
  EXPECT_TRUE(fs::exists(s.dir / "a" / "b" / "x.csv"));
  EXPECT_TRUE(fs::exists(s.dir / "a" / "b" / "y.json"));
  EXPECT_FALSE(fs::exists(s.dir / "a" / "b" / ".x.csv.partial"));
}

TEST(OutputDir, WithoutCommitRemovesItsFilesAndTheDirectoriesItCreated) {
  Scratch s;
  fs::create_directories(s.dir);
  {
    cmkf::io::OutputDir out(s.dir / "campaign" / "raw");
    out.open("run_0000.csv") << "t\n";
  }  // a failure before commit
  EXPECT_FALSE(fs::exists(s.dir / "campaign"));
  EXPECT_TRUE(fs::exists(s.dir));  // existed before: kept
}

TEST(OutputDir, KeepsADirectoryThatHoldsOtherFiles) {
  Scratch s;
  fs::create_directories(s.dir / "c");
  std::ofstream(s.dir / "c" / "campaign.json") << "{}\n";
  {
    cmkf::io::OutputDir out(s.dir / "c" / "raw");
    out.open("run_0000.csv") << "t\n";
  }
  EXPECT_FALSE(fs::exists(s.dir / "c" / "raw"));
  EXPECT_TRUE(fs::exists(s.dir / "c" / "campaign.json"));
}

TEST(OutputDir, EmptyNameIsACommandLineError) {
  try {
    cmkf::io::OutputDir out("");
    FAIL() << "an empty output directory name was accepted";
  } catch (const cmkf::io::InputError& e) {
    EXPECT_EQ(e.file(), "<command line>");
  }
}

// A stop (SIGINT/SIGTERM taken by the CLI's stop thread) before the command has put any output
// in place leaves every folder as it was: no partial file, no directory it made; one line,
// exit 130. Each stop test runs in a process of its own ("threadsafe" death tests re-run the
// test in a fresh process), since whether a commit was made is the process's state; the
// child checks the folder and reports by its exit code.
TEST(OutputDirDeathTest, AStopBeforeAnyCommitLeavesTheFoldersAsTheyWere) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  Scratch s;
  // The child re-runs this test: it works in the parent's folder, named in the environment.
  if (std::getenv("CMKF_STOP_TEST_DIR") == nullptr)
    ::setenv("CMKF_STOP_TEST_DIR", s.dir.c_str(), 1);
  const fs::path dir = std::getenv("CMKF_STOP_TEST_DIR");
  fs::create_directories(dir / "kept");
  EXPECT_EXIT(
      {
        cmkf::io::OutputDir pending(dir / "kept");
        pending.open("evidence.json") << "{}\n";
        cmkf::io::OutputDir figures(dir / "report" / "figures");
        figures.open("fig2.svg") << "<svg/>";
        cmkf::io::stop_on_signal("cmkf: interrupted: test");
        std::_Exit(3);  // not reached
      },
      ::testing::ExitedWithCode(cmkf::io::kExitStopped), "cmkf: interrupted: test");
  ::unsetenv("CMKF_STOP_TEST_DIR");
  std::string listing;
  for (const auto& e : fs::recursive_directory_iterator(dir)) listing += e.path().string() + " ";
  EXPECT_TRUE(fs::is_empty(dir / "kept")) << "left: " << listing;
  EXPECT_FALSE(fs::exists(dir / "report")) << "left: " << listing;
}

// After the command's first commit its outputs are being put in place (commits are a command's
// last acts): a stop then returns and lets the command complete them and end with its own exit
// code, instead of exiting 130 beside complete outputs.
TEST(OutputDirDeathTest, AStopAfterACommitLetsTheCommandCompleteItsOutputs) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        Scratch s;
        cmkf::io::OutputDir figures(s.dir / "figures");
        figures.open("fig2.svg") << "<svg/>";
        cmkf::io::OutputDir documents(s.dir);
        documents.open("report.html") << "<html/>";
        figures.commit();
        const bool before = cmkf::io::stop_pending();
        cmkf::io::stop_on_signal("cmkf: interrupted: test");  // returns
        documents.commit();
        const bool ok = !before && cmkf::io::stop_pending() &&
                        fs::exists(s.dir / "figures" / "fig2.svg") &&
                        fs::exists(s.dir / "report.html");
        std::fprintf(stderr, "completed %d\n", ok ? 1 : 0);
        fs::remove_all(s.dir);
        std::exit(ok ? 0 : 1);
      },
      ::testing::ExitedWithCode(0), "completed 1");
}

}  // namespace
