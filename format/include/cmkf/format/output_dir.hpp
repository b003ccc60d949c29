#pragma once
/// @file output_dir.hpp
/// Writes a command's files so that no output that looks complete is ever left behind on
/// failure: each file is written to `DIR/.NAME.partial`, and commit() renames them all, in the
/// order they were opened, into place. Without commit() the destructor removes the partials,
/// and the directories it created if they are empty (a failed command leaves no empty `raw/`
/// that the next command would take for an earlier output).
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace cmkf::io {

/// A stop (SIGINT, SIGTERM), called from an ordinary thread that waits for it, never from a
/// signal handler (docs/robustness.md, "Signals").
/// - Before this process has put any output in place: waits for a commit() in progress, so
///   that each folder's outputs are all in place or none is; removes the partial files and
///   created directories of every OutputDir not yet committed; prints `message` and a line
///   break to stderr and ends the process with kExitStopped (input_error.hpp; no commit starts
///   after it). The folders are then exactly as they were before the command.
/// - After: returns, with stop_pending() true. The command has begun to put its outputs in
///   place (commits are its last acts), so it finishes them and ends with its own exit code;
///   ending it here would report a stop beside outputs that are complete. Work that still
///   takes time after a commit (printing report.pdf) polls stop_pending() and gives up.
void stop_on_signal(const char* message);

/// True once stop_on_signal has returned (a stop arrived after this process's first commit).
bool stop_pending();

/// Work that stops itself at its own checkpoints (a campaign's runs, whose finished chunks stay
/// in .chunks/ for --resume): while one of these is alive and before this process's first
/// commit, stop_on_signal only returns, and the caller's own flag (set before it calls
/// stop_on_signal) ends the work within its polling interval. A second stop meanwhile is taken
/// as without it (docs/robustness.md, "Signals"). Whoever ends the scope without having seen
/// its flag must look at the flag once more: a stop returned here just before.
class StopsTakenByWork {
 public:
  StopsTakenByWork();
  ~StopsTakenByWork();
  StopsTakenByWork(const StopsTakenByWork&) = delete;
  StopsTakenByWork& operator=(const StopsTakenByWork&) = delete;
};

class OutputDir {
 public:
  /// Creates DIR if needed. @throws InputError (`DIR:0: ...`) if it cannot be created, or
  /// (`<command line>:0: ...`) if its name is empty.
  explicit OutputDir(std::filesystem::path dir);
  ~OutputDir();
  OutputDir(const OutputDir&) = delete;
  OutputDir& operator=(const OutputDir&) = delete;

  /// Opens DIR/.name.partial for writing; the stream stays valid until commit().
  std::ofstream& open(const std::string& name);
  /// DIR/name (a path below DIR), a file or folder this command has just made outside open()
  /// for its own use while it works (a lock file, a record of the work), is removed with the
  /// partial files if the command ends without commit(), by failure or by stop_on_signal: the
  /// last adopted first, a folder only if it is empty then. commit() leaves them.
  void adopt(const std::string& name);
  /// DIR/name (a file, or a folder with what it holds) is removed by commit(), before the new
  /// files are put in place: an output made from what this commit replaces (a report of older
  /// evidence, evidence of older data) must not outlive it (docs/architecture.md, "Integrity").
  void remove_on_commit(std::string name);
  /// Flushes, checks and closes every file (commit() does it first). Outputs that belong
  /// together in several OutputDirs call prepare() on each before committing any, so that a
  /// full disk is found before any of them is put in place. @throws InputError on a failure.
  void prepare();
  /// Flushes, checks and renames every file into place. @throws InputError on an I/O failure.
  /// Atomic with respect to stop_on_signal: a stop waits for it to finish.
  void commit();
  const std::filesystem::path& path() const { return dir_; }

 private:
  friend void stop_on_signal(const char* message);
  /// Removes the partial and adopted files (by path; the streams are left to their owner).
  void discard_files() noexcept;
  /// Removes the directories made here, innermost first, while they are empty.
  void remove_created_dirs() noexcept;

  struct File {
    std::string name;
    std::filesystem::path partial;
    std::unique_ptr<std::ofstream> stream;
  };
  std::filesystem::path dir_;
  std::vector<std::filesystem::path> created_;  ///< directories made here, innermost first
  std::vector<File> files_;
  std::vector<std::filesystem::path> adopted_;  ///< files removed with the partials
  std::vector<std::string> superseded_;         ///< removed by commit()
  bool committed_ = false;
};

}  // namespace cmkf::io
