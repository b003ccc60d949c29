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

// The folder of a stop test: the parent's scratch folder, named in the environment, since the
// child re-runs the test and works there.
struct StopTestFolder {
  Scratch s;
  fs::path dir;
  StopTestFolder() {
    if (std::getenv("CMKF_STOP_TEST_DIR") == nullptr)
      ::setenv("CMKF_STOP_TEST_DIR", s.dir.c_str(), 1);
    dir = std::getenv("CMKF_STOP_TEST_DIR");
  }
  ~StopTestFolder() { ::unsetenv("CMKF_STOP_TEST_DIR"); }
};

constexpr const char* kStopLine = "cmkf: interrupted: test";

// The stop (SIGINT/SIGTERM) as the CLI's stop thread takes it: ends the process, exit 130.
[[noreturn]] void stop_here() {
  cmkf::io::stop_on_signal(kStopLine);
  std::_Exit(3);  // not reached
}

// `outputs_then_stop` (making outputs, then stop_here() while they are open) run in a child
// process ends it with exit 130 and the one line.
template <typename F>
void expect_stopped(F&& outputs_then_stop) {
  EXPECT_EXIT(outputs_then_stop(), ::testing::ExitedWithCode(cmkf::io::kExitStopped), kStopLine);
}

// A merge's work folder `dir` of OutputDir `work`: .chunks/ and .chunks/lock, both adopted.
void adopt_chunks_lock(cmkf::io::OutputDir& work, const fs::path& dir) {
  fs::create_directory(dir / ".chunks");
  work.adopt(".chunks");
  std::ofstream(dir / ".chunks" / "lock") << "";
  work.adopt(".chunks/lock");
}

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
  const StopTestFolder folder;
  const fs::path& dir = folder.dir;
  fs::create_directories(dir / "kept");
  expect_stopped([&] {
    cmkf::io::OutputDir pending(dir / "kept");
    pending.open("evidence.json") << "{}\n";
    cmkf::io::OutputDir figures(dir / "report" / "figures");
    figures.open("fig2.svg") << "<svg/>";
    stop_here();
  });
  std::string listing;
  for (const auto& e : fs::recursive_directory_iterator(dir)) listing += e.path().string() + " ";
  EXPECT_TRUE(fs::is_empty(dir / "kept")) << "left: " << listing;
  EXPECT_FALSE(fs::exists(dir / "report")) << "left: " << listing;
}

// A merge's layout: DIR made by one OutputDir (with a lock file it adopted), DIR/raw/ by another
// made after it. A stop removes both folders: the files of every OutputDir first, then the
// folders, the last made first (DIR was left behind, empty, when DIR's OutputDir tried first).
TEST(OutputDirDeathTest, AStopRemovesNestedFoldersOfSeveralOutputDirsAndAdoptedFiles) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  const StopTestFolder folder;
  const fs::path& dir = folder.dir;
  fs::create_directories(dir);
  expect_stopped([&] {
    cmkf::io::OutputDir work(dir / "merged");
    adopt_chunks_lock(work, dir / "merged");
    cmkf::io::OutputDir outputs(dir / "merged");
    outputs.open("runs.csv") << "run\n";
    cmkf::io::OutputDir raw(dir / "merged" / "raw");
    raw.open("run_0000.csv") << "t\n";
    stop_here();
  });
  EXPECT_FALSE(fs::exists(dir / "merged"));
  EXPECT_TRUE(fs::exists(dir));  // existed before: kept
}

TEST(OutputDir, WithoutCommitRemovesTheFilesItAdopted) {
  Scratch s;
  {
    cmkf::io::OutputDir work(s.dir / "m");
    adopt_chunks_lock(work, s.dir / "m");
    std::ofstream(s.dir / "m" / "kept") << "";  // not adopted: stays, and so does m/
    // ... and the command fails: no commit.
  }
  EXPECT_FALSE(fs::exists(s.dir / "m" / ".chunks"));
  EXPECT_TRUE(fs::exists(s.dir / "m" / "kept"));
}

// Work that stops at its own checkpoints (a campaign's runs): the first stop returns to it (its
// own flag ends it); a second one ends the process as without the scope.
TEST(OutputDirDeathTest, AStopDuringWorkThatTakesItReturnsAndASecondOneEndsTheProcess) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        Scratch s;
        cmkf::io::OutputDir out(s.dir);
        out.open("runs.csv") << "run\n";
        {
          cmkf::io::StopsTakenByWork work;
          cmkf::io::stop_on_signal("cmkf: interrupted: first");  // returns
          std::fprintf(stderr, "returned\n");
          cmkf::io::stop_on_signal("cmkf: interrupted: second");
        }
        std::_Exit(3);  // not reached
      },
      ::testing::ExitedWithCode(cmkf::io::kExitStopped), "returned\ncmkf: interrupted: second");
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
