// The campaign engine in-process: outputs against direct computation from traced runs, and
// byte-identity for 1 vs 2 threads, for shards merged vs one campaign, and after an
// interruption followed by --resume; configuration mismatches are located errors.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "campaign_dir.hpp"
#include "campaign_test_support.hpp"
#include "cmkf/format/campaign_format.hpp"
#include "cmkf/format/csv.hpp"
#include "cmkf/format/estimator_name.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/format/sha256.hpp"
#include "cmkf/montecarlo/campaign.hpp"
#include "cmkf/seed_model.hpp"

namespace {

using cmkf::mc::testing::expect_same_outputs;
using cmkf::mc::testing::slurp;
using cmkf::mc::testing::TempDir;

namespace fs = std::filesystem;
using cmkf::io::InputError;
using cmkf::io::Outcome;
using cmkf::mc::CampaignOptions;

// 40 runs x 120 s in 10 chunks of 4, three raw files of every step, 30 s blocks.
const std::vector<std::string> kSets{"duration=120.0",
                                     "campaign.runs=40",
                                     "campaign.seed=7",
                                     "campaign.raw_runs=3",
                                     "campaign.raw_every=1",
                                     "campaign.block=30.0",
                                     "campaign.checkpoints=[0.25,10.0,60.0,119.95]"};

Outcome campaign(const fs::path& out, std::vector<std::string> extra = {}, int threads = 1,
                 const std::string& shard = "", bool resume = false,
                 const std::atomic<bool>* stop = nullptr) {
  CampaignOptions o;
  o.sets = kSets;
  o.sets.insert(o.sets.end(), extra.begin(), extra.end());
  o.threads = threads;
  o.shard = shard;
  o.resume = resume;
  o.out = out.string();
  o.stop = stop;
  o.command = {"cmkf", "campaign", "(test)"};
  return cmkf::mc::run_campaign(o).outcome;
}

// A CSV table whose empty cells read as NaN.
struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  std::size_t col(const std::string& name) const {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) throw std::runtime_error("no column " + name);
    return static_cast<std::size_t>(it - header.begin());
  }
  double at(std::size_t row, const std::string& name) const { return rows.at(row).at(col(name)); }
};

// The library's reader of numeric CSV with any header: every row as long as the header, empty
// cells NaN, every other cell a finite number.
Table load(const fs::path& p) {
  cmkf::io::CsvTable t = cmkf::io::read_csv_any(p.string());
  return {std::move(t.header), std::move(t.rows)};
}

::testing::AssertionResult Rel(const char* what, double got, double want, double tol) {
  if (std::isnan(got) && std::isnan(want)) return ::testing::AssertionSuccess();
  const double d = std::abs(got - want);
  if (d <= tol * std::max(std::abs(want), 1e-300)) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << what << ": got " << got << ", expected " << want
                                       << ", relative difference " << d / std::abs(want);
}

TEST(Campaign, ThreadsOneAndTwoGiveIdenticalBytes) {
  TempDir d("cmkf_campaign_", "threads");
  ASSERT_EQ(campaign(d / "t1", {}, 1), Outcome::Done);
  ASSERT_EQ(campaign(d / "t2", {}, 2), Outcome::Done);
  expect_same_outputs(d / "t1", d / "t2", 3);
  EXPECT_TRUE(fs::exists(d / "t1" / "campaign.json"));
  EXPECT_FALSE(fs::exists(d / "t1" / ".chunks")) << "a whole campaign keeps no checkpoints";
}

