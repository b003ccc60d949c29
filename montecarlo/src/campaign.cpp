// `cmkf campaign` and `cmkf merge`: who computes which chunk, checkpoints, resume, threads,
// shards, MPI ranks; the fold of the chunk partials in chunk order is campaign_fold.hpp.
#include "cmkf/montecarlo/campaign.hpp"

#include <unistd.h>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include <chrono>
#include <condition_variable>
#include <deque>
#include <exception>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "campaign_dir.hpp"
#include "campaign_engine.hpp"
#include "campaign_fold.hpp"
#include "cmkf/error.hpp"
#include "cmkf/format/campaign_format.hpp"
#include "cmkf/format/file_records.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/format/input_paths.hpp"
#include "cmkf/format/output_dir.hpp"
#include "cmkf/format/sha256.hpp"
#include "cmkf/montecarlo/model_spec.hpp"
#include "model_kernel.hpp"
#include "provenance.hpp"

namespace cmkf::mc {

namespace fs = std::filesystem;
using detail::check_chunk_header;
using detail::check_no_campaign;
using detail::chunk_name;
using detail::ChunkData;
using detail::DirLock;
using detail::first_difference;
using detail::kChunksDir;
using detail::list_chunks;
using detail::Plan;
using detail::read_file;
using detail::read_json;
using detail::required_text;
using detail::write_atomic;

Shard parse_shard(const std::string& text) {
  const auto fail = [&]() -> Shard {
    throw io::InputError("<command line>", 0,
                     fmt::format("--shard must be K/M with integers 0 <= K < M (K is the 0-based "
                                 "shard index), got '{}'",
                                 text));
  };
  const auto slash = text.find('/');
  if (slash == std::string::npos || slash == 0 || slash + 1 == text.size()) return fail();
  const auto digits = [](const std::string& s) {
    return !s.empty() && s.size() <= 9 && s.find_first_not_of("0123456789") == std::string::npos;
  };
  const std::string a = text.substr(0, slash), b = text.substr(slash + 1);
  if (!digits(a) || !digits(b)) return fail();
  Shard s{std::stoi(a), std::stoi(b)};
  if (s.count < 1 || s.index >= s.count) return fail();
  return s;
}

namespace {

nlohmann::json shard_json(const Shard* s) {
  if (s == nullptr) return nullptr;
  return {{"index", s->index}, {"count", s->count}};
}

// .chunks/config.json: what every chunk in the directory was computed for.
nlohmann::json checkpoint_config(const Plan& plan, const Shard* shard) {
  return {{"format", detail::kChunkFormatVersion},
          {"fingerprint", plan.fingerprint},
          {"config", plan.config},
          {"chunks", plan.chunks},
          {"chunk_runs", plan.chunk_runs},
          {"shard", shard_json(shard)}};
}

// --- progress ----------------------------------------------------------------------------

using Clock = std::chrono::steady_clock;

struct Progress {
  std::int64_t runs_total = 0;    // runs this process (rank 0: the campaign) must have done
  std::int64_t runs_already = 0;  // runs found checkpointed
  std::int64_t steps_per_run = 0;
  std::atomic<std::int64_t> runs_done{0};  // computed (or received) in this session
  Clock::time_point start = Clock::now();
};

// Calls CampaignOptions::progress every 250 ms from a thread of its own while it lives, and
// once more, with `finished`, when stopped.
class ProgressLine {
 public:
  using Callback = std::function<void(const CampaignProgress&)>;
  ProgressLine(const Progress& p, Callback callback) : p_(p), callback_(std::move(callback)) {
    if (callback_) thread_ = std::thread([this] { loop(); });
  }
  ~ProgressLine() { stop(); }
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;
  void stop() {
    if (!thread_.joinable()) return;
    {
      std::lock_guard<std::mutex> lock(m_);
      done_ = true;
    }
    cv_.notify_all();
    thread_.join();
    CampaignProgress last = now();
    last.finished = true;
    callback_(last);
  }

