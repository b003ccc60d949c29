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
  /// Flushes, checks and renames every file into place. @throws InputError on an I/O failure.
  void commit();
  const std::filesystem::path& path() const { return dir_; }

 private:
  struct File {
    std::string name;
    std::filesystem::path partial;
    std::unique_ptr<std::ofstream> stream;
  };
  std::filesystem::path dir_;
  std::vector<std::filesystem::path> created_;  ///< directories made here, innermost first
  std::vector<File> files_;
  bool committed_ = false;
};

}  // namespace cmkf::io