// Covariance matching's old name "seed" runs "cm" (docs/cli.md, "Estimator names"): the same
// data bytes and fingerprint, "cm" recorded (the overrides keep what was given), one note.
TEST(Campaign, TheOldEstimatorNameGivesTheBytesOfCm) {
  TempDir d("cmkf_campaign_", "old_name");
  CampaignOptions o;
  o.sets = kSets;
  o.sets.push_back("filter.estimator=\"seed\"");
  o.threads = 2;
  o.out = (d / "seed").string();
  o.command = {"cmkf", "campaign", "(test)"};
  const cmkf::mc::CampaignSummary summary = cmkf::mc::run_campaign(o);
  ASSERT_EQ(summary.outcome, Outcome::Done);
  EXPECT_EQ(summary.notes, std::vector<std::string>{cmkf::io::old_estimator_name_note()});
  ASSERT_EQ(campaign(d / "cm", {"filter.estimator=\"cm\""}), Outcome::Done);
  const auto files = cmkf::io::data_files_present(d / "cm");
  ASSERT_EQ(files, cmkf::io::data_files_present(d / "seed"));
  ASSERT_EQ(files.size(), 6u);
  for (const auto& f : files) EXPECT_TRUE(slurp(d / "cm" / f) == slurp(d / "seed" / f)) << f;
  const auto old = nlohmann::json::parse(slurp(d / "seed" / "campaign.json"));
  const auto cm = nlohmann::json::parse(slurp(d / "cm" / "campaign.json"));
  EXPECT_EQ(old["model"]["estimator"], "cm");
  EXPECT_EQ(old["config"]["filter"]["estimator"], "cm");
  EXPECT_EQ(old["fingerprint"], cm["fingerprint"]);
  EXPECT_EQ(old["model"], cm["model"]);
}

TEST(Campaign, ShardsMergedGiveIdenticalBytes) {
  TempDir d("cmkf_campaign_", "shards");
  ASSERT_EQ(campaign(d / "one", {}, 2), Outcome::Done);
  for (int k = 0; k < 3; ++k)
    ASSERT_EQ(campaign(d / fmt::format("s{}", k), {}, 1, fmt::format("{}/3", k)), Outcome::Done);
  EXPECT_TRUE(fs::exists(d / "s1" / ".chunks" / "config.json"));
  cmkf::mc::MergeOptions m;
  m.inputs = {(d / "s2").string(), (d / "s0").string(), (d / "s1").string()};
  m.out = (d / "merged").string();
  ASSERT_EQ(cmkf::mc::run_merge(m).outcome, cmkf::io::Outcome::Done);
  expect_same_outputs(d / "one", d / "merged", 3);
  // A shard's own outputs cover its runs only.
  const Table r1 = load(d / "s1" / "runs.csv");
  ASSERT_FALSE(r1.rows.empty());
  EXPECT_GT(r1.at(0, "run"), 0.0);
}

TEST(Campaign, MergeRefusesOverlapsGapsAndForeignShards) {
  TempDir d("cmkf_campaign_", "merge_errors");
  ASSERT_EQ(campaign(d / "a0", {}, 1, "0/2"), Outcome::Done);
  ASSERT_EQ(campaign(d / "a0bis", {}, 1, "0/2"), Outcome::Done);
  ASSERT_EQ(campaign(d / "b1", {"filter.S_v0=[3e-6,3e-6]"}, 1, "1/2"), Outcome::Done);
  cmkf::mc::MergeOptions m;
  m.out = (d / "out").string();
  const auto expect_error = [&](std::vector<std::string> in, const std::string& fragment) {
    m.inputs = std::move(in);
    try {
      cmkf::mc::run_merge(m);
      ADD_FAILURE() << "merge accepted; expected an error containing '" << fragment << "'";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(d / "out" / "ensemble.csv"));
  };
  expect_error({(d / "a0").string(), (d / "a0bis").string()}, "overlap");
  expect_error({(d / "a0").string()}, "no input holds chunk 5");
  expect_error({(d / "a0").string(), (d / "b1").string()}, "filter.S_v0");
}

// What an interrupted or failed campaign left in DIR besides its checkpoints (the fold runs
// during the computation: none of its partial files may stay).
std::vector<std::string> left_besides_checkpoints(const fs::path& dir) {
  std::vector<std::string> left;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const fs::path rel = fs::relative(e.path(), dir);
    if (*rel.begin() != ".chunks") left.push_back(rel.string());
  }
  std::sort(left.begin(), left.end());
  return left;
}