 private:
  CampaignProgress now() const {
    const double t = std::chrono::duration<double>(Clock::now() - p_.start).count();
    const std::int64_t done = p_.runs_done.load();
    CampaignProgress c;
    c.runs_done = p_.runs_already + done;
    c.runs_total = p_.runs_total;
    c.run_steps_per_second = t > 0 ? static_cast<double>(done * p_.steps_per_run) / t : 0.0;
    const std::int64_t left = p_.runs_total - p_.runs_already - done;
    c.seconds_left = done > 0 ? t * static_cast<double>(left) / static_cast<double>(done)
                              : std::numeric_limits<double>::quiet_NaN();
    return c;
  }
  void loop() {
    std::unique_lock<std::mutex> lock(m_);
    while (!cv_.wait_for(lock, std::chrono::milliseconds(250), [this] { return done_; }))
      callback_(now());
  }
  const Progress& p_;
  Callback callback_;
  std::mutex m_;
  std::condition_variable cv_;
  bool done_ = false;
  std::thread thread_;
};

// --- computing chunks ----------------------------------------------------------------------

/// A finished chunk: its index, its data and its serialised form (what is checkpointed).
using Deliver = std::function<void(std::int64_t chunk, const ChunkData& data, std::string blob)>;

// Gives the pages of freed memory back to the system after the fold, before the verification
// in the same process adds its own on top (36.8 -> 14 MB measured at 1000 runs; before the fold
// it released nothing: docs/architecture.md, "Memory"). Changes no result.
void release_free_memory() {
#if defined(__GLIBC__)
  malloc_trim(0);
#endif
}

// Computes the chunks `mine` with `threads` workers, handing each finished chunk to `deliver`
// (from the worker's thread). Returns false if `stop` interrupted it.
bool compute_chunks(const Plan& plan, const detail::RunKernel& kernel,
                    const std::vector<std::int64_t>& mine, int threads,
                    const std::atomic<bool>* stop, const Deliver& deliver, Progress& progress) {
  std::atomic<std::size_t> next{0};
  std::atomic<bool> stopped{false}, failed{false};
  std::exception_ptr error;
  std::mutex error_mutex;
  const auto worker = [&] {
    try {
      ChunkData chunk(plan);
      for (;;) {
        if (failed.load()) return;
        const std::size_t j = next.fetch_add(1);
        if (j >= mine.size()) return;
        const std::int64_t c = mine[j];
        chunk.reset(c);
        if (!kernel.run_chunk(plan, chunk, plan.first_run(c), plan.chunk_size(c), stop,
                              progress.runs_done)) {
          stopped.store(true);
          return;
        }
        chunk.finish();
        deliver(c, chunk, chunk.serialize(plan));
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mutex);
      if (!error) error = std::current_exception();
      failed.store(true);
    }
  };
  const int n = std::max(1, std::min<int>(threads, static_cast<int>(mine.size())));
  std::vector<std::thread> pool;
  for (int i = 1; i < n; ++i) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
  return !stopped.load();
}

// campaign.json: what the outputs depend on (configuration, model, build, seed, sizes), the
// same bytes whenever the same build runs the same configuration.
nlohmann::json campaign_meta(const Plan& plan, const Shard* shard) {
  nlohmann::json m;
  m["format"] = io::kCampaignFormat;
  m["model"] = plan.model;
  m["config"] = plan.config;
  m["fingerprint"] = plan.fingerprint;
  m["provenance"] = detail::build_provenance();
  m["seed"] = plan.seed;
  m["runs"] = plan.runs;
  m["steps"] = plan.K;
  m["chunks"] = {{"count", plan.chunks}, {"runs_per_chunk", plan.chunk_runs}};
  m["shard"] = shard_json(shard);
  return m;
}

// run.json: this execution (where, when, the command); finalize adds the end time and ties it
// to the campaign.json it accompanies.
nlohmann::json run_record(const std::vector<std::string>& command, const std::string& start) {
  nlohmann::json r;
  r["format"] = io::kRunFormat;
  r["host"] = detail::host_name();
  r["start_time"] = start;
  r["end_time"] = nullptr;
  r["command"] = detail::shell_join(command);
  return r;
}

struct Owned {
  std::int64_t lo = 0, hi = 0;  // chunks [lo, hi)
};

Owned owned_chunks(const Plan& plan, const Shard* shard) {
  if (shard == nullptr) return {0, plan.chunks};
  const auto M = static_cast<std::int64_t>(shard->count);
  const auto K = static_cast<std::int64_t>(shard->index);
  return {K * plan.chunks / M, (K + 1) * plan.chunks / M};
}

enum class DirState { Todo, Complete };

struct Prepared {
  DirState state = DirState::Todo;
  std::vector<std::int64_t> todo;
  std::int64_t runs_already = 0;
  std::unique_ptr<DirLock> lock;
};

// .chunks/NAME, relative to the campaign directory.
std::string in_chunks(const char* name) { return fmt::format("{}/{}", kChunksDir, name); }

// Rank 0 of a campaign, and a merge: checks and prepares DIR, holding its lock; returns the
// chunks still to compute. `work` (a merge's OutputDir at DIR) adopts .chunks/, its lock and
// config.json when this makes them, so that a merge that fails or is stopped leaves no trace.
Prepared prepare_dir(const Plan& plan, const fs::path& dir, bool resume, const Shard* shard,
                     const Owned& owned, io::OutputDir* work = nullptr) {
  const fs::path chunks = dir / kChunksDir;
  const fs::path lock_file = chunks / "lock";
  const nlohmann::json want = checkpoint_config(plan, shard);
  Prepared p;
  std::error_code ec;
  // A folder another process is writing is refused as such, before what it holds is judged
  // (its .chunks/ would read as a campaign to resume).
  if (fs::exists(lock_file, ec)) p.lock = std::make_unique<DirLock>(lock_file);
  if (!resume) check_no_campaign(dir);
  if (resume && fs::exists(dir / io::files::kCampaignJson, ec)) {
    const nlohmann::json have = read_json(dir / io::files::kCampaignJson);
    if (required_text(have, "fingerprint", dir / io::files::kCampaignJson) != plan.fingerprint)
      throw io::InputError(
          (dir / io::files::kCampaignJson).string(), 0,
          fmt::format("--resume with a different configuration than the campaign "
                      "in this directory ({})",
                      first_difference(have.value("config", nlohmann::json()), plan.config)));
    if (have.value("shard", nlohmann::json()) != shard_json(shard))
      throw io::InputError((dir / io::files::kCampaignJson).string(), 0,
                       fmt::format("--resume with shard {} but the campaign was run with {}",
                                   shard_json(shard).dump(), have["shard"].dump()));
    // "Already complete" only if its data files are the ones it recorded.
    io::check_file_records(dir, have, (dir / io::files::kCampaignJson).string());
    if (shard == nullptr) fs::remove_all(chunks, ec);  // left over from an interrupted cleanup
    p.state = DirState::Complete;
    return p;
  }
  // Adopted before they are made (a stop in between leaves nothing), except the lock, which
  // is this process's only once it holds it.
  if (work != nullptr && !fs::exists(chunks, ec)) work->adopt(std::string(kChunksDir));
  fs::create_directories(chunks, ec);
  if (ec || !fs::is_directory(chunks))
    throw io::InputError(dir.string(), 0,
                     fmt::format("cannot create the campaign directory: {}",
                                 ec ? ec.message() : "not a directory"));
  if (!p.lock) {
    p.lock = std::make_unique<DirLock>(lock_file);
    if (work != nullptr) work->adopt(in_chunks("lock"));
  }
  const fs::path cfg = chunks / "config.json";
  if (fs::exists(cfg, ec)) {
    const nlohmann::json have = read_json(cfg);
    if (required_text(have, "fingerprint", cfg) != plan.fingerprint)
      throw io::InputError(
          cfg.string(), 0,
          fmt::format("--resume with a different configuration than the campaign "
                      "in this directory ({}); rerun it with its original options "
                      "or choose another --out",
                      first_difference(have.value("config", nlohmann::json()), plan.config)));
    if (have.value("shard", nlohmann::json()) != shard_json(shard))
      throw io::InputError(cfg.string(), 0,
                       fmt::format("--resume with shard {} but the campaign was started with {}",
                                   shard_json(shard).dump(), have["shard"].dump()));
  } else {
    if (work != nullptr) work->adopt(in_chunks("config.json"));
    write_atomic(cfg, want.dump(2) + "\n");
  }
  // Temporary files of an interrupted process.
  for (const auto& e : fs::directory_iterator(chunks, ec)) {
    const std::string n = e.path().filename().string();
    if (n.find(".tmp-") != std::string::npos) fs::remove(e.path(), ec);
  }
  const auto present = list_chunks(chunks);
  for (const auto& [i, path] : present) {
    if (i < owned.lo || i >= owned.hi)
      throw io::InputError(path.string(), 0, "checkpoint outside this shard's chunks");
    check_chunk_header(path, plan, i);
    p.runs_already += plan.chunk_size(i);
  }
  for (std::int64_t i = owned.lo; i < owned.hi; ++i)
    if (!present.count(i)) p.todo.push_back(i);
  return p;
}

std::string todo_message(const Prepared& p) {
  if (p.state == DirState::Complete) return "DONE";
  std::string s = fmt::format("TODO {}", p.runs_already);
  for (auto i : p.todo) s += fmt::format(" {}", i);
  return s;
}

// Blobs from worker threads to the main thread (MPI ranks > 0 send them to rank 0).
class BlobQueue {
 public:
  void push(std::string blob) {
    {
      std::lock_guard<std::mutex> lock(m_);
      q_.push_back(std::move(blob));
    }
    cv_.notify_one();
  }
  void close() {
    {
      std::lock_guard<std::mutex> lock(m_);
      closed_ = true;
    }
    cv_.notify_all();
  }
  bool pop(std::string& out) {
    std::unique_lock<std::mutex> lock(m_);
    cv_.wait(lock, [this] { return closed_ || !q_.empty(); });
    if (q_.empty()) return false;
    out = std::move(q_.front());
    q_.pop_front();
    return true;
  }

