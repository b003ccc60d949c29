#pragma once
// Internals of the campaign engine: the plan (what is recorded when), the per-chunk partial
// accumulator with its checkpoint file format, the interface of the kernels that fill it (the
// seed scenario's fast kernel, seed_recorder.hpp, and the generic model kernel,
// model_kernel.hpp), and the totals folded from the chunks in chunk order.
//
// Every name and size comes from the plan's io::CampaignLayout (the one campaign format,
// cmkf/format/campaign_format.hpp): n states, m measurement components, p noise parameters.
#include <atomic>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <memory>
#include <ostream>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <fmt/compile.h>
#include <fmt/format.h>

#include "cmkf/format/campaign_format.hpp"
#include "cmkf/format/file_records.hpp"
#include "cmkf/montecarlo/campaign.hpp"
#include "cmkf/montecarlo/scenario.hpp"
#include "cmkf/verification/streaming.hpp"

namespace cmkf::mc::detail {

/// Version of the checkpoint format and of the numerics behind it: chunks written by another
/// version are refused on --resume and by merge (3: generic layout, theta per parameter; 4:
/// the word-wise checksum, chunk_checksum; 5: covariance matching configured as "cm", the
/// same numbers: format/include/cmkf/format/estimator_name.hpp).
inline constexpr int kChunkFormatVersion = 5;

/// Sums kept per recorded step for n states: nees, nis, then per state err, err^2, sd, e^2/P.
inline std::size_t sums_per_step(int n) { return 2 + 4 * static_cast<std::size_t>(n); }

/// Offsets into ChunkData::sums(rec) for n states.
struct SumIndex {
  int n = 0;
  static constexpr int nees() { return 0; }
  static constexpr int nis() { return 1; }
  int err(int s) const { return 2 + s; }
  int err2(int s) const { return 2 + n + s; }
  int sd(int s) const { return 2 + 2 * n + s; }
  int nees_comp(int s) const { return 2 + 3 * n + s; }  ///< e_s^2 / P_ss
  int size() const { return 2 + 4 * n; }
};

struct Plan {
  Scenario scenario;          ///< scenario.model non-null for a model file
  io::CampaignLayout layout;  ///< names and sizes of every column
  std::string estimator;      ///< "cm", "ml", "fixed" or the user filter's name
  std::string filter_name;    ///< CampaignOptions::filter_name (empty: built-in filter)
  std::int64_t K = 0;         ///< base steps per run
  double dt = 0.0;            ///< base step, s
  int measure_every = 1;      ///< a measurement at the steps k % measure_every == 0
  std::int64_t runs = 0;
  std::uint64_t seed = 0;
  std::int64_t chunk_runs = 0;
  std::int64_t chunks = 0;
  bool adaptive = true;                   ///< the filter estimates theta
  std::vector<std::int64_t> rec_steps;    ///< ensemble.csv rows
  std::vector<std::int64_t> ck_steps;     ///< step in force at each checkpoint (t_k <= c)
  std::vector<std::int64_t> block_index;  ///< b of each block (covers t in (b B, (b+1) B])
  std::vector<std::int64_t> block_end;    ///< last step of each block
  std::vector<double> block_t0, block_t1;
  std::int64_t white_start = 0;  ///< whiteness uses the steps k > white_start
  std::int64_t raw_runs = 0;     ///< min(raw_runs, runs)
  std::int64_t raw_every = 1;
  nlohmann::json config;    ///< to_json(scenario) + "campaign" (+ "user_filter")
  io::CampaignInfo info;    ///< what campaign.json will say of the campaign (no config)
  nlohmann::json model;     ///< campaign.json "model": info.model_json()
  std::string fingerprint;  ///< canonical text of everything the numbers depend on
  std::uint64_t fingerprint_hash = 0;