TEST(Campaign, InterruptedThenResumedGivesIdenticalBytes) {
  TempDir d("cmkf_campaign_", "resume");
  ASSERT_EQ(campaign(d / "ref", {}, 1), Outcome::Done);
  // Stopped before any chunk: nothing but checkpoints, then --resume completes it.
  std::atomic<bool> stop{true};
  EXPECT_EQ(campaign(d / "a", {}, 2, "", false, &stop), Outcome::Stopped);
  EXPECT_FALSE(fs::exists(d / "a" / "ensemble.csv"));
  EXPECT_FALSE(fs::exists(d / "a" / "campaign.json"));
  EXPECT_TRUE(fs::exists(d / "a" / ".chunks" / "config.json"));
  EXPECT_EQ(campaign(d / "a", {}, 1, "", true), Outcome::Done);
  expect_same_outputs(d / "ref", d / "a", 3);
  // Stopped part-way at several moments (wherever the stop lands, the result is the same).
  for (int delay_ms : {5, 20, 60}) {
    const fs::path out = d / fmt::format("b{}", delay_ms);
    std::atomic<bool> later{false};
    std::thread t([&] {
      std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
      later.store(true);
    });
    const Outcome rc = campaign(out, {}, 2, "", false, &later);
    t.join();
    EXPECT_TRUE(rc == Outcome::Done || rc == Outcome::Stopped);
    if (rc != Outcome::Done) {
      EXPECT_EQ(left_besides_checkpoints(out), std::vector<std::string>{}) << out;
      EXPECT_EQ(campaign(out, {}, 2, "", true), Outcome::Done);
    }
    expect_same_outputs(d / "ref", out, 3);
  }
  // Resuming a complete campaign is a no-op.
  EXPECT_EQ(campaign(d / "a", {}, 1, "", true), Outcome::Done);
  expect_same_outputs(d / "ref", d / "a", 3);
}

// A kept checkpoint whose body was altered is found when the fold reaches it, by whichever
// thread folds it while the other chunks are computed: an error naming the file, and no
// output left behind.
TEST(Campaign, AnAlteredKeptChunkStopsTheFoldAndLeavesNoOutputs) {
  TempDir d("cmkf_campaign_", "altered_chunk");
  ASSERT_EQ(campaign(d / "whole", {}, 1, "0/2"), Outcome::Done);  // a shard keeps its checkpoints
  const std::string name = cmkf::mc::detail::chunk_name(2);
  std::string bytes = slurp(d / "whole" / ".chunks" / name);
  ASSERT_GT(bytes.size(), 1000u);
  bytes[bytes.size() / 2] = static_cast<char>(bytes[bytes.size() / 2] ^ 0x10);
  for (const int threads : {1, 2}) {
    const fs::path out = d / fmt::format("t{}", threads);
    std::atomic<bool> stop{true};
    ASSERT_EQ(campaign(out, {}, threads, "0/2", false, &stop), Outcome::Stopped);
    std::ofstream(out / ".chunks" / name, std::ios::binary) << bytes;
    try {
      campaign(out, {}, threads, "0/2", true);
      ADD_FAILURE() << "an altered checkpoint was folded";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
    EXPECT_EQ(left_besides_checkpoints(out), std::vector<std::string>{}) << out;
  }
}

TEST(Campaign, ConfigurationMismatchesAreErrors) {
  TempDir d("cmkf_campaign_", "mismatch");
  std::atomic<bool> stop{true};
  EXPECT_EQ(campaign(d / "a", {}, 1, "", false, &stop), Outcome::Stopped);
  const auto expect_error = [&](const std::function<void()>& f, const std::string& where,
                                const std::string& fragment) {
    try {
      f();
      ADD_FAILURE() << "accepted; expected an error containing '" << fragment << "'";
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(where), std::string::npos) << what;
      EXPECT_NE(what.find(fragment), std::string::npos) << what;
      EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    }
  };
  expect_error([&] { campaign(d / "a", {"filter.tau=[1000.0,1000.0]"}, 1, "", true); },
               "config.json:0", "filter.tau");
  expect_error([&] { campaign(d / "a", {}, 1, "0/2", true); }, "config.json:0", "shard");
  expect_error([&] { campaign(d / "a", {}, 1); }, (d / "a").string(), "--resume");
  ASSERT_EQ(campaign(d / "a", {}, 1, "", true), Outcome::Done);
  expect_error([&] { campaign(d / "a", {"campaign.runs=41"}, 1, "", true); }, "campaign.json:0",
               "campaign.runs");
  expect_error([&] { campaign(d / "c", {}, 1, "20/30"); }, "<command line>:0", "chunks");
  expect_error([&] { campaign(d / "c", {}, 0); }, "<command line>:0", "--threads");
  EXPECT_FALSE(fs::exists(d / "c"));
}

