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
  int work_scopes = 0;         ///< StopsTakenByWork alive
  bool stop_left_to_work = false;  ///< stop_on_signal has returned to one of them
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
  bool made = false;
  {
    // Made and registered under the lock: a stop in between would leave the directories made
    // here behind, known to no OutputDir (stop_on_signal).
    const std::lock_guard<std::mutex> guard(live_outputs().lock);
    for (auto p = std::filesystem::absolute(dir_, ec);
         !ec && !p.empty() && !std::filesystem::exists(p, ec); p = p.parent_path()) {
      created_.push_back(p);
      if (p == p.parent_path()) break;
    }
    std::filesystem::create_directories(dir_, ec);
    made = !ec && std::filesystem::is_directory(dir_);
    if (made) live_outputs().dirs.push_back(this);
  }
  if (!made) {
    remove_created_dirs();
    throw InputError(
        dir_.string(), 0,
        fmt::format("cannot create output directory: {}", ec ? ec.message() : "not a directory"));
  }
}

OutputDir::~OutputDir() {
  {
    const std::lock_guard<std::mutex> guard(live_outputs().lock);
    auto& dirs = live_outputs().dirs;
    dirs.erase(std::remove(dirs.begin(), dirs.end(), this), dirs.end());
  }
  if (!committed_) {
    for (auto& f : files_) f.stream.reset();
    discard_files();
    remove_created_dirs();
  }
}

// Paths only: stop_on_signal calls it while the owning thread may still be writing
// (removing an open file is harmless; closing its stream under the writer would not be).
void OutputDir::discard_files() noexcept {
  for (auto& f : files_) {
    std::error_code ec;
    std::filesystem::remove(f.partial, ec);
  }
  // The last adopted first: a folder after the files made in it (remove() takes a folder only
  // when it is empty).
  for (auto it = adopted_.rbegin(); it != adopted_.rend(); ++it) {
    std::error_code ec;
    std::filesystem::remove(*it, ec);
  }
}

void OutputDir::remove_created_dirs() noexcept {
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
  // Made and registered under the lock: a stop between the two would leave the partial file
  // behind, known to no OutputDir, and with it the folder that holds it (stop_on_signal).
  const std::lock_guard<std::mutex> guard(live_outputs().lock);
  f.stream = std::make_unique<std::ofstream>(f.partial, std::ios::binary | std::ios::trunc);
  if (!*f.stream) {
    std::error_code ec;
    std::filesystem::remove(f.partial, ec);
    throw InputError(f.partial.string(), 0, "cannot open file for writing");
  }
  files_.push_back(std::move(f));
  return *files_.back().stream;
}

void OutputDir::adopt(const std::string& name) {
  const std::lock_guard<std::mutex> guard(live_outputs().lock);
  adopted_.push_back(dir_ / name);
}

void OutputDir::remove_on_commit(std::string name) { superseded_.push_back(std::move(name)); }

void OutputDir::prepare() {
  for (auto& f : files_) {
    if (!f.stream->is_open()) continue;
    f.stream->flush();
    if (!*f.stream) throw InputError(f.partial.string(), 0, "write failed");
    f.stream->close();
    if (!*f.stream) throw InputError(f.partial.string(), 0, "write failed");
  }
}

void OutputDir::commit() {
  prepare();
  const std::lock_guard<std::mutex> guard(live_outputs().lock);
  live_outputs().any_committed = true;
  for (const auto& name : superseded_) {
    std::error_code ec;
    std::filesystem::remove_all(dir_ / name, ec);
    if (ec)
      throw InputError((dir_ / name).string(), 0,
                       "cannot remove this output of the data being replaced: " + ec.message());
  }
  for (auto& f : files_) {
    std::error_code ec;
    std::filesystem::rename(f.partial, dir_ / f.name, ec);
    if (ec)
      throw InputError((dir_ / f.name).string(), 0, "cannot move file into place: " + ec.message());
  }
  committed_ = true;
}

StopsTakenByWork::StopsTakenByWork() {
  const std::lock_guard<std::mutex> guard(live_outputs().lock);
  ++live_outputs().work_scopes;
}

StopsTakenByWork::~StopsTakenByWork() {
  const std::lock_guard<std::mutex> guard(live_outputs().lock);
  --live_outputs().work_scopes;
}

void stop_on_signal(const char* message) {
  LiveOutputs& live = live_outputs();
  live.lock.lock();
  if (live.work_scopes > 0 && !live.stop_left_to_work && !live.any_committed) {
    live.stop_left_to_work = true;  // the work's own flag ends it (the caller set it)
    live.lock.unlock();
    return;
  }
  if (live.any_committed) {
    g_stop_pending = true;
    live.lock.unlock();
    return;
  }
  // Otherwise never released: the process ends holding it, so no commit can begin in between.
  // Every partial file first, then the directories, the last made first: a folder made by one
  // OutputDir (a merge's DIR) holds another's (DIR/raw/) until that one is removed.
  for (OutputDir* d : live.dirs) d->discard_files();
  for (auto it = live.dirs.rbegin(); it != live.dirs.rend(); ++it) (*it)->remove_created_dirs();
  std::fprintf(stderr, "%s\n", message);
  std::fflush(stderr);
  ::_exit(kExitStopped);
}

bool stop_pending() { return g_stop_pending; }

}  // namespace cmkf::io