  std::int64_t first_run(std::int64_t chunk) const { return chunk * chunk_runs; }
  std::int64_t chunk_size(std::int64_t chunk) const {
    return std::min(chunk_runs, runs - first_run(chunk));
  }
  /// Whether step k has a measurement (NIS, innovations).
  bool measured(std::int64_t k) const { return k % measure_every == 0; }
};

/// A user filter of a model-file campaign (CampaignOptions::filter_factory), as the plan
/// records it (config "user_filter"): merge and --resume rebuild the plan without the filter.
struct UserFilterInfo {
  std::string name;       ///< CampaignOptions::filter_name
  bool adaptive = false;  ///< it reports the model's parameters (FilterUnderTest::parameters)
};

/// The plan of scenario `s`, run by the user filter `user` (null: the built-in filter).
/// @throws io::InputError / cmkf::Error for configurations the engine cannot run.
Plan make_plan(const Scenario& s, const UserFilterInfo* user = nullptr);

/// What the numbers of scenario `s` run by `user` depend on, as text (Plan::fingerprint):
/// format version, engine, resolved scenario and [campaign] table, without where it was read.
std::string plan_fingerprint(const Scenario& s, const UserFilterInfo* user);

/// The scenario recorded as .chunks/config.json's "config" (values as recorded, not yet held
/// to any range: plan_from_checkpoint_config does that). @throws nlohmann::json::exception on a
/// missing key or a wrong type, io::InputError naming `file` for a malformed model record.
Scenario scenario_from_config(const nlohmann::json& config, const std::string& file);

/// The plan a checkpointed campaign was made from, rebuilt from its .chunks/config.json
/// document `doc` (parsed): "config" (to_json(scenario), "campaign", "user_filter"; a model
/// file's model from ModelSpec::to_json) must give "fingerprint" (plan_fingerprint) before any
/// of its values is used.
/// @throws io::InputError located at `file` (line 0) for any malformed, altered or unusable
///         record.
Plan plan_from_checkpoint_config(const nlohmann::json& doc, const std::string& file);

/// A user filter (CampaignOptions::filter_factory) checked before any work: it needs a name
/// and a model file; one filter, started as run 0 starts, tells whether it reports the model's
/// parameters (all of them: adaptive) or none.
/// @throws io::InputError otherwise.
UserFilterInfo probe_user_filter(const Scenario& s, const CampaignOptions& o);

/// 64-bit FNV-1a (checksums and fingerprints; not cryptographic).
std::uint64_t fnv1a(const void* data, std::size_t n, std::uint64_t h = 1469598103934665603ULL);

/// Checksum of a checkpoint file's bytes (detects corruption, not tampering): word-wise FNV-1a
/// in four chains, about 30 times faster than fnv1a on the megabytes of a chunk.
std::uint64_t chunk_checksum(const void* data, std::size_t n);

/// The histogram bin of a positive value: floor(log10(v) * kThetaBinsPerDecade), computed with
/// the deterministic log.
std::int32_t theta_bin(double v);

/// One entry of a run-length histogram: (bin, count), bins increasing. A bin whose count would
/// pass kMaxHistCount continues in the next entry (same bin): 8 bytes an entry keep the fold's
/// histograms at half the size of 64-bit counts (docs/architecture.md, "Memory").
using HistEntry = std::pair<std::int32_t, std::uint32_t>;
inline constexpr std::uint32_t kMaxHistCount = 0xFFFFFFFFu;

/// Merges `add` (sorted by bin) into `dst` (a histogram), through `scratch` (swapped with dst,
/// so capacities are reused): counts of equal bins add up exactly, to at most `max_count` an
/// entry. @pre max_count > 0; every count of `add` is positive.
void merge_histogram(std::vector<HistEntry>& dst, const std::vector<HistEntry>& add,
                     std::vector<HistEntry>& scratch, std::uint32_t max_count = kMaxHistCount);

/// Counts of consecutive bins in a window of at most `max_bins` bins, placed where the first
/// values fall and widened as later ones need: adding a value is an index, where a run-length
/// list costs a sort and a merge. The fold keeps one per cell for the bulk of the values and a
/// run-length list for what falls outside (docs/architecture.md, "Memory").
class BinWindow {
 public:
  /// A bin's count in the window (16 bits: the window's bins are mostly sparse).
  static constexpr std::uint32_t kMaxWindowCount = 0xFFFFu;
  explicit BinWindow(std::int32_t max_bins) : max_bins_(max_bins) {}
  /// Adds `count` to `bin` and returns true, unless the bin lies outside the widest window the
  /// values so far allow or is the lowest bin (non-positive values): then returns false and
  /// changes nothing (the caller keeps the value elsewhere). A bin whose count would pass
  /// kMaxWindowCount first appends what it holds to `spill` as an entry (a count larger than
  /// that goes to `spill` whole), so window and spill together hold every value.
  bool add(std::int32_t bin, std::uint32_t count, std::vector<HistEntry>& spill);
  /// Appends the non-empty bins, increasing, as run-length entries.
  void append_entries(std::vector<HistEntry>& out) const;
  /// Bins the window spans now (memory: 2 bytes each).
  std::size_t span() const { return counts_.size(); }

