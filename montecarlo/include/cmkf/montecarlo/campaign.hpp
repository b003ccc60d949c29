#pragma once
/// @file campaign.hpp
/// Monte Carlo campaigns: `cmkf campaign` and `cmkf merge`.
///
/// A campaign runs `runs` independent runs of the configured scenario. Run r (0-based) is a
/// pure function of (campaign seed, r) and the resolved configuration: its truth is
/// cmkf::seed::TruthSimulator(truth, seed, r) bit for bit (so `cmkf simulate --seed S --run r`
/// reproduces it) and the filter sees only that run's fixes and IMU samples.
///
/// Exactness. Runs are grouped in fixed chunks of `campaign.chunk_runs` consecutive runs. A
/// chunk is reduced in run order into a partial accumulator and checkpointed atomically
/// (DIR/.chunks/chunk_NNNNNN.bin, temp file + rename); the outputs are the fold of the chunk
/// partials in chunk order. Threads, shards, MPI ranks and resumption only decide who computes
/// which chunk and when, never the order of any floating-point operation, so the CSV outputs are
/// byte-identical for any --threads, any --shard split followed by `cmkf merge`, any number of
/// MPI ranks, and any interruption followed by --resume.
///
/// A model file (Scenario::model non-null) runs through the generic model kernel: its truth
/// from the model's equations, its filter the built-in multi-rate adaptive filter or a user's
/// cmkf::FilterUnderTest (CampaignOptions::filter_factory), with the same exactness.
///
/// Outputs: campaign.json, ensemble.csv, runs.csv, blocks.csv, raw/run_NNNN.csv, in the one
/// campaign format of cmkf/format/campaign_format.hpp (every column named from the model's
/// layout; docs/cli.md, "Campaign outputs" documents them).
#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "cmkf/filter_under_test.hpp"
#include "cmkf/format/campaign_format.hpp"
#include "cmkf/format/command_summary.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/montecarlo/scenario.hpp"