 private:
  std::mutex m_;
  std::condition_variable cv_;
  std::deque<std::string> q_;
  bool closed_ = false;
};

}  // namespace

CampaignSummary run_campaign(const CampaignOptions& o) {
  Transport* const tr = o.transport;
  const int rank = tr ? tr->rank() : 0;
  const int ranks = tr ? tr->size() : 1;
  const std::string start_time = detail::utc_now();

  // 1. Options and configuration (every rank, identically).
  std::optional<Shard> shard_value;
  std::optional<Plan> plan_value;
  std::unique_ptr<detail::RunKernel> kernel;
  std::vector<std::string> notes;  // how the configuration was read (Scenario::notes)
  std::exception_ptr local_error;
  try {
    if (o.out.empty()) throw io::InputError("<command line>", 0, "--out DIR is required");
    if (o.threads < 1 || o.threads > 4096)
      throw io::InputError("<command line>", 0,
                       fmt::format("--threads must be in [1, 4096], got {}", o.threads));
    std::vector<std::string> sets = o.sets;
    if (o.runs) {
      if (*o.runs < kMinCampaignRuns || *o.runs > kMaxCampaignRuns)
        throw io::InputError("<command line>", 0,
                             fmt::format("--runs must be in [{}, {}], got {}", kMinCampaignRuns,
                                         kMaxCampaignRuns, *o.runs));
      sets.push_back(fmt::format("campaign.runs={}", *o.runs));
    }
    if (o.seed) {
      if (*o.seed > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
        throw io::InputError("<command line>", 0,
                         fmt::format("--seed must be < 2^63, got {}", *o.seed));
      sets.push_back(fmt::format("campaign.seed={}", *o.seed));
    }
    if (!o.shard.empty()) shard_value = parse_shard(o.shard);
    Scenario s = load_scenario(o.scenario, sets);
    s.overrides = o.sets;
    notes = s.notes;
    std::optional<detail::UserFilterInfo> user;
    if (o.filter_factory || !o.filter_name.empty()) user = detail::probe_user_filter(s, o);
    plan_value = detail::make_plan(s, user ? &*user : nullptr);
    if (shard_value && shard_value->count > plan_value->chunks)
      throw io::InputError(
          "<command line>", 0,
          fmt::format("--shard {}: the campaign has only {} chunks of {} runs; use at "
                      "most {} shards or set campaign.chunk_runs",
                      o.shard, plan_value->chunks, plan_value->chunk_runs, plan_value->chunks));
    kernel = s.model ? detail::make_model_kernel(*plan_value, o)
                     : detail::make_seed_kernel(*plan_value);
  } catch (...) {
    local_error = std::current_exception();
  }
  if (tr && !tr->all_ok(!local_error)) {
    if (local_error) std::rethrow_exception(local_error);
    throw io::InputError("<mpi>", 0, "another rank rejected the configuration");
  }
  if (local_error) std::rethrow_exception(local_error);
  const Plan& plan = *plan_value;
  const Shard* shard = shard_value ? &*shard_value : nullptr;
  const Owned owned = owned_chunks(plan, shard);
  const fs::path dir = o.out;

  // From here until the computation ends a stop is the campaign's own (`stop`, polled within
  // runs): what is computed stays in .chunks/ for --resume. Before, there is nothing to keep,
  // and a stop ends the process at once (io::stop_on_signal; docs/robustness.md, "Signals").
  std::optional<io::StopsTakenByWork> stops_taken;
  if (tr == nullptr && o.stop != nullptr) stops_taken.emplace();

  // 2. Directory state (rank 0), shared with the other ranks.
  Prepared prep;
  std::string status;
  if (rank == 0) {
    try {
      prep = prepare_dir(plan, o.out, o.resume, shard, owned);
      status = todo_message(prep);
    } catch (...) {
      if (tr) tr->broadcast("ERROR");
      throw;
    }
  }
  if (tr) status = tr->broadcast(status);
  if (status == "ERROR") throw io::InputError("<mpi>", 0, "rank 0 could not prepare the campaign");
  CampaignSummary summary;
  if (rank == 0) summary.notes = std::move(notes);  // said once, as the other lines are
  if (status == "DONE") {
    if (rank == 0) summary.message = fmt::format("campaign in {} is already complete\n", o.out);
    return summary;
  }
  std::vector<std::int64_t> todo;
  std::int64_t runs_already = 0;
  {
    std::istringstream in(status.substr(5));
    in >> runs_already;
    std::int64_t i = 0;
    while (in >> i) todo.push_back(i);
  }
  std::vector<std::int64_t> mine;
  std::int64_t remote_chunks = 0;
  for (std::size_t j = 0; j < todo.size(); ++j) {
    if (static_cast<int>(j % static_cast<std::size_t>(ranks)) == rank) {
      mine.push_back(todo[j]);
    } else {
      ++remote_chunks;
    }
  }

  // 3. Compute.
  Progress progress;
  progress.steps_per_run = plan.K;
  std::int64_t runs_owned = 0;
  for (std::int64_t i = owned.lo; i < owned.hi; ++i) runs_owned += plan.chunk_size(i);
  progress.runs_total = rank == 0 ? runs_owned : 0;
  progress.runs_already = runs_already;
  const fs::path chunks_dir = dir / kChunksDir;
  bool completed = true;
  if (rank != 0) {
    BlobQueue queue;
    std::exception_ptr err;
    std::thread compute([&] {
      try {
        compute_chunks(
            plan, *kernel, mine, o.threads, nullptr,
            [&](std::int64_t, const ChunkData&, std::string blob) { queue.push(std::move(blob)); },
            progress);
      } catch (...) {
        err = std::current_exception();
      }
      queue.close();
    });
    std::string blob;
    while (queue.pop(blob)) tr->send_to_root(blob);
    compute.join();
    if (err) std::rethrow_exception(err);
    return summary;
  }
  // The fold runs beside the computation: each chunk is folded, in chunk order, by the worker
  // (or, for another rank's chunk, the receiving thread) that finds it next in line
  // (docs/architecture.md, "The fold"). Chunks kept from an interrupted process are ready
  // from the start. Until complete() no output is in place; an interruption or error discards
  // what was folded.
  std::vector<fs::path> files;
  for (std::int64_t i = owned.lo; i < owned.hi; ++i) files.push_back(chunks_dir / chunk_name(i));
  detail::ChunkFold fold(plan, files, dir);
  {
    std::vector<bool> to_compute(files.size(), false);
    for (const std::int64_t c : todo) to_compute[static_cast<std::size_t>(c - owned.lo)] = true;
    for (std::size_t j = 0; j < files.size(); ++j)
      if (!to_compute[j]) fold.mark_ready(j, nullptr, false);
  }
  const auto fold_index = [&](std::int64_t c) { return static_cast<std::size_t>(c - owned.lo); };
  {
    ProgressLine line(progress, o.progress);
    const Deliver to_file = [&](std::int64_t c, const ChunkData& data, std::string blob) {
      write_atomic(chunks_dir / chunk_name(c), blob);
      blob = std::string();  // its memory is not needed while this thread folds
      fold.mark_ready(fold_index(c), &data);
    };
    std::exception_ptr err;
    std::thread compute([&] {
      try {
        completed = compute_chunks(plan, *kernel, mine, o.threads, tr ? nullptr : o.stop, to_file,
                                   progress);
      } catch (...) {
        err = std::current_exception();
      }
    });
    try {
      for (std::int64_t i = 0; i < remote_chunks; ++i) {
        const std::string blob = tr->receive();
        const ChunkData c = ChunkData::parse(blob, plan, "<mpi>");
        write_atomic(chunks_dir / chunk_name(c.index()), blob);
        progress.runs_done.fetch_add(c.runs());
        fold.mark_ready(fold_index(c.index()), &c);
      }
    } catch (...) {
      compute.join();
      throw;
    }
    compute.join();
    line.stop();
    if (err) std::rethrow_exception(err);
  }
  // A stop that came as the last run ended, after the workers last looked, is taken here.
  stops_taken.reset();
  if (o.stop != nullptr && tr == nullptr && o.stop->load()) completed = false;
  const double seconds = std::chrono::duration<double>(Clock::now() - progress.start).count();
  const std::int64_t computed_runs = progress.runs_done.load();
  if (!completed) {
    const auto present = list_chunks(chunks_dir);
    summary.outcome = io::Outcome::Stopped;
    summary.error = fmt::format(
        "{} of {} chunks are checkpointed in {}; rerun the same command with --resume to finish",
        present.size(), owned.hi - owned.lo, chunks_dir.string());
    return summary;
  }

  // 4. The rest of the fold, then the outputs into place.
  const double fold_seconds = fold.fold_seconds();
  nlohmann::json run = run_record(o.command, start_time);
  const double run_steps = static_cast<double>(computed_runs) * static_cast<double>(plan.K);
  const int batch = kernel->runs_per_batch();
  run["throughput"] = {{"runs_computed", computed_runs},
                       {"run_steps_computed", run_steps},
                       {"seconds", seconds},
                       {"fold_seconds_during_computation", fold_seconds},
                       {"run_steps_per_second", seconds > 0 ? run_steps / seconds : 0.0},
                       {"threads", o.threads},
                       {"processes", ranks},
                       {"runs_per_simd_batch", batch}};
  const auto fold_start = Clock::now();
  fold.complete(campaign_meta(plan, shard), std::move(run));
  release_free_memory();
  std::error_code ec;
  if (shard == nullptr) fs::remove_all(chunks_dir, ec);  // shards keep them for `cmkf merge`
  // Per run-step: the threads' time not spent folding (the fold's time is given apart).
  const double per =
      run_steps > 0 ? (seconds * o.threads * ranks - fold_seconds) * 1e9 / run_steps : 0.0;
  const double tail = std::chrono::duration<double>(Clock::now() - fold_start).count();
  summary.runs_computed = computed_runs;
  summary.run_steps_per_second = seconds > 0 ? run_steps / seconds : 0.0;
  summary.message = fmt::format(
      "campaign: {} runs x {} steps computed in {:.3g} s: {:.3g} run-steps/s ({} "
      "thread{} x {} process{}, {} run{} per SIMD batch, {:.0f} ns per run-step per "
      "thread); {:.3g} s of thread time folding meanwhile; outputs completed and written in "
      "{:.3g} s to {}\n",
      computed_runs, plan.K, seconds, summary.run_steps_per_second, o.threads,
      o.threads == 1 ? "" : "s", ranks, ranks == 1 ? "" : "es", batch, batch == 1 ? "" : "s", per,
      fold_seconds, tail, o.out);
  return summary;
}

io::CommandSummary run_merge(const MergeOptions& o) {
  const std::string start_time = detail::utc_now();
  if (o.inputs.empty()) throw io::InputError("<command line>", 0, "merge needs at least one DIR");
  if (o.out.empty()) throw io::InputError("<command line>", 0, "--out DIR is required");
  std::error_code ec;
  const fs::path out = o.out;
  io::refuse_output_in_inputs(o.out, o.inputs);
  const auto config_path = [&](std::size_t i) {
    return fs::path(o.inputs[i]) / kChunksDir / "config.json";
  };
  std::vector<nlohmann::json> configs;
  for (std::size_t i = 0; i < o.inputs.size(); ++i) {
    const std::string& in = o.inputs[i];
    const fs::path cfg = config_path(i);
    if (!fs::exists(cfg, ec))
      throw io::InputError(in, 0,
                       "holds no campaign checkpoints (.chunks/config.json): only campaigns run "
                       "with --shard keep them for merging");
    configs.push_back(read_json(cfg));
  }
  const std::string fp = required_text(configs[0], "fingerprint", config_path(0));
  for (std::size_t i = 1; i < configs.size(); ++i) {
    if (required_text(configs[i], "fingerprint", config_path(i)) != fp)
      throw io::InputError(
          config_path(i).string(), 0,
          fmt::format("configuration differs from that of {} ({}): shards of different "
                      "campaigns cannot be merged",
                      o.inputs[0],
                      first_difference(configs[0].value("config", nlohmann::json()),
                                       configs[i].value("config", nlohmann::json()))));
  }
  const Plan plan = detail::plan_from_checkpoint_config(configs[0], config_path(0).string());
  std::map<std::int64_t, std::pair<std::size_t, fs::path>> all;
  for (std::size_t i = 0; i < o.inputs.size(); ++i) {
    for (const auto& [c, path] : list_chunks(fs::path(o.inputs[i]) / kChunksDir)) {
      const auto [it, inserted] = all.emplace(c, std::make_pair(i, path));
      if (!inserted)
        throw io::InputError(path.string(), 0,
                         fmt::format("chunk {} ({}) is also in {}: the shards overlap", c,
                                     detail::run_range(plan, c), o.inputs[it->second.first]));
      if (c >= plan.chunks)
        throw io::InputError(path.string(), 0, "checkpoint beyond the campaign's chunks");
    }
  }
  std::vector<fs::path> files;
  for (std::int64_t c = 0; c < plan.chunks; ++c) {
    const auto it = all.find(c);
    if (it == all.end())
      throw io::InputError("<command line>", 0,
                       fmt::format("no input holds chunk {} ({}): a shard is missing or "
                                   "incomplete (resume it with --resume)",
                                   c, detail::run_range(plan, c)));
    // The chunk's own header must say it is chunk c of this configuration: a checkpoint
    // copied under another chunk's name would otherwise be merged as that chunk.
    check_chunk_header(it->second.second, plan, c);
    files.push_back(it->second.second);
  }
  // The folder is prepared as a campaign's is, under the same lock (.chunks/lock): a second
  // merge into it is refused at once, and after kill -9 --resume completes it (or finds it
  // complete). What this merge makes for itself, the folder included, is `work`'s: a merge
  // that fails or is stopped before its commit removes it (docs/robustness.md, "Signals").
  io::OutputDir work(out);
  const Prepared prep = prepare_dir(plan, out, o.resume, nullptr, {0, plan.chunks}, &work);
  io::CommandSummary summary;
  if (prep.state == DirState::Complete) {
    summary.message = fmt::format("merge in {} is already complete\n", o.out);
    return summary;
  }
  nlohmann::json run = run_record(o.command, start_time);
  nlohmann::json from = nlohmann::json::array();
  for (const auto& in : o.inputs) {
    nlohmann::json e{{"dir", in}};
    if (const fs::path cj = fs::path(in) / io::files::kCampaignJson; fs::exists(cj, ec))
      e["shard"] = read_json(cj).value("shard", nlohmann::json());
    if (const fs::path rj = fs::path(in) / io::files::kRunJson; fs::exists(rj, ec)) {
      const nlohmann::json j = read_json(rj);
      for (const char* key : {"host", "start_time", "end_time", "command", "throughput"})
        e[key] = j.value(key, nlohmann::json());
    }
    from.push_back(e);
  }
  run["merged_from"] = from;
  detail::fold_chunk_files(plan, files, out, campaign_meta(plan, nullptr), std::move(run));
  fs::remove_all(out / kChunksDir, ec);  // the lock and config.json of this merge
  summary.message =
      fmt::format("merge: {} chunks ({} runs) from {} director{} into {}\n", plan.chunks, plan.runs,
                  o.inputs.size(), o.inputs.size() == 1 ? "y" : "ies", o.out);
  return summary;
}

}  // namespace cmkf::mc