 private:
  std::int32_t max_bins_;
  std::int64_t lo_ = 0;  ///< bin of counts_[0]
  std::vector<std::uint16_t> counts_;
};

/// The q-quantile (q in (0, 1)) of the N values of histogram `h`: the ceil(q N)-th smallest,
/// located in its bin and interpolated geometrically by its rank inside the bin, clamped to the
/// exact extremes [lo, hi]; the lowest bin (non-positive values) reports lo. NaN if N = 0.
double histogram_quantile(const std::vector<HistEntry>& h, std::uint64_t N, double q, double lo,
                          double hi);

/// Appends a CSV cell: shortest round-trip text (io::format_double's, compiled format: the raw
/// files format ~20 million numbers per hour-long campaign), or nothing (an empty cell) when
/// not finite.
inline void cell(std::string& s, double v) {
  if (std::isfinite(v)) {
    char buf[48];
    char* end = fmt::format_to(buf, FMT_COMPILE("{}"), v);
    s.append(buf, end);
  }
}
inline void cell_sep(std::string& s, double v) {
  s.push_back(',');
  cell(s, v);
}
/// Times are printed with 12 significant digits (as `cmkf simulate` does): k dt carries
/// rounding noise in its last digits that would only obscure the files.
inline void time_cell(std::string& s, double t) {
  char buf[48];
  char* end = fmt::format_to(buf, FMT_COMPILE("{:.12g}"), t);
  s.append(buf, end);
}

/// One chunk's partial results: runs [first_run, first_run + runs), reduced in run order.
class ChunkData {
 public:
  ChunkData() = default;
  explicit ChunkData(const Plan& plan);

  void reset(std::int64_t index);
  std::int64_t index() const { return index_; }
  std::int64_t first_run() const { return first_run_; }
  std::int64_t runs() const { return runs_; }

  // --- filled by the kernels --------------------------------------------------------------
  /// The sums of recorded step `rec` (plan.rec_steps[rec]), SumIndex{plan.layout.n()} layout.
  double* sums(std::size_t rec) { return sums_.data() + rec * sums_per_step_; }
  /// theta of parameter `param` in force at recorded step `rec` of the run in `slot`
  /// (run - first_run()); `admissible`: its latest raw estimate was admissible.
  void add_theta(std::size_t rec, int param, std::int64_t slot, double theta, bool admissible);
  /// runs.csv / blocks.csv rows (io::runs_header / io::blocks_header columns).
  std::string& runs_text() { return runs_text_; }
  std::string& blocks_text() { return blocks_text_; }
  std::string& raw_text(std::int64_t run);  ///< a new raw file's text (header included by caller)
  void end_run() { ++runs_; }

  /// Sorts the histogram bins and lists the raw files for raw(); call once all runs are in.
  void finish();
  /// Checkpoint file contents (after finish()).
  std::string serialize(const Plan& plan) const;
  /// @throws io::InputError naming `source` if the blob is not a valid chunk of this plan.
  static ChunkData parse(const std::string& blob, const Plan& plan, const std::string& source);

  // --- read by Totals ----------------------------------------------------------------------
  const std::vector<double>& all_sums() const { return sums_; }
  const verification::Welford& theta(std::size_t rec, int param) const { return th_[at(rec, param)]; }
  std::uint32_t admissible(std::size_t rec, int param) const { return adm_[at(rec, param)]; }
  double theta_min(std::size_t rec, int param) const { return min_[at(rec, param)]; }
  double theta_max(std::size_t rec, int param) const { return max_[at(rec, param)]; }
  /// Run-length histogram of (rec, param): pairs (bin, count), bins increasing.
  std::pair<const HistEntry*, std::size_t> histogram(std::size_t rec, int param) const;
  const std::string& runs_text() const { return runs_text_; }
  const std::string& blocks_text() const { return blocks_text_; }
  /// Raw files: views into raw_text()'s strings after finish(), or, of a parsed chunk, into
  /// the blob given to parse() (keep it alive).
  const std::vector<std::pair<std::int64_t, std::string_view>>& raw() const { return raw_view_; }

