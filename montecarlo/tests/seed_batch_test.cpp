// SIMD across runs: the seed kernel's batches of 2 and 4 runs give each run exactly the views
// it gets on its own (every field, bit for bit), for every estimator path and the faults that
// change the random-number consumption; and a campaign's outputs are byte-identical whatever
// the batch width the CPU dispatch picks.
#include <gtest/gtest.h>

#include <fmt/core.h>

#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "campaign_test_support.hpp"
#include "cmkf/error.hpp"
#include "cmkf/montecarlo/campaign.hpp"
#include "seed_kernel.hpp"
#include "seed_recorder.hpp"

namespace {

using cmkf::mc::detail::d2;
using cmkf::mc::detail::SeedKernel;
using cmkf::mc::detail::StepView;

struct Trace {
  std::vector<StepView> steps;
  void operator()(const StepView& v) { steps.push_back(v); }
};

bool same_bits(const d2& a, const d2& b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// Every field of two views, bit for bit (NaN before the first raw estimate included).
::testing::AssertionResult SameView(const StepView& a, const StepView& b) {
  const std::pair<const char*, std::pair<const d2*, const d2*>> fields[] = {
      {"x_r", {&a.x_r, &b.x_r}},    {"x_v", {&a.x_v, &b.x_v}},       {"x_b", {&a.x_b, &b.x_b}},
      {"xh_r", {&a.xh_r, &b.xh_r}}, {"xh_v", {&a.xh_v, &b.xh_v}},    {"xh_b", {&a.xh_b, &b.xh_b}},
      {"e_r", {&a.e_r, &b.e_r}},    {"e_v", {&a.e_v, &b.e_v}},       {"e_b", {&a.e_b, &b.e_b}},
      {"p_rr", {&a.p_rr, &b.p_rr}}, {"p_vv", {&a.p_vv, &b.p_vv}},    {"p_bb", {&a.p_bb, &b.p_bb}},
      {"nc_r", {&a.nc_r, &b.nc_r}}, {"nc_v", {&a.nc_v, &b.nc_v}},    {"nc_b", {&a.nc_b, &b.nc_b}},
      {"nees", {&a.nees, &b.nees}}, {"nis", {&a.nis, &b.nis}},       {"w_r", {&a.w_r, &b.w_r}},
      {"w_v", {&a.w_v, &b.w_v}},    {"theta", {&a.theta, &b.theta}}, {"raw", {&a.raw, &b.raw}},
      {"u", {&a.u, &b.u}},          {"acc", {&a.acc, &b.acc}},
  };
  if (a.k != b.k) return ::testing::AssertionFailure() << "k " << a.k << " vs " << b.k;
  if (a.inadmissible_steps != b.inadmissible_steps)
    return ::testing::AssertionFailure() << "inadmissible_steps at k " << a.k;
  for (const auto& [name, p] : fields) {
    if (!same_bits(*p.first, *p.second))
      return ::testing::AssertionFailure()
             << name << " at k " << a.k << ": " << (*p.first)[0] << ", " << (*p.first)[1] << " vs "
             << (*p.second)[0] << ", " << (*p.second)[1];
  }
  return ::testing::AssertionSuccess();
}

// Each run of a batch of W from `kernel` against the run alone from `reference` (by default
// the same kernel), every field of every step bit for bit.
template <int W>
void expect_batch_equals_single(const SeedKernel& kernel, std::uint64_t seed,
                                std::uint64_t first_run, const std::string& what,
                                const SeedKernel* reference = nullptr) {
  std::vector<Trace> batch(W);
  Trace* sinks[W];
  for (int j = 0; j < W; ++j) sinks[j] = &batch[static_cast<std::size_t>(j)];
  kernel.run_batch<W>(seed, first_run, sinks);
  for (int j = 0; j < W; ++j) {
    Trace single;
    (reference != nullptr ? *reference : kernel)
        .run(seed, first_run + static_cast<std::uint64_t>(j), single);
    const auto& got = batch[static_cast<std::size_t>(j)].steps;
    ASSERT_EQ(got.size(), single.steps.size()) << what;
    ASSERT_EQ(got.size(), static_cast<std::size_t>(kernel.steps() + 1)) << what;
    for (std::size_t k = 0; k < got.size(); ++k)
      ASSERT_TRUE(SameView(got[k], single.steps[k]))
          << what << ", batch of " << W << ", lane-run " << j << " (run " << first_run + j << ")";
  }
}

void expect_all_widths(const std::vector<std::string>& sets, const std::string& what) {
  std::vector<std::string> all{"duration=300.0"};
  all.insert(all.end(), sets.begin(), sets.end());
  const SeedKernel kernel(cmkf::mc::load_scenario("seed", all));
  expect_batch_equals_single<2>(kernel, 11, 0, what);
  expect_batch_equals_single<4>(kernel, 11, 5, what);
}

TEST(SeedBatch, EachRunOfABatchIsItsSingleRunBitForBit) {
  expect_all_widths({}, "cm estimator");
  expect_all_widths({"filter.estimator=\"fixed\"", "filter.S_v0=[1e-6,1e-6]"}, "fixed");
  // Asymmetric axes catch a mix-up of lanes between axes or runs.
  expect_all_widths({"truth.S_v=[4e-6,0.5e-6]", "filter.S_v0=[1e-6,3e-6]",
                     "filter.tau=[1000.0,7200.0]", "filter.R_diag=[4e-8,1e-6,1e-8,9e-6]"},
                    "asymmetric axes");
}

TEST(SeedBatch, LibraryEstimatorsAndFaultsToo) {
  expect_all_widths({"filter.estimator=\"ml\""}, "ml");
  expect_all_widths({"filter.estimator=\"sage_husa\""}, "sage_husa");
  // Five normals per VRW sample and a delay line of fixes.
  expect_all_widths({"truth.vrw_shape=\"student_t4\"", "truth.fix_delay=3"}, "faults");
}

// "ml" runs its recursion in the lanes (ml_axis_step.hpp): every run of a batch of 1, 2 and 4
// equals the library's SeedMlEstimator called per run (EstimatorPath::Library), bit for bit.
template <int W>
void expect_ml_lanes_equal_library(const std::vector<std::string>& sets, const std::string& what) {
  std::vector<std::string> all{"duration=300.0", "filter.estimator=\"ml\""};
  all.insert(all.end(), sets.begin(), sets.end());
  const auto scenario = cmkf::mc::load_scenario("seed", all);
  const SeedKernel lanes(scenario);
  const SeedKernel library(scenario, cmkf::mc::detail::EstimatorPath::Library);
  ASSERT_TRUE(lanes.vectorised());
  ASSERT_FALSE(library.vectorised());
  expect_batch_equals_single<W>(lanes, 21, 3, what, &library);
  // The estimate moved: the comparison is of an adapting estimator, not of S_v0 held.
  Trace one;
  lanes.run(21, 3, one);
  EXPECT_NE(one.steps.back().theta[0], one.steps.front().theta[0]) << what;
}

TEST(SeedBatch, MlInTheLanesIsTheLibraryEstimatorBitForBit) {
  const std::vector<std::string> asymmetric{"truth.S_v=[4e-6,0.5e-6]", "filter.S_v0=[1e-6,3e-6]",
                                            "filter.tau=[1000.0,7200.0]",
                                            "filter.R_diag=[4e-8,1e-6,1e-8,9e-6]"};
  expect_ml_lanes_equal_library<1>({}, "ml");
  expect_ml_lanes_equal_library<2>({}, "ml");
  expect_ml_lanes_equal_library<4>({}, "ml");
  expect_ml_lanes_equal_library<2>(asymmetric, "ml, asymmetric axes");
  expect_ml_lanes_equal_library<4>(asymmetric, "ml, asymmetric axes");
  expect_ml_lanes_equal_library<4>({"truth.vrw_shape=\"student_t4\"", "truth.fix_delay=3"},
                                   "ml, faults");
}

TEST(SeedBatch, TheBatchIsNotTheSameRunRepeated) {
  // The comparison above would pass if every lane ran run first_run: the runs must differ.
  const SeedKernel kernel(cmkf::mc::load_scenario("seed", {"duration=10.0"}));
  std::vector<Trace> batch(2);
  Trace* sinks[2] = {&batch[0], &batch[1]};
  kernel.run_batch<2>(3, 0, sinks);
  EXPECT_FALSE(SameView(batch[0].steps.back(), batch[1].steps.back()));
}

// A campaign with `extra` settings at batch widths 1, 2, 4 and the CPU's choice: the same bytes.
// The CPU's choice runs the batch compiled for its vector extension (seed_recorder.cpp), the
// others the baseline build, so this compares instruction sets too.
void expect_width_independent(const std::vector<std::string>& extra, const std::string& name) {
  namespace fs = std::filesystem;
  cmkf::mc::testing::TempDir d("cmkf_batch_", name);
  const auto campaign = [&](int width, const fs::path& out) {
    cmkf::mc::detail::set_seed_batch_runs(width);
    cmkf::mc::CampaignOptions o;
    // 13 runs in chunks of 5: whole batches and a remainder run one at a time.
    o.sets = {"duration=120.0",       "campaign.runs=13",     "campaign.seed=5",
              "campaign.raw_runs=3",  "campaign.raw_every=1", "campaign.block=30.0",
              "campaign.chunk_runs=5"};
    o.sets.insert(o.sets.end(), extra.begin(), extra.end());
    o.threads = 2;
    o.out = out.string();
    o.command = {"cmkf", "campaign", "(test)"};
    const cmkf::io::Outcome rc = cmkf::mc::run_campaign(o).outcome;
    cmkf::mc::detail::set_seed_batch_runs(0);
    return rc;
  };
  ASSERT_EQ(campaign(1, d / "w1"), cmkf::io::Outcome::Done);
  for (int w : {2, 4, 0}) {
    // (The path's name is formatted, not concatenated: GCC 12's -Wrestrict misfires on the
    // inlined concatenation.)
    const fs::path out = d / fmt::format("w{}", w);
    ASSERT_EQ(campaign(w, out), cmkf::io::Outcome::Done) << name << ", width " << w;
    cmkf::mc::testing::expect_same_outputs(d / "w1", out, 3);
  }
}

TEST(SeedBatch, CampaignBytesDoNotDependOnTheBatchWidth) {
  expect_width_independent({}, "cm");
  expect_width_independent({"filter.estimator=\"fixed\"", "filter.S_v0=[1e-6,1e-6]"}, "fixed");
  expect_width_independent({"filter.estimator=\"ml\""}, "ml");
  // The faults: a delay line of fixes and five normals per VRW sample.
  expect_width_independent({"truth.fix_delay=2", "truth.vrw_shape=\"student_t4\""}, "faults");
  EXPECT_THROW(cmkf::mc::detail::set_seed_batch_runs(3), cmkf::Error);
}

}  // namespace
