#pragma once
// Shared by the benchmarks: one benchmark per estimator of MultirateAdaptiveFilter, named
// "BM_Name/estimator", in milliseconds of real time.
#include <benchmark/benchmark.h>

#include <string>

namespace cmkf::mc::bench {

// The baseline "fixed" first: an estimator's cost is the difference to it.
inline constexpr const char* kBenchEstimators[] = {"fixed", "cm",        "ml", "gls",
                                                   "als",   "sage_husa", "vb"};

// Registers fn(state, estimator) for each estimator; true, for a namespace-scope initializer
// (registered before BENCHMARK_MAIN runs, as the BENCHMARK macros are).
template <class Fn>
bool register_per_estimator(const char* name, Fn fn) {
  for (const char* e : kBenchEstimators)
    benchmark::RegisterBenchmark((std::string(name) + "/" + e).c_str(), fn, e)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  return true;
}

}  // namespace cmkf::mc::bench