 private:
  std::size_t at(std::size_t rec, int param) const {
    return rec * np_ + static_cast<std::size_t>(param);
  }
  std::size_t nrec_ = 0;
  std::size_t np_ = 0;
  std::size_t sums_per_step_ = 0;
  std::int64_t chunk_runs_ = 0;
  std::int64_t index_ = -1;
  std::int64_t first_run_ = 0;
  std::int64_t runs_ = 0;
  std::vector<double> sums_;
  std::vector<verification::Welford> th_;  ///< [rec][param]
  std::vector<std::uint32_t> adm_;
  std::vector<double> min_, max_;
  std::vector<std::int32_t> bins_;  ///< [rec][param][slot] while filling
  std::vector<std::uint32_t> hist_offset_;
  std::vector<HistEntry> hist_;
  std::string runs_text_, blocks_text_;
  std::vector<std::pair<std::int64_t, std::string>> raw_;
  std::vector<std::pair<std::int64_t, std::string_view>> raw_view_;
};

/// What computes runs into a chunk: the seed scenario's fast kernel (make_seed_kernel) or the
/// generic model kernel (make_model_kernel, model_kernel.hpp).
class RunKernel {
 public:
  virtual ~RunKernel() = default;
  /// Computes runs [first_run, first_run + count) into `chunk` (reset by the caller), in run
  /// order: per run its sums/theta at the recorded steps, its runs.csv row, its blocks.csv
  /// rows, its raw file if run < plan.raw_runs, then chunk.end_run() and
  /// runs_done.fetch_add(1). Polls `stop` (may be null) before each run.
  /// Called concurrently from worker threads, each with its own chunk: per-call state only.
  /// @return false if `stop` interrupted it (the chunk is then discarded).
  virtual bool run_chunk(const Plan& plan, ChunkData& chunk, std::int64_t first_run,
                         std::int64_t count, const std::atomic<bool>* stop,
                         std::atomic<std::int64_t>& runs_done) const = 0;
  /// Runs computed together in SIMD lanes (the throughput line and run.json report it).
  virtual int runs_per_batch() const { return 1; }
};

/// The seed scenario's kernel (plan.scenario.model null).
std::unique_ptr<RunKernel> make_seed_kernel(const Plan& plan);

/// Running totals over chunks, folded in chunk order.
class Totals {
 public:
  explicit Totals(const Plan& plan);
  void add(const ChunkData& c);
  std::int64_t runs() const { return runs_; }
  /// ensemble.csv (header and rows), after the last add(). Call once.
  void write_ensemble(io::RecordedWriter& out);

 private:
  /// Histogram entries a cell keeps unmerged (memory: 8 bytes each per cell).
  static constexpr std::size_t kMaxPending = 8;
  /// Width of a cell's BinWindow: 5.12 decades of theta at most, 1 KB.
  static constexpr std::int32_t kWindowBins = 512;
  /// Merges pending_[i] into hist_[i] through `scratch`.
  void compact(std::size_t i, std::vector<HistEntry>& scratch);
  /// Merges pending_ and the windows into hist_ (once, before the quantiles).
  void finish_histograms();
  /// ensemble.csv's rows of recorded steps [rec_begin, rec_end), after finish_histograms.
  std::string ensemble_rows(std::size_t rec_begin, std::size_t rec_end) const;

  const Plan& plan_;
  std::size_t np_ = 0;
  std::int64_t runs_ = 0;
  std::vector<double> sums_;
  std::vector<verification::Welford> th_;
  std::vector<std::uint64_t> adm_;
  std::vector<double> min_, max_;
  std::vector<BinWindow> window_;             ///< per cell, most of its values
  std::vector<std::vector<HistEntry>> hist_;  ///< per cell, the values outside its window
  /// compact()'s merge buffer, swapped with each merged histogram: capacities are reused, so
  /// the fold allocates only while histograms grow.
  std::vector<HistEntry> merged_;
  /// Per cell: chunks' run-length lists not yet merged, in arrival order.
  std::vector<std::vector<HistEntry>> pending_;
};

/// Runs of chunk range [first, last) as text "a-b" for messages.
std::string run_range(const Plan& plan, std::int64_t chunk);

}  // namespace cmkf::mc::detail
