// ns per run-step of the seed scenario's campaign pipeline, and of its parts.
//
//   cmkf_bench --benchmark_filter=Pipeline     the full per-run pipeline (what campaigns pay)
//   BM_Pipeline/threads:2                       two threads, each on its own runs (real time)
//   BM_Chunks/{cm,fixed,ml}/W                   whole chunks through the campaign's RunKernel,
//                                               W runs per SIMD batch (0: what the CPU picks,
//                                               the campaign's default); threads:2 as above
//   BM_KernelOnly/{fixed,cm,ml,gls,als,sage_husa,vb}
//                                               truth + filter + estimator, no accumulators
//   BM_Normals                                  the batched normal generator (8 per step)
//   BM_ReferencePipeline                        TruthSimulator + AdaptiveKalmanFilter<6,4,2>
//
// The counter `ns_per_run_step` is real time per run-step per thread; `run_steps/s` is the
// aggregate throughput of all threads.
#include <benchmark/benchmark.h>

#include <atomic>

#include "bench_estimators.hpp"
#include "campaign_engine.hpp"
#include "cmkf/adaptive_filter.hpp"
#include "cmkf/covariance_matching.hpp"
#include "cmkf/montecarlo/campaign.hpp"
#include "cmkf/simulator.hpp"
#include "seed_kernel.hpp"
#include "seed_recorder.hpp"

namespace {

using namespace cmkf::mc;

// A 10-minute run of the seed scenario (6000 steps), recorded every 10 steps, no raw files.
Scenario bench_scenario() {
  return load_scenario("seed", {"duration=600.0", "campaign.raw_runs=0", "campaign.runs=1000"});
}

void set_counters(benchmark::State& state, double steps_per_iter) {
  const double steps = steps_per_iter * static_cast<double>(state.iterations());
  state.SetItemsProcessed(static_cast<std::int64_t>(steps));
  state.counters["run_steps/s"] = benchmark::Counter(steps, benchmark::Counter::kIsRate);
  state.counters["ns_per_run_step"] =
      benchmark::Counter(steps * 1e-9, benchmark::Counter::kIsRate | benchmark::Counter::kInvert |
                                           benchmark::Counter::kAvgThreads);
}

void BM_Pipeline(benchmark::State& state) {
  static const Scenario s = bench_scenario();
  static const detail::Plan plan = detail::make_plan(s);
  static const detail::SeedKernel kernel(s);
  detail::ChunkData chunk(plan);
  detail::RunRecorder rec(plan);
  std::int64_t run = 1000 * state.thread_index();
  for (auto _ : state) {
    if ((run % plan.chunk_runs) == 0) chunk.reset(run / plan.chunk_runs % plan.chunks);
    // Slot within a chunk: keep runs inside the chunk the recorder writes to.
    const std::int64_t r = chunk.first_run() + (run % plan.chunk_runs);
    rec.begin(r, chunk);
    kernel.run(plan.seed, static_cast<std::uint64_t>(run), rec);
    rec.end();
    ++run;
    if ((run % plan.chunk_runs) == 0) {
      chunk.finish();
      benchmark::DoNotOptimize(chunk.runs_text().data());
    }
  }
  set_counters(state, static_cast<double>(plan.K + 1));
}
BENCHMARK(BM_Pipeline)->Unit(benchmark::kMillisecond)->UseRealTime()->Threads(1)->Threads(2);

// The campaign's own path: SeedRunKernel::run_chunk over whole chunks, W runs per batch.
void BM_Chunks(benchmark::State& state, const char* estimator) {
  Scenario s = bench_scenario();
  s.filter.estimator = estimator;
  s.filter.estimators = {estimator};
  const detail::Plan plan = detail::make_plan(s);
  const detail::SeedRunKernel kernel(plan.scenario);
  detail::set_seed_batch_runs(static_cast<int>(state.range(0)));
  detail::ChunkData chunk(plan);
  std::atomic<std::int64_t> done{0};
  std::int64_t c = state.thread_index();
  std::int64_t runs = 0;
  for (auto _ : state) {
    const std::int64_t index = c % plan.chunks;
    chunk.reset(index);
    kernel.run_chunk(plan, chunk, plan.first_run(index), plan.chunk_size(index), nullptr, done);
    chunk.finish();
    benchmark::DoNotOptimize(chunk.runs_text().data());
    runs += plan.chunk_size(index);
    ++c;
  }
  detail::set_seed_batch_runs(0);
  set_counters(state, static_cast<double>(plan.K + 1) * static_cast<double>(runs) /
                          static_cast<double>(state.iterations()));
}
#define CMKF_BENCH_CHUNKS(name)             \
  BENCHMARK_CAPTURE(BM_Chunks, name, #name) \
      ->Arg(1)                              \
      ->Arg(2)                              \
      ->Arg(4)                              \
      ->Arg(0)                              \
      ->Unit(benchmark::kMillisecond)       \
      ->UseRealTime()                       \
      ->Threads(1);                         \
  BENCHMARK_CAPTURE(BM_Chunks, name, #name) \
      ->Arg(0)                              \
      ->Unit(benchmark::kMillisecond)       \
      ->UseRealTime()                       \
      ->Threads(2)
CMKF_BENCH_CHUNKS(cm);
CMKF_BENCH_CHUNKS(fixed);
CMKF_BENCH_CHUNKS(ml);

struct NullSink {
  double acc = 0.0;
  void operator()(const detail::StepView& v) { acc += v.nees[0] + v.nis[1]; }
};

// The estimator's cost is the difference to BM_KernelOnly/fixed.
void BM_KernelOnly(benchmark::State& state, const char* estimator) {
  Scenario s = bench_scenario();
  s.filter.estimator = estimator;
  s.filter.estimators = {estimator};
  const detail::SeedKernel kernel(s);
  NullSink sink;
  std::uint64_t run = 0;
  for (auto _ : state) kernel.run(1, run++, sink);
  benchmark::DoNotOptimize(sink.acc);
  set_counters(state, static_cast<double>(kernel.steps() + 1));
}
[[maybe_unused]] const bool kKernelOnlyRegistered =
    bench::register_per_estimator("BM_KernelOnly", BM_KernelOnly);

void BM_Normals(benchmark::State& state) {
  cmkf::NormalStream x({1, 0, 0}), y({1, 0, 1});
  double acc = 0.0;
  constexpr int kSteps = 6000;
  for (auto _ : state) {
    for (int k = 0; k < kSteps; ++k) {
      const double* a = x.take4();
      const double* b = y.take4();
      acc += a[0] + a[3] + b[1] + b[2];
    }
  }
  benchmark::DoNotOptimize(acc);
  set_counters(state, kSteps);
}
BENCHMARK(BM_Normals)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_ReferencePipeline(benchmark::State& state) {
  const Scenario s = load_scenario("seed", {"duration=60.0"});
  std::uint64_t run = 0;
  for (auto _ : state) {
    const auto steps = trace_run(s, 1, run++, Engine::Reference);
    benchmark::DoNotOptimize(steps.data());
  }
  set_counters(state, static_cast<double>(s.steps() + 1));
}
BENCHMARK(BM_ReferencePipeline)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
