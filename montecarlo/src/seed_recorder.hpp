#pragma once
// The seed kernel's recorder: feeds one run's StepViews (both axes in two SIMD lanes) into a
// ChunkData in the shared layout (seed_layout(): states r_x v_x b_x r_y v_y b_y, fixes r_x v_x
// r_y v_y, parameters S_v_x S_v_y): per-step sums at the recorded steps, blocks, checkpoints,
// whiteness, the run's row and the raw file. Specialised for the seed's decoupled axes so that
// recording costs a few ns per step; the generic model kernel has its own (model_kernel.hpp).
#include <cstdint>
#include <string>
#include <vector>

#include "campaign_engine.hpp"
#include "seed_kernel.hpp"

namespace cmkf::mc::detail {

/// Reused run after run: begin(), the kernel's steps, end().
class RunRecorder {
 public:
  explicit RunRecorder(const Plan& plan);

  void begin(std::int64_t run, ChunkData& chunk);
  void end();

  void operator()(const StepView& v) {
    const std::int64_t k = v.k;
    if (k > 0) {
      const double nees = v.nees[0] + v.nees[1];
      const double nis = v.nis[0] + v.nis[1];
      nees_sum_ += nees;
      nis_sum_ += nis;
      blk_nees_ += nees;
      blk_nis_ += nis;
      blk_r_ += v.nc_r;
      blk_v_ += v.nc_v;
      blk_b_ += v.nc_b;
      ++blk_n_;
      if (k == blk_end_) flush_block();
      if (k > plan_.white_start) whiteness(v);
    }
    if (k == next_rec_) record(v);
    if (k == next_ck_) checkpoint(v);
    if (raw_on_) raw_step(v);
    if (k == plan_.K) final_step(v);
  }

 private:
  static constexpr int kLags = io::kWhitenessLags;

  void flush_block();
  void whiteness(const StepView& v);
  void record(const StepView& v);
  void checkpoint(const StepView& v);
  void raw_step(const StepView& v);
  void raw_row(const StepView& row, const StepView* next);
  void final_step(const StepView& v);

  const Plan& plan_;
  const SumIndex ix_;
  std::string raw_header_;
  ChunkData* chunk_ = nullptr;
  std::int64_t run_ = 0;
  std::int64_t slot_ = 0;
  double nees_sum_ = 0.0, nis_sum_ = 0.0;
  // Current block.
  std::size_t blk_ = 0;
  std::int64_t blk_end_ = 0, blk_n_ = 0;
  double blk_nees_ = 0.0, blk_nis_ = 0.0;
  d2 blk_r_{}, blk_v_{}, blk_b_{};
  // Recorded steps and checkpoints.
  std::size_t rec_ = 0, ck_ = 0;
  std::int64_t next_rec_ = 0, next_ck_ = -1;
  std::vector<double> ck_values_;  ///< per checkpoint: theta per parameter, raw per parameter
  // Whiteness: ring of the last kLags normalised innovations.
  d2 ring_r_[kLags]{}, ring_v_[kLags]{};
  std::int64_t white_n_ = 0;
  int white_head_ = 0;  ///< white_n_ mod kLags
  d2 num_r_[kLags]{}, num_v_[kLags]{};
  d2 den_r_{}, den_v_{};
  d2 quad_r_{}, quad_v_{};  ///< sums of w^4 (kurtosis)
  // Final step and counters.
  std::int64_t inadmissible_ = 0;
  double final_err_[6]{}, final_sd_[6]{};
  // This run's rows of blocks.csv and its raw file (if raw_on_), kept here and handed to the
  // chunk by end(): the runs of a batch record side by side, the chunk takes them in run order.
  std::string blocks_;
  bool raw_on_ = false;
  std::string raw_;  ///< the row of step k waits for u_k
  StepView pending_{};
  bool have_pending_ = false;
};

/// Runs per batch of the seed kernel in campaigns: 4 where the CPU has AVX-512, 2 with AVX2,
/// else 1, unless set_seed_batch_runs chose (tests, benchmarks); a library estimator object
/// ("gls", "als", ...; "ml" runs in the lanes) runs one at a time unless chosen. Outputs do not
/// depend on it.
int seed_batch_runs();
/// 0: by the CPU (the default); 1, 2 or 4: that many. @throws cmkf::Error otherwise.
void set_seed_batch_runs(int runs);

/// The seed kernel as a campaign RunKernel (what make_seed_kernel returns).
class SeedRunKernel final : public RunKernel {
 public:
  explicit SeedRunKernel(const Scenario& s) : kernel_(s) {}
  const SeedKernel& kernel() const { return kernel_; }
  bool run_chunk(const Plan& plan, ChunkData& chunk, std::int64_t first_run, std::int64_t count,
                 const std::atomic<bool>* stop,
                 std::atomic<std::int64_t>& runs_done) const override;
  int runs_per_batch() const override;

 private:
  SeedKernel kernel_;
};

}  // namespace cmkf::mc::detail
