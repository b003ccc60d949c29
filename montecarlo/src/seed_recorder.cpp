#include "seed_recorder.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <cmath>
#include <limits>

#include "cmkf/constants.hpp"
#include "cmkf/error.hpp"

namespace cmkf::mc::detail {

namespace {}  // namespace

// --- RunRecorder -----------------------------------------------------------------------------

RunRecorder::RunRecorder(const Plan& plan)
    : plan_(plan), ix_{plan.layout.n()}, raw_header_(io::raw_header(plan.layout)) {
  CMKF_ENSURE(plan.layout.n() == 6 && plan.layout.m() == 4 && plan.layout.p() == 2 &&
                  plan.layout.lags == kLags,
              "the seed recorder needs the seed layout");
  ck_values_.assign(4 * plan.ck_steps.size(), kNaN);
}

[[gnu::noinline]] void RunRecorder::begin(std::int64_t run, ChunkData& chunk) {
  chunk_ = &chunk;
  run_ = run;
  slot_ = run - chunk.first_run();
  nees_sum_ = nis_sum_ = 0.0;
  blk_ = 0;
  blk_end_ = plan_.block_end.front();
  blk_n_ = 0;
  blk_nees_ = blk_nis_ = 0.0;
  blk_r_ = blk_v_ = blk_b_ = splat(0.0);
  rec_ = 0;
  next_rec_ = plan_.rec_steps.front();
  ck_ = 0;
  next_ck_ = plan_.ck_steps.empty() ? -1 : plan_.ck_steps.front();
  std::fill(ck_values_.begin(), ck_values_.end(), kNaN);
  for (int i = 0; i < kLags; ++i) {
    ring_r_[i] = ring_v_[i] = num_r_[i] = num_v_[i] = splat(0.0);
  }
  den_r_ = den_v_ = quad_r_ = quad_v_ = splat(0.0);
  white_n_ = 0;
  white_head_ = 0;
  inadmissible_ = 0;
  have_pending_ = false;
  blocks_.clear();
  raw_on_ = run < plan_.raw_runs;
  raw_.clear();
  if (raw_on_) {
    // About 550 bytes per row at full precision.
    raw_.reserve(static_cast<std::size_t>(plan_.K / plan_.raw_every + 2) * 560);
    raw_ = raw_header_;
    raw_.push_back('\n');
  }
}

[[gnu::noinline]] void RunRecorder::flush_block() {
  std::string& s = blocks_;
  const double n = static_cast<double>(blk_n_);
  fmt::format_to(std::back_inserter(s), "{},{},", run_, plan_.block_index[blk_]);
  cell(s, plan_.block_t0[blk_]);
  cell_sep(s, plan_.block_t1[blk_]);
  cell_sep(s, blk_nees_ / n);
  cell_sep(s, blk_nis_ / n);
  for (int a = 0; a < 2; ++a) {
    cell_sep(s, blk_r_[a] / n);
    cell_sep(s, blk_v_[a] / n);
    cell_sep(s, blk_b_[a] / n);
  }
  fmt::format_to(std::back_inserter(s), ",{}\n", blk_n_);
  ++blk_;
  blk_end_ = blk_ < plan_.block_end.size() ? plan_.block_end[blk_] : -1;
  blk_n_ = 0;
  blk_nees_ = blk_nis_ = 0.0;
  blk_r_ = blk_v_ = blk_b_ = splat(0.0);
}

void RunRecorder::whiteness(const StepView& v) {
  // rho_j(L) = sum_k w_j(k) w_j(k+L) / sum_k w_j(k)^2 over the window's steps.
  const d2 sq_r = v.w_r * v.w_r, sq_v = v.w_v * v.w_v;
  den_r_ += sq_r;
  den_v_ += sq_v;
  quad_r_ += sq_r * sq_r;
  quad_v_ += sq_v * sq_v;
  // The ring holds w(n - L) at (head - L) mod kLags, head = n mod kLags.
  const std::int64_t n = white_n_;
  const int lags = static_cast<int>(std::min<std::int64_t>(n, kLags));
  for (int L = 1; L <= lags; ++L) {
    const int j = white_head_ >= L ? white_head_ - L : white_head_ - L + kLags;
    num_r_[L - 1] += ring_r_[j] * v.w_r;
    num_v_[L - 1] += ring_v_[j] * v.w_v;
  }
  ring_r_[white_head_] = v.w_r;
  ring_v_[white_head_] = v.w_v;
  white_head_ = white_head_ + 1 == kLags ? 0 : white_head_ + 1;
  ++white_n_;
}

[[gnu::noinline]] void RunRecorder::record(const StepView& v) {
  double* s = chunk_->sums(rec_);
  s[SumIndex::nees()] += v.nees[0] + v.nees[1];
  if (v.k > 0) s[SumIndex::nis()] += v.nis[0] + v.nis[1];
  for (int a = 0; a < 2; ++a) {
    const double e[3] = {v.e_r[a], v.e_v[a], v.e_b[a]};
    const double p[3] = {v.p_rr[a], v.p_vv[a], v.p_bb[a]};
    const double nc[3] = {v.nc_r[a], v.nc_v[a], v.nc_b[a]};
    for (int c = 0; c < 3; ++c) {
      const int i = 3 * a + c;
      s[ix_.err(i)] += e[c];
      s[ix_.err2(i)] += e[c] * e[c];
      s[ix_.sd(i)] += std::sqrt(p[c]);
      s[ix_.nees_comp(i)] += nc[c];
    }
    chunk_->add_theta(rec_, a, slot_, v.theta[a], plan_.adaptive ? v.raw[a] > 0.0 : true);
  }
  ++rec_;
  next_rec_ = rec_ < plan_.rec_steps.size() ? plan_.rec_steps[rec_] : -1;
}

[[gnu::noinline]] void RunRecorder::checkpoint(const StepView& v) {
  while (ck_ < plan_.ck_steps.size() && plan_.ck_steps[ck_] == v.k) {
    ck_values_[4 * ck_] = v.theta[0];
    ck_values_[4 * ck_ + 1] = v.theta[1];
    ck_values_[4 * ck_ + 2] = v.raw[0];
    ck_values_[4 * ck_ + 3] = v.raw[1];
    ++ck_;
  }
  next_ck_ = ck_ < plan_.ck_steps.size() ? plan_.ck_steps[ck_] : -1;
}

[[gnu::noinline]] void RunRecorder::raw_step(const StepView& v) {
  if (have_pending_) {
    raw_row(pending_, &v);
    have_pending_ = false;
  }
  if (v.k % plan_.raw_every == 0 || v.k == plan_.K) {
    if (v.k == plan_.K) {
      raw_row(v, nullptr);
    } else {
      pending_ = v;
      have_pending_ = true;
    }
  }
}

[[gnu::noinline]] void RunRecorder::raw_row(const StepView& row, const StepView* next) {
  std::string& s = raw_;
  time_cell(s, static_cast<double>(row.k) * plan_.dt);
  for (int a = 0; a < 2; ++a) {
    cell_sep(s, row.x_r[a]);
    cell_sep(s, row.x_v[a]);
    cell_sep(s, row.x_b[a]);
  }
  for (int a = 0; a < 2; ++a) {
    cell_sep(s, row.xh_r[a]);
    cell_sep(s, row.xh_v[a]);
    cell_sep(s, row.xh_b[a]);
  }
  for (int a = 0; a < 2; ++a) {
    cell_sep(s, std::sqrt(row.p_rr[a]));
    cell_sep(s, std::sqrt(row.p_vv[a]));
    cell_sep(s, std::sqrt(row.p_bb[a]));
  }
  cell_sep(s, row.theta[0]);
  cell_sep(s, row.theta[1]);
  cell_sep(s, row.raw[0]);
  cell_sep(s, row.raw[1]);
  cell_sep(s, row.nees[0] + row.nees[1]);
  cell_sep(s, row.k > 0 ? row.nis[0] + row.nis[1] : kNaN);
  for (int a = 0; a < 2; ++a) {
    // Estimated acceleration u_k / T - b_hat_k minus the true a_k (u_k arrives with step k+1).
    cell_sep(s, next ? next->u[a] / plan_.dt - row.xh_b[a] - next->acc[a] : kNaN);
  }
  s.push_back('\n');
}

[[gnu::noinline]] void RunRecorder::final_step(const StepView& v) {
  for (int a = 0; a < 2; ++a) {
    final_err_[3 * a] = v.e_r[a];
    final_err_[3 * a + 1] = v.e_v[a];
    final_err_[3 * a + 2] = v.e_b[a];
    final_sd_[3 * a] = std::sqrt(v.p_rr[a]);
    final_sd_[3 * a + 1] = std::sqrt(v.p_vv[a]);
    final_sd_[3 * a + 2] = std::sqrt(v.p_bb[a]);
  }
  inadmissible_ = v.inadmissible_steps;
}

[[gnu::noinline]] void RunRecorder::end() {
  std::string& s = chunk_->runs_text();
  const double K = static_cast<double>(plan_.K);
  fmt::format_to(std::back_inserter(s), "{},{},{}", run_, plan_.seed, inadmissible_);
  cell_sep(s, nees_sum_ / K);
  cell_sep(s, nis_sum_ / K);
  for (int i = 0; i < 6; ++i) {
    cell_sep(s, final_err_[i]);
    cell_sep(s, final_sd_[i]);
  }
  for (double v : ck_values_) cell_sep(s, v);
  for (int j = 0; j < 4; ++j) {
    const int a = j / 2;
    const bool vel = j % 2 == 1;
    const double den = vel ? den_v_[a] : den_r_[a];
    for (int L = 1; L <= kLags; ++L) {
      const double num = vel ? num_v_[L - 1][a] : num_r_[L - 1][a];
      cell_sep(s, white_n_ > L && den > 0.0 ? num / den : kNaN);
    }
  }
  // Sample kurtosis n sum w^4 / (sum w^2)^2 per fix component over the same window; its mean
  // under white Gaussian innovations is 3n / (n + 2) (verification: kurtosis check).
  fmt::format_to(std::back_inserter(s), ",{}", white_n_);
  for (int j = 0; j < 4; ++j) {
    const int a = j / 2;
    const bool vel = j % 2 == 1;
    const double den = vel ? den_v_[a] : den_r_[a];
    const double quad = vel ? quad_v_[a] : quad_r_[a];
    cell_sep(s,
             white_n_ > 0 && den > 0.0 ? static_cast<double>(white_n_) * quad / (den * den) : kNaN);
  }
  s.push_back('\n');
  chunk_->blocks_text() += blocks_;
  if (raw_on_) chunk_->raw_text(run_) = std::move(raw_);
  chunk_->end_run();
}

// --- the seed kernel as a RunKernel -----------------------------------------------------------

namespace {

using BatchFn = bool (*)(const SeedKernel&, std::uint64_t, std::uint64_t, RunRecorder* const*,
                         const std::atomic<bool>*);

template <int W>
bool batch_baseline(const SeedKernel& kernel, std::uint64_t seed, std::uint64_t first_run,
                    RunRecorder* const* sinks, const std::atomic<bool>* stop) {
  return kernel.run_batch<W>(seed, first_run, sinks, stop);
}

// The batch compiled for wider vectors, chosen at run time (GCC on x86-64): the kernel and the
// recorder's per-step dispatch are inlined into each (flatten; the recorder's helpers are
// noinline, so the flattening stays small), so the lanes sit in 256- or 512-bit registers.
// The bits are the baseline's: the same IEEE operations per lane, no FMA (-ffp-contract=off).
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#define CMKF_BATCH_DISPATCH 1
// One batch per instruction set and its run-time check, from one ISA string: the target
// attribute takes a string literal, so a template over W cannot carry it.
#define CMKF_BATCH_FOR_ISA(isa, target_isa, W)                               \
  __attribute__((target(target_isa), flatten)) bool batch_##isa(             \
      const SeedKernel& kernel, std::uint64_t seed, std::uint64_t first_run, \
      RunRecorder* const* sinks, const std::atomic<bool>* stop) {            \
    return kernel.run_batch<W>(seed, first_run, sinks, stop);                \
  }                                                                          \
  bool has_##isa() { return __builtin_cpu_supports(target_isa) != 0; }
CMKF_BATCH_FOR_ISA(avx512, "avx512f", 4)
CMKF_BATCH_FOR_ISA(avx2, "avx2", 2)
#undef CMKF_BATCH_FOR_ISA
#endif

/// Runs `count` runs from `first_run`, W at a time in the kernel's lanes (`batch`) and the
/// rest one at a time; each run's recorder ends in run order, so the chunk is the same
/// whatever W.
template <int W>
bool run_runs(BatchFn batch, const SeedKernel& kernel, const Plan& plan, ChunkData& chunk,
              std::int64_t first_run, std::int64_t count, const std::atomic<bool>* stop,
              std::atomic<std::int64_t>& runs_done) {
  std::vector<RunRecorder> recs(W, RunRecorder(plan));
  RunRecorder* sinks[W];
  for (int j = 0; j < W; ++j) sinks[j] = &recs[static_cast<std::size_t>(j)];
  const std::int64_t end = first_run + count;
  std::int64_t r = first_run;
  for (; r + W <= end; r += W) {
    if (stop != nullptr && stop->load()) return false;
    for (int j = 0; j < W; ++j) sinks[j]->begin(r + j, chunk);
    if (!batch(kernel, plan.seed, static_cast<std::uint64_t>(r), sinks, stop)) return false;
    for (int j = 0; j < W; ++j) sinks[j]->end();
    runs_done.fetch_add(W);
  }
  for (; r < end; ++r) {
    if (stop != nullptr && stop->load()) return false;
    sinks[0]->begin(r, chunk);
    if (!kernel.run(plan.seed, static_cast<std::uint64_t>(r), *sinks[0], stop)) return false;
    sinks[0]->end();
    runs_done.fetch_add(1);
  }
  return true;
}

/// set_seed_batch_runs's choice; atomic because benchmarks set it from several threads.
std::atomic<int> g_batch_override{0};

using RunRunsFn = bool (*)(BatchFn, const SeedKernel&, const Plan&, ChunkData&, std::int64_t,
                           std::int64_t, const std::atomic<bool>*, std::atomic<std::int64_t>&);

/// A batch width: its driver, its baseline build and, where compiled, its wide build with the
/// CPU test that allows it.
struct BatchWidth {
  int runs;
  RunRunsFn run;
  BatchFn baseline;
  BatchFn wide;       ///< null: none
  bool (*cpu_has)();  ///< null: none
};

/// Widest first.
const BatchWidth kBatchWidths[] = {
#ifdef CMKF_BATCH_DISPATCH
    {4, &run_runs<4>, &batch_baseline<4>, &batch_avx512, &has_avx512},
    {2, &run_runs<2>, &batch_baseline<2>, &batch_avx2, &has_avx2},
#else
    {4, &run_runs<4>, &batch_baseline<4>, nullptr, nullptr},
    {2, &run_runs<2>, &batch_baseline<2>, nullptr, nullptr},
#endif
    {1, &run_runs<1>, &batch_baseline<1>, nullptr, nullptr},
};

bool wide_available(const BatchWidth& w) {
  if (w.wide == nullptr) return false;
  __builtin_cpu_init();
  return w.cpu_has();
}

}  // namespace

