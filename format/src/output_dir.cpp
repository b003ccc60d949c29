#include "cmkf/format/output_dir.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <mutex>
#include <vector>

#include "cmkf/format/input_error.hpp"

namespace cmkf::io {

namespace {

// The OutputDirs alive in this process, for stop_on_signal. The lock is also held by
// commit() for its renames, which is what makes a stop wait for a commit in progress.
struct LiveOutputs {
  std::mutex lock;
  std::vector<OutputDir*> dirs;
  bool any_committed = false;  ///< a commit() of this process has begun its renames
};
std::atomic<bool> g_stop_pending{false};
LiveOutputs& live_outputs() {
  static LiveOutputs l;
  return l;
}

}  // namespace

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
  const std::lock_guard<std::mutex> guard(live_outputs().lock);
  live_outputs().dirs.push_back(this);
}

OutputDir::~OutputDir() {
  {
    const std::lock_guard<std::mutex> guard(live_outputs().lock);
    auto& dirs = live_outputs().dirs;
    dirs.erase(std::remove(dirs.begin(), dirs.end(), this), dirs.end());
  }
  if (!committed_) {
    for (auto& f : files_) f.stream.reset();
    discard();
  }
}

// Paths only: stop_on_signal calls it while the owning thread may still be writing
// (removing an open file is harmless; closing its stream under the writer would not be).
void OutputDir::discard() noexcept {
  for (auto& f : files_) {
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
  const std::lock_guard<std::mutex> guard(live_outputs().lock);
  files_.push_back(std::move(f));
  return *files_.back().stream;
}

void OutputDir::commit() {
  for (auto& f : files_) {
    f.stream->flush();
    if (!*f.stream) throw InputError(f.partial.string(), 0, "write failed");
    f.stream->close();
  }
  const std::lock_guard<std::mutex> guard(live_outputs().lock);
  live_outputs().any_committed = true;
  for (auto& f : files_) {
    std::error_code ec;
    std::filesystem::rename(f.partial, dir_ / f.name, ec);
    if (ec)
      throw InputError((dir_ / f.name).string(), 0, "cannot move file into place: " + ec.message());
  }
  committed_ = true;
}

void stop_on_signal(const char* message) {
  live_outputs().lock.lock();
  if (live_outputs().any_committed) {
    g_stop_pending = true;
    live_outputs().lock.unlock();
    return;
  }
  // Otherwise never released: the process ends holding it, so no commit can begin in between.
  for (OutputDir* d : live_outputs().dirs) d->discard();
  std::fprintf(stderr, "%s\n", message);
  std::fflush(stderr);
  ::_exit(kExitStopped);
}

bool stop_pending() { return g_stop_pending; }

}  // namespace cmkf::io