// Direct computation from the traced runs (the same kernel, one run at a time).
TEST(Campaign, OutputsAgreeWithDirectComputation) {
  TempDir d("cmkf_campaign_", "direct");
  ASSERT_EQ(campaign(d / "c", {}, 2), Outcome::Done);
  const auto s = cmkf::mc::load_scenario("seed", kSets);
  const std::int64_t K = s.steps();
  const std::size_t N = static_cast<std::size_t>(s.campaign.runs);
  std::vector<std::vector<cmkf::mc::RunStep>> runs;
  for (std::size_t r = 0; r < N; ++r) runs.push_back(cmkf::mc::trace_run(s, 7, r));
  const char* states[] = {"r_x", "v_x", "b_x", "r_y", "v_y", "b_y"};

  // runs.csv: time averages, final errors, checkpoints, whiteness.
  const Table rt = load(d / "c" / "runs.csv");
  ASSERT_EQ(rt.rows.size(), N);
  const std::int64_t kw = K / 6;  // whiteness after the first sixth of the run
  for (std::size_t r = 0; r < N; ++r) {
    const auto& tr = runs[r];
    double nees = 0.0, nis = 0.0;
    for (std::int64_t k = 1; k <= K; ++k) {
      nees += tr[static_cast<std::size_t>(k)].nees;
      nis += tr[static_cast<std::size_t>(k)].nis;
    }
    EXPECT_EQ(rt.at(r, "run"), static_cast<double>(r));
    EXPECT_EQ(rt.at(r, "seed"), 7.0);
    EXPECT_EQ(rt.at(r, "nees_avg"), nees / static_cast<double>(K));
    EXPECT_EQ(rt.at(r, "nis_avg"), nis / static_cast<double>(K));
    EXPECT_EQ(rt.at(r, "inadmissible_steps"), static_cast<double>(tr.back().inadmissible_steps));
    for (int i = 0; i < 6; ++i) {
      const auto u = static_cast<std::size_t>(i);
      EXPECT_EQ(rt.at(r, std::string("final_err_") + states[i]),
                tr.back().estimate[u] - tr.back().truth[u]);
      EXPECT_EQ(rt.at(r, std::string("final_sd_") + states[i]), std::sqrt(tr.back().variance[u]));
    }
    // Checkpoints: the S_v in force at the last step with t_k <= c.
    const std::pair<const char*, std::size_t> cks[] = {
        {"0.25", 2}, {"10", 100}, {"60", 600}, {"119.95", 1199}};
    for (const auto& [c, k] : cks) {
      EXPECT_EQ(rt.at(r, std::string("theta_S_v_x@") + c), tr[k].theta[0]) << c;
      EXPECT_EQ(rt.at(r, std::string("theta_S_v_y@") + c), tr[k].theta[1]) << c;
      const double raw = rt.at(r, std::string("theta_raw_S_v_x@") + c);
      if (std::isnan(tr[k].theta_raw[0])) {
        EXPECT_TRUE(std::isnan(raw));
      } else {
        EXPECT_EQ(raw, tr[k].theta_raw[0]);
      }
    }
    // Whiteness: sum_k w(k) w(k+L) / sum_k w(k)^2 over k > K/6; kurtosis over the same steps.
    const char* comps[] = {"r_x", "v_x", "r_y", "v_y"};
    EXPECT_EQ(rt.at(r, "white_steps"), static_cast<double>(K - kw));
    for (std::size_t j = 0; j < 4; ++j) {
      double den = 0.0, quad = 0.0;
      for (std::int64_t k = kw + 1; k <= K; ++k) {
        den += std::pow(tr[static_cast<std::size_t>(k)].w[j], 2);
        quad += std::pow(tr[static_cast<std::size_t>(k)].w[j], 4);
      }
      EXPECT_TRUE(Rel("kurt", rt.at(r, fmt::format("kurt_{}", comps[j])),
                      static_cast<double>(K - kw) * quad / (den * den), 1e-12));
      for (int L = 1; L <= 5; ++L) {
        double num = 0.0;
        for (std::int64_t k = kw + 1; k + L <= K; ++k)
          num += tr[static_cast<std::size_t>(k)].w[j] * tr[static_cast<std::size_t>(k + L)].w[j];
        EXPECT_TRUE(Rel("rho", rt.at(r, fmt::format("rho_{}_{}", comps[j], L)), num / den, 1e-12));
      }
    }
  }

  // ensemble.csv: Monte Carlo means across runs at every recorded step.
  const Table et = load(d / "c" / "ensemble.csv");
  ASSERT_EQ(et.rows.size(), static_cast<std::size_t>(K / 10 + 1));
  const double bin = std::pow(10.0, 1.0 / cmkf::mc::kThetaBinsPerDecade);
  for (std::size_t row = 0; row < et.rows.size(); ++row) {
    const auto k = static_cast<std::size_t>(et.at(row, "step"));
    EXPECT_EQ(k, 10 * row);
    EXPECT_EQ(et.at(row, "runs"), static_cast<double>(N));
    double nees = 0.0, nis = 0.0;
    std::vector<double> sv;
    double e2[6] = {}, sd[6] = {};
    for (std::size_t r = 0; r < N; ++r) {
      const auto& st = runs[r][k];
      nees += st.nees;
      nis += st.nis;
      sv.push_back(st.theta[0]);
      for (std::size_t i = 0; i < 6; ++i) {
        e2[i] += std::pow(st.estimate[i] - st.truth[i], 2);
        sd[i] += std::sqrt(st.variance[i]);
      }
    }
    const double n = static_cast<double>(N);
    EXPECT_TRUE(Rel("nees_mean", et.at(row, "nees_mean"), nees / n, 1e-12));
    if (k == 0) {
      EXPECT_TRUE(std::isnan(et.at(row, "nis_mean"))) << "NIS is undefined at k = 0";
    } else {
      EXPECT_TRUE(Rel("nis_mean", et.at(row, "nis_mean"), nis / n, 1e-12));
    }
    for (std::size_t i = 0; i < 6; ++i) {
      EXPECT_TRUE(Rel("err_rms", et.at(row, std::string("err_rms_") + states[i]),
                      std::sqrt(e2[i] / n), 1e-12));
      EXPECT_TRUE(
          Rel("sd_mean", et.at(row, std::string("sd_mean_") + states[i]), sd[i] / n, 1e-12));
    }
    double mean = 0.0;
    for (double v : sv) mean += v;
    mean /= n;
    double var = 0.0;
    for (double v : sv) var += (v - mean) * (v - mean);
    EXPECT_TRUE(Rel("theta_mean", et.at(row, "theta_mean_S_v_x"), mean, 1e-12));
    // The SD to 1e-9 of the mean (Welford's and the two-pass sum round differently).
    EXPECT_NEAR(et.at(row, "theta_sd_S_v_x"), std::sqrt(var / (n - 1)), 1e-9 * mean) << "step " << k;
    std::sort(sv.begin(), sv.end());
    EXPECT_EQ(et.at(row, "theta_min_S_v_x"), sv.front());
    EXPECT_EQ(et.at(row, "theta_max_S_v_x"), sv.back());
    // Quantiles: the ceil(q N)-th smallest value, to within one bin of the histogram.
    for (const auto& [name, q] : {std::pair{"theta_q05_S_v_x", 5}, {"theta_q50_S_v_x", 50}, {"theta_q95_S_v_x", 95}}) {
      const double exact = sv[static_cast<std::size_t>((q * N + 99) / 100) - 1];
      const double got = et.at(row, name);
      EXPECT_LE(got, exact * bin) << name << " at step " << k;
      EXPECT_GE(got, exact / bin) << name << " at step " << k;
    }
  }

  // blocks.csv: per-run 30 s averages (4 blocks of 300 steps).
  const Table bt = load(d / "c" / "blocks.csv");
  ASSERT_EQ(bt.rows.size(), 4 * N);
  for (std::size_t row = 0; row < bt.rows.size(); ++row) {
    const auto r = static_cast<std::size_t>(bt.at(row, "run"));
    const auto b = static_cast<std::int64_t>(bt.at(row, "block"));
    EXPECT_EQ(bt.at(row, "steps"), 300.0);
    EXPECT_EQ(bt.at(row, "t_start"), 30.0 * static_cast<double>(b));
    double nees = 0.0;
    for (std::int64_t k = 300 * b + 1; k <= 300 * (b + 1); ++k)
      nees += runs[r][static_cast<std::size_t>(k)].nees;
    EXPECT_EQ(bt.at(row, "nees_avg"), nees / 300.0);
  }

  // raw/run_0001.csv: every step of run 1.
  const Table raw = load(d / "c" / "raw" / "run_0001.csv");
  ASSERT_EQ(raw.rows.size(), static_cast<std::size_t>(K + 1));
  for (std::size_t k = 0; k < raw.rows.size(); k += 97) {
    const auto& st = runs[1][k];
    for (std::size_t i = 0; i < 6; ++i) {
      EXPECT_EQ(raw.at(k, std::string("true_") + states[i]), st.truth[i]);
      EXPECT_EQ(raw.at(k, std::string("est_") + states[i]), st.estimate[i]);
      EXPECT_EQ(raw.at(k, std::string("sd_") + states[i]), std::sqrt(st.variance[i]));
    }
    EXPECT_EQ(raw.at(k, "theta_S_v_y"), st.theta[1]);
    EXPECT_EQ(raw.at(k, "nees"), st.nees);
  }
  EXPECT_TRUE(std::isnan(raw.at(static_cast<std::size_t>(K), "acc_err_x")));
}