namespace cmkf::mc {

/// A run of the seed kernel looks at CampaignOptions::stop every this many steps (a power of
/// two; its steps take tens to hundreds of ns, so a stop lands within milliseconds at no cost).
/// A model file's run looks at every step: its step's cost grows with the model (milliseconds
/// for 150 states), and dwarfs a relaxed load (docs/robustness.md, "Signals").
inline constexpr std::int64_t kStopPollSteps = 4096;

/// `--shard K/M`: shard K (0-based) of M. Shard K computes chunks [K n / M, (K+1) n / M) of the
/// campaign's n chunks.
struct Shard {
  int index = 0;
  int count = 1;
};

/// Parses "K/M" (integers, 0 <= K < M). @throws io::InputError at `<command line>:0`.
Shard parse_shard(const std::string& text);

/// Message passing between the processes of one campaign (MPI ranks). Only the main thread of
/// each process calls it. nullptr everywhere means a single process.
class Transport {
 public:
  virtual ~Transport() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  /// Rank 0's `value` on every rank.
  virtual std::string broadcast(const std::string& value) = 0;
  /// From a rank > 0 to rank 0.
  virtual void send_to_root(const std::string& blob) = 0;
  /// On rank 0: the next blob any rank sent.
  virtual std::string receive() = 0;
  /// Logical AND of `ok` over all ranks (collective).
  virtual bool all_ok(bool ok) = 0;
};

/// Which implementation runs a traced run (trace_run; campaigns always use Fast).
enum class Engine {
  Fast,       ///< per-axis 3-state filters and estimators in two SIMD lanes (the default)
  Reference,  ///< cmkf::AdaptiveKalmanFilter<6, 4, 2> with the 6-state estimator
};

/// Where a campaign's computation stands (CampaignOptions::progress).
struct CampaignProgress {
  std::int64_t runs_done = 0;         ///< runs checkpointed before this session plus those computed
  std::int64_t runs_total = 0;        ///< runs this campaign (or shard) must have
  double run_steps_per_second = 0.0;  ///< this session's
  double seconds_left = 0.0;          ///< estimated; NaN until a run has ended
  bool finished = false;              ///< the last call: the computation has ended
};

struct CampaignOptions {
  std::string scenario = "seed";  ///< "seed" or a TOML file
  std::vector<std::string> sets;  ///< --set KEY=VALUE overlays, in order
  std::optional<std::int64_t> runs;
  std::optional<std::uint64_t> seed;
  int threads = 1;
  std::string shard;      ///< "K/M", empty for the whole campaign
  bool resume = false;    ///< continue the campaign in `out` (or start it if there is none)
  /// Called about every 250 ms while the runs are computed (rank 0), from a thread of the
  /// campaign's own, and once more with `finished` set when they end: a front end's progress
  /// line (the CLI draws one when stderr is a terminal). Empty: none.
  std::function<void(const CampaignProgress&)> progress;
  std::string out;
  std::vector<std::string> command;  ///< argv, recorded in campaign.json
  /// Polled within each run (kStopPollSteps); when it becomes true the campaign
  /// stops, abandons the runs in progress, keeps every completed chunk, and returns
  /// io::Outcome::Stopped. From the folder's preparation to the end of the computation a stop is
  /// the campaign's (io::StopsTakenByWork): the caller sets this flag, then calls
  /// io::stop_on_signal (docs/robustness.md, "Signals").
  const std::atomic<bool>* stop = nullptr;
  Transport* transport = nullptr;
  /// A user filter for a model-file campaign (docs/verify-your-filter.md): when set, every run
  /// uses a fresh filter from this factory instead of the built-in multi-rate adaptive filter
  /// of filter.estimator (the factory is called concurrently from the worker threads). Seed
  /// scenarios refuse it: their fast kernel has its own filter.
  cmkf::FilterFactory filter_factory;
  /// The user filter's name, recorded as the campaign's estimator in campaign.json and part of
  /// the configuration (--resume and merge compare it); required with filter_factory.
  std::string filter_name;
};

/// What a campaign did (its message: the throughput line, or that it was already complete).
struct CampaignSummary : io::CommandSummary {
  std::int64_t runs_computed = 0;     ///< in this process and session
  double run_steps_per_second = 0.0;  ///< this session's, all threads and processes
};

/// Runs (or resumes) a campaign. Outcome Done, or Stopped after `stop` (its checkpoints intact:
/// --resume finishes it). On an MPI rank other than 0 the summary is empty.
/// @throws io::InputError for every user error (nothing that looks complete is left behind).
CampaignSummary run_campaign(const CampaignOptions& o);

/// What `cmkf plan` predicts from: the campaign of scenario `s` before it runs (its model's
/// matrices, steps, checkpoints and whiteness window, the filter's P0 and its initial error's
/// covariance). A scenario whose truth the matrices do not describe (a heavy-tailed VRW, delayed
/// fixes) or whose filter adapts its noise parameters is refused.
/// @throws io::InputError naming the key that makes the campaign unplannable.
io::PlannedCampaign planned_campaign(const Scenario& s);

struct MergeOptions {
  std::vector<std::string> inputs;  ///< shard directories (campaigns run with --shard)
  std::string out;
  /// Continue a merge into `out` that was interrupted (kill -9), or find it complete: as a
  /// campaign's --resume; without it a folder holding any of a campaign's files is refused.
  bool resume = false;
  std::vector<std::string> command;
};

/// Merges shards into the single-campaign outputs, byte-identical to one run.
/// @throws io::InputError if the inputs have different configurations, overlap, or miss chunks.
io::CommandSummary run_merge(const MergeOptions& o);

/// One step of one run as the engine computes it (tools and tests). Indices: states r_x, v_x,
/// b_x, r_y, v_y, b_y; w: fix components r_x, v_x, r_y, v_y.
struct RunStep {
  std::int64_t k = 0;
  std::array<double, 6> truth{}, estimate{}, variance{};
  double nees = 0.0;          ///< 6-state NEES
  double nis = 0.0;           ///< 4-dof NIS (NaN at k = 0)
  std::array<double, 4> w{};  ///< L^-1 nu, S = L L^T (NaN at k = 0)
  std::array<double, 2> theta{}, theta_raw{};
  std::int64_t inadmissible_steps = 0;
};

/// The first min(max_steps, steps) + 1 steps (all when max_steps < 0) of run `run`.
std::vector<RunStep> trace_run(const Scenario& s, std::uint64_t seed, std::uint64_t run,
                               Engine engine = Engine::Fast, std::int64_t max_steps = -1);

/// Histogram of ensemble.csv's theta quantiles: 100 log-spaced bins per decade.
inline constexpr int kThetaBinsPerDecade = 100;

}  // namespace cmkf::mc