int seed_batch_runs() {
  if (const int chosen = g_batch_override.load(); chosen > 0) return chosen;
  for (const BatchWidth& w : kBatchWidths)
    if (wide_available(w)) return w.runs;
  return 1;
}

void set_seed_batch_runs(int runs) {
  CMKF_ENSURE(runs == 0 || runs == 1 || runs == 2 || runs == 4,
              "batch of {} runs: 0 (by the CPU), 1, 2 or 4", runs);
  g_batch_override.store(runs);
}

int SeedRunKernel::runs_per_batch() const {
  // The library's estimator objects (gls, als, ...) cost most of a step and keep per-run state
  // the lanes cannot share: batching them measured slower (the library "ml" object, 327 against
  // 265 ns per run-step), so they run one at a time unless a test or benchmark chose. "ml"
  // itself runs in the lanes (SeedKernel::vectorised).
  return g_batch_override.load() > 0 || kernel_.vectorised() ? seed_batch_runs() : 1;
}

bool SeedRunKernel::run_chunk(const Plan& plan, ChunkData& chunk, std::int64_t first_run,
                              std::int64_t count, const std::atomic<bool>* stop,
                              std::atomic<std::int64_t>& runs_done) const {
  const int runs = runs_per_batch();
  for (const BatchWidth& w : kBatchWidths) {
    if (w.runs != runs) continue;
    const BatchFn f = wide_available(w) ? w.wide : w.baseline;
    return w.run(f, kernel_, plan, chunk, first_run, count, stop, runs_done);
  }
  CMKF_ENSURE(false, "no batch of {} runs", runs);
  return false;
}

std::unique_ptr<RunKernel> make_seed_kernel(const Plan& plan) {
  return std::make_unique<SeedRunKernel>(plan.scenario);
}

}  // namespace cmkf::mc::detail