// The message of a configuration mismatch names the key and both values, also for an element
// appended to a list (its patch path ".../-" is in neither document).
TEST(CampaignDir, FirstDifferenceNamesTheKeyAndBothValues) {
  using cmkf::mc::detail::first_difference;
  const auto a = nlohmann::json::parse(R"({"overrides": ["x=1"], "dt": 0.1})");
  const auto b = nlohmann::json::parse(R"({"overrides": ["x=1", "y=2"], "dt": 0.1})");
  EXPECT_EQ(first_difference(a, b), R"(overrides: ["x=1"] vs ["x=1","y=2"])");
  EXPECT_EQ(first_difference(b, a), R"(overrides.1: "y=2" vs (absent))");
  EXPECT_EQ(first_difference(a, nlohmann::json::parse(R"({"overrides": ["x=1"], "dt": 0.2})")),
            "dt: 0.1 vs 0.2");
  EXPECT_EQ(first_difference(a, a), "the same configuration, written by another version of cmkf");
}

TEST(Campaign, CampaignJsonRecordsConfigurationAndProvenance) {
  TempDir d("cmkf_campaign_", "json");
  ASSERT_EQ(campaign(d / "c", {}, 1), Outcome::Done);
  const auto j = nlohmann::json::parse(slurp(d / "c" / "campaign.json"));
  EXPECT_EQ(j["format"], std::string(cmkf::io::kCampaignFormat));
  EXPECT_EQ(j["config"]["campaign"]["runs"], 40);
  EXPECT_EQ(j["config"]["campaign"]["block"], 30.0);
  EXPECT_EQ(j["config"]["duration"], 120.0);
  EXPECT_EQ(j["seed"], 7);
  EXPECT_TRUE(j["shard"].is_null());
  for (const char* key :
       {"git_commit", "git_dirty", "compiler", "flags", "build_type", "dependencies"})
    EXPECT_TRUE(j["provenance"].contains(key)) << key;
  // What differs from one execution to the next is in run.json, tied to these bytes.
  for (const char* key : {"host", "start_time", "end_time", "command", "throughput"}) {
    EXPECT_FALSE(j.contains(key)) << key;
    EXPECT_FALSE(j["provenance"].contains(key)) << key;
  }
  const auto run = nlohmann::json::parse(slurp(d / "c" / "run.json"));
  EXPECT_EQ(run["format"], std::string(cmkf::io::kRunFormat));
  for (const char* key : {"host", "start_time", "end_time", "command", "throughput"})
    EXPECT_TRUE(run.contains(key)) << key;
  EXPECT_EQ(run["campaign_json_sha256"], cmkf::io::sha256_file_hex(d / "c" / "campaign.json"));
  ASSERT_EQ(j["files"].size(), 6u);
  for (const auto& f : j["files"]) {  // integrity records of what is on disk
    const fs::path file = d / "c" / f["name"].get<std::string>();
    EXPECT_EQ(f["sha256"], cmkf::io::sha256_file_hex(file)) << file;
    EXPECT_EQ(f["bytes"].get<std::uintmax_t>(), fs::file_size(file)) << file;
  }

  // The model description every reader takes its names and sizes from.
  const cmkf::io::CampaignInfo info = cmkf::io::campaign_info_from_json(j, "campaign.json");
  EXPECT_EQ(info.kind, "seed");
  EXPECT_EQ(info.name, "seed");
  EXPECT_EQ(info.layout.states,
            (std::vector<std::string>{"r_x", "v_x", "b_x", "r_y", "v_y", "b_y"}));
  EXPECT_EQ(info.layout.measurements, (std::vector<std::string>{"r_x", "v_x", "r_y", "v_y"}));
  EXPECT_EQ(info.layout.parameters, (std::vector<std::string>{"S_v_x", "S_v_y"}));
  EXPECT_EQ(info.layout.raw_extra, (std::vector<std::string>{"acc_err_x", "acc_err_y"}));
  EXPECT_EQ(info.steps, 1200);
  EXPECT_EQ(info.runs, 40);
  EXPECT_EQ(info.measure_every, 1);
  EXPECT_EQ(info.estimator, "cm");
  EXPECT_TRUE(info.adaptive);
  EXPECT_EQ(info.checkpoints, (std::vector<double>{0.25, 10.0, 60.0, 119.95}));
  const cmkf::mc::Scenario s = cmkf::mc::load_scenario("seed", kSets);
  const cmkf::seed::Model fm = cmkf::seed::make_model(s.filter_parameters());
  EXPECT_EQ(info.filter.F, Eigen::MatrixXd(fm.F()));
  EXPECT_EQ(info.filter.B, Eigen::MatrixXd(fm.B()));
  EXPECT_EQ(info.filter.Phi[1], Eigen::MatrixXd(fm.Phi()[1]));
  EXPECT_EQ(info.filter.theta, Eigen::Vector2d(s.filter.S_v0[0], s.filter.S_v0[1]));
  EXPECT_EQ(info.truth.theta, Eigen::Vector2d(s.truth.S_v[0], s.truth.S_v[1]));
  cmkf::seed::FilterParameters tp = s.filter_parameters();
  tp.tau = s.truth.tau;
  tp.sigma_ss = s.truth.sigma_ss;
  tp.R_diag = s.truth.R_diag;
  tp.qa_form = cmkf::seed::QaForm::Note;
  EXPECT_EQ(info.truth.Q0, Eigen::MatrixXd(cmkf::seed::make_model(tp).Q0()));
  EXPECT_EQ(info.truth.R, Eigen::MatrixXd(cmkf::seed::make_model(tp).R()));

  // Every file's header is the shared format's.
  const auto first_line = [&](const fs::path& f) {
    std::ifstream in(f);
    std::string line;
    std::getline(in, line);
    return line;
  };
  EXPECT_EQ(first_line(d / "c" / "ensemble.csv"), cmkf::io::ensemble_header(info.layout));
  EXPECT_EQ(first_line(d / "c" / "runs.csv"),
            cmkf::io::runs_header(info.layout, info.checkpoints));
  EXPECT_EQ(first_line(d / "c" / "blocks.csv"), cmkf::io::blocks_header(info.layout));
  EXPECT_EQ(first_line(d / "c" / "raw" / "run_0000.csv"), cmkf::io::raw_header(info.layout));
}

TEST(Campaign, UserFilterNeedsAModelFile) {
  TempDir d("cmkf_campaign_", "userfilter");
  CampaignOptions o;
  o.sets = kSets;
  o.out = (d / "c").string();
  o.filter_name = "mine";
  EXPECT_THROW(cmkf::mc::run_campaign(o), InputError);  // a name without a filter
  o.filter_factory = [] { return std::unique_ptr<cmkf::FilterUnderTest>(); };
  EXPECT_THROW(cmkf::mc::run_campaign(o), InputError);  // the seed scenario
  o.filter_name.clear();
  EXPECT_THROW(cmkf::mc::run_campaign(o), InputError);  // a filter without a name
  EXPECT_FALSE(fs::exists(d / "c" / "campaign.json"));
}

}  // namespace
