// io::OutputDir: nothing that looks complete is left by a command that fails, not even the
// empty directories it created (an empty raw/ made a later merge into the folder refuse).
#include <gtest/gtest.h>
#include <unistd.h>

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

// A stop (SIGINT/SIGTERM taken by the CLI's stop thread) leaves what a failure leaves: the
// folders that were committed, complete, and nothing of the others.
TEST(OutputDirDeathTest, AbandonRemovesWhatIsNotCommittedAndKeepsWhatIs) {
  Scratch s;
  fs::create_directories(s.dir);
  EXPECT_EXIT(
      {
        cmkf::io::OutputDir done(s.dir / "done");
        done.open("evidence.json") << "{}\n";
        done.commit();
        cmkf::io::OutputDir pending(s.dir / "report" / "figures");
        pending.open("fig2.svg") << "<svg/>";
        cmkf::io::abandon_outputs_and_exit("cmkf: interrupted: test", 130);
      },
      ::testing::ExitedWithCode(130), "cmkf: interrupted: test");
  std::string listing;
  for (const auto& e : fs::recursive_directory_iterator(s.dir)) listing += e.path().string() + " ";
  EXPECT_TRUE(fs::exists(s.dir / "done" / "evidence.json")) << "left: " << listing;
  EXPECT_FALSE(fs::exists(s.dir / "report")) << "left: " << listing;
}

}  // namespace
