// ns per run-step of the generic model kernel (model files) on models/seed-planar.toml (the
// seed's 6-state model with the seed's truth, seed::TruthSimulator), and of its filter alone.
//
//   BM_ModelKernel/<estimator>        truth + MultirateAdaptiveFilter + recording (a campaign's
//                                     cost per run-step, raw files off)
//   BM_MultirateFilter/{seed,fixed,ml} predict + update of the filter on recorded data
//
// Linked into cmkf_bench (campaign_bench.cpp holds BENCHMARK_MAIN); same counters.
#include <benchmark/benchmark.h>

#include <atomic>
#include <filesystem>

#include "bench_estimators.hpp"
#include "campaign_engine.hpp"
#include "cmkf/montecarlo/model_spec.hpp"
#include "cmkf/multirate_filter.hpp"
#include "cmkf/simulator.hpp"
#include "model_kernel.hpp"

namespace {

using namespace cmkf::mc;

// The shipped model file of the source tree the benchmark was built from.
std::string seed_model_file() {
  return (std::filesystem::path(CMKF_SOURCE_DIR) / "models" / "seed-planar.toml").string();
}

// 10-minute runs (6000 steps) recorded every 10 steps, no raw files.
Scenario model_bench_scenario(const char* estimator) {
  return load_scenario(seed_model_file(),
                       {"duration=600.0", "campaign.raw_runs=0", "campaign.runs=1000",
                        "campaign.chunk_runs=8", fmt::format("filter.estimator=\"{}\"", estimator)});
}

void model_counters(benchmark::State& state, double steps_per_iter) {
  const double steps = steps_per_iter * static_cast<double>(state.iterations());
  state.SetItemsProcessed(static_cast<std::int64_t>(steps));
  state.counters["ns_per_run_step"] = benchmark::Counter(
      steps * 1e-9, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_ModelKernel(benchmark::State& state, const char* estimator) {
  const Scenario s = model_bench_scenario(estimator);
  const detail::Plan plan = detail::make_plan(s);
  const auto kernel = detail::make_model_kernel(plan, CampaignOptions{});
  detail::ChunkData chunk(plan);
  std::atomic<std::int64_t> done{0};
  std::int64_t run = 0;
  for (auto _ : state) {
    if (run % plan.chunk_runs == 0) chunk.reset(run / plan.chunk_runs % plan.chunks);
    kernel->run_chunk(plan, chunk, chunk.first_run() + run % plan.chunk_runs, 1, nullptr, done);
    ++run;
    benchmark::DoNotOptimize(chunk.runs_text().data());
  }
  model_counters(state, static_cast<double>(plan.K + 1));
}
[[maybe_unused]] const bool kModelKernelRegistered =
    bench::register_per_estimator("BM_ModelKernel", BM_ModelKernel);

void BM_MultirateFilter(benchmark::State& state, const char* estimator) {
  const Scenario s = model_bench_scenario(estimator);
  const ModelSpec& spec = *s.model;
  // One run's data, recorded once.
  cmkf::seed::TruthSimulator sim(spec.seed_truth, 1, 0);
  std::vector<cmkf::VectorX> u, z{cmkf::VectorX(sim.fix())};
  for (std::int64_t k = 1; k <= s.steps(); ++k) {
    u.emplace_back(sim.advance());
    z.emplace_back(sim.fix());
  }
  const cmkf::MultirateAdaptiveFilter proto(spec.filter_model(), 1, estimator, spec.filter.theta,
                                            spec.filter_P0);
  cmkf::FilterContext c;
  c.dt = s.dt;
  c.x0 = spec.filter_x0;
  c.P0 = spec.filter_P0;
  c.theta0 = spec.filter.theta;
  double acc = 0.0;
  for (auto _ : state) {
    cmkf::MultirateAdaptiveFilter f(proto);
    f.start(c);
    f.update(z[0]);
    for (std::size_t k = 1; k < z.size(); ++k) {
      f.predict(u[k - 1]);
      f.update(z[k]);
    }
    acc += f.state()(0);
  }
  benchmark::DoNotOptimize(acc);
  model_counters(state, static_cast<double>(z.size()));
}
BENCHMARK_CAPTURE(BM_MultirateFilter, cm, "cm")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_MultirateFilter, fixed, "fixed")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_MultirateFilter, ml, "ml")->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
