#include "cmkf/format/output_dir.hpp"

#include <fmt/format.h>

#include "cmkf/format/input_error.hpp"

namespace cmkf::io {

OutputDir::OutputDir(std::filesystem::path dir) : dir_(std::move(dir)) {
  if (dir_.empty()) throw InputError("<command line>", 0, "the output directory name is empty");
  std::error_code ec;
  for (auto p = std::filesystem::absolute(dir_, ec);
       !ec && !p.empty() && !std::filesystem::exists(p, ec); p = p.parent_path()) {
    created_.push_back(p);
    if (p == p.parent_path()) break;
  }
  std::filesystem::create_directories(dir_, ec);
  if (ec || !std::filesystem::is_directory(dir_))
    throw InputError(
        dir_.string(), 0,
        fmt::format("cannot create output directory: {}", ec ? ec.message() : "not a directory"));
}

OutputDir::~OutputDir() {
  if (committed_) return;
  for (auto& f : files_) {
    f.stream.reset();
    std::error_code ec;
    std::filesystem::remove(f.partial, ec);
  }
  // Only empty ones: remove() refuses a directory that still holds anything.
  for (const auto& d : created_) {
    std::error_code ec;
    if (!std::filesystem::remove(d, ec)) break;
  }
}

std::ofstream& OutputDir::open(const std::string& name) {
  File f;
  f.name = name;
  f.partial = dir_ / ("." + name + ".partial");
  f.stream = std::make_unique<std::ofstream>(f.partial, std::ios::binary | std::ios::trunc);
  if (!*f.stream) throw InputError(f.partial.string(), 0, "cannot open file for writing");
  files_.push_back(std::move(f));
  return *files_.back().stream;
}

void OutputDir::commit() {
  for (auto& f : files_) {
    f.stream->flush();
    if (!*f.stream) throw InputError(f.partial.string(), 0, "write failed");
    f.stream->close();
  }
  for (auto& f : files_) {
    std::error_code ec;
    std::filesystem::rename(f.partial, dir_ / f.name, ec);
    if (ec)
      throw InputError((dir_ / f.name).string(), 0, "cannot move file into place: " + ec.message());
  }
  committed_ = true;
}

}  // namespace cmkf::io
