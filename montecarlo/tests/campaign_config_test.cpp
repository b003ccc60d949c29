// The [campaign] table: defaults, resolution against the duration, and located errors.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "campaign_engine.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/montecarlo/scenario.hpp"
#include "scenario_test_helpers.hpp"

namespace {

using cmkf::io::InputError;
using cmkf::mc::parse_scenario;

using cmkf::mc::testing::expect_file_errors;
using cmkf::mc::testing::expect_input_error;
using cmkf::mc::testing::expect_input_errors;

TEST(CampaignConfig, DefaultsAndClippedCheckpoints) {
  const auto s = cmkf::mc::load_scenario("seed");
  EXPECT_EQ(s.campaign.runs, 100);
  EXPECT_EQ(s.campaign.seed, 1u);
  EXPECT_EQ(s.campaign.record_every, 10);
  EXPECT_EQ(s.campaign.raw_runs, 5);
  EXPECT_EQ(s.campaign.raw_every, 10);
  EXPECT_EQ(s.campaign.block, 60.0);
  EXPECT_EQ(s.campaign.chunk_runs, 4);
  EXPECT_EQ(s.campaign.checkpoints, cmkf::mc::default_checkpoints());
  const auto short_run = cmkf::mc::load_scenario("seed", {"duration=700.0"});
  EXPECT_EQ(short_run.campaign.checkpoints, (std::vector<double>{60.0, 300.0, 600.0, 700.0}));
  const auto big = cmkf::mc::load_scenario("seed", {"campaign.runs=10000"});
  EXPECT_EQ(big.campaign.chunk_runs, 40);  // ceil(10000 / 256)
  const auto huge = cmkf::mc::load_scenario("seed", {"campaign.runs=1000000"});
  EXPECT_EQ(huge.campaign.chunk_runs, 256);  // capped: bounded memory per chunk
}

TEST(CampaignConfig, KeysAreRead) {
  const auto s = parse_scenario(
      "duration = 100.0\n[campaign]\nruns = 7\nseed = 99\nrecord_every = 3\n"
      "checkpoints = [1.0, 50.0, 100.0]\nraw_runs = 0\nraw_every = 5\nblock = 10.0\n"
      "chunk_runs = 2\n",
      "case.toml");
  EXPECT_EQ(s.campaign.runs, 7);
  EXPECT_EQ(s.campaign.seed, 99u);
  EXPECT_EQ(s.campaign.record_every, 3);
  EXPECT_EQ(s.campaign.checkpoints, (std::vector<double>{1.0, 50.0, 100.0}));
  EXPECT_EQ(s.campaign.raw_runs, 0);
  EXPECT_EQ(s.campaign.raw_every, 5);
  EXPECT_EQ(s.campaign.block, 10.0);
  EXPECT_EQ(s.campaign.chunk_runs, 2);
  const auto j = cmkf::mc::campaign_to_json(s.campaign);
  EXPECT_EQ(j["checkpoints"][1].get<double>(), 50.0);
  EXPECT_EQ(j["chunk_runs"].get<int>(), 2);
}

TEST(CampaignConfig, ErrorsAreLocated) {
  expect_file_errors({
      {"[campaign]\nruns = 0\n", 2, "campaign.runs must be in [2"},
      {"[campaign]\nruns = 1.5\n", 2, "campaign.runs must be an integer"},
      {"[campaign]\nrecord_every = -1\n", 2, "campaign.record_every"},
      {"[campaign]\nseed = -3\n", 2, "campaign.seed"},
      {"duration = 100.0\n[campaign]\ncheckpoints = [10.0, 5.0]\n", 3, "increasing by one step"},
      {"duration = 100.0\n[campaign]\ncheckpoints = [10.0, 200.0]\n", 3, "beyond the duration"},
      {"[campaign]\ncheckpoints = [0.0]\n", 2, "must be > 0"},
      {"[campaign]\ncheckpoints = 5\n", 2, "array of numbers"},
      {"[campaign]\nblock = 0.01\n", 2, "shorter than one step"},
      {"[campaign]\nraw_every = 0\n", 2, "campaign.raw_every"},
      {"[campaign]\nchunk_runs = 0\n", 2, "campaign.chunk_runs"},
      {"[campaign]\nrun = 3\n", 2, "unknown key 'campaign.run'"},
  });
  // A duration shortened by --set makes the file's checkpoints too late: located at the key.
  expect_input_error("[campaign]\ncheckpoints = [60.0, 3000.0]\n", {"duration=100.0"},
                     "case.toml:2", "beyond the duration");
  expect_input_error("", {"campaign.checkpoints=[1.0,1.0]"}, "--set[1]:1",
                     "increasing by one step");
}

// Bounds that keep the arithmetic finite and the campaign verifiable, refused before any run.
TEST(CampaignConfig, RangesAreCheckedUpFront) {
  // One run cannot be verified (the ensemble statistics need two).
  expect_input_errors({
      {"[campaign]\nruns = 1\n", {}, "case.toml:2", "campaign.runs must be in [2"},
      {"", {"campaign.runs=1099511627777"}, "--set[1]:1", "campaign.runs"},
      // Checkpoints are distinct steps from the first step on (1e-300 s was step 0).
      {"[campaign]\ncheckpoints = [1e-300]\n", {}, "case.toml:2", "before the first step"},
      {"[campaign]\ncheckpoints = [1.0, 1.05]\n", {}, "case.toml:2", "increasing by one step"},
      // A chunk far larger than any use (2^30 runs was a failed allocation mid-campaign).
      {"[campaign]\nchunk_runs = 1073741824\n",
       {},
       "case.toml:2",
       "campaign.chunk_runs must be in [1, 65536]"},
      // A run of more than 2^40 steps (1e300 s overflowed the step count to -2^63).
      {"duration = 1e300\n", {}, "case.toml:1", "at most 2^40"},
      {"", {"duration=1e18"}, "--set[1]:1", "at most 2^40"},
      // Physical keys whose overflow would only show mid-campaign.
      {"[truth]\nS_v = [1e300, 1e300]\n", {}, "case.toml:2", "truth.S_v[0]"},
      {"", {"truth.profile.period=1e-300"}, "--set[1]:1", "truth.profile.period"},
      {"", {"filter.R_diag=[1e13,1,1,1]"}, "--set[1]:1", "filter.R_diag[0]"},
      {"", {"dt=1e300"}, "--set[1]:1", "dt"},
  });
}

TEST(CampaignConfig, ChunkLargerThanTheCampaignIsTheCampaign) {
  const auto s = parse_scenario("[campaign]\nruns = 10\nchunk_runs = 65536\n", "case.toml");
  EXPECT_EQ(s.campaign.chunk_runs, 10);
  EXPECT_EQ(parse_scenario("[campaign]\nruns = 3\n", "case.toml").campaign.chunk_runs, 3);
}

TEST(CampaignConfig, SetIsOneLine) {
  // TOML would read `bogus = 1` from the value as a second key, silently ignored.
  expect_input_error("", {"dt=0.1\nbogus=1"}, "--set[1]:1", "one line");
}

TEST(CampaignConfig, DirectoryIsNotAScenarioFile) {
  try {
    (void)cmkf::mc::load_scenario("/tmp");
    FAIL() << "a directory was read as a scenario";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "/tmp:0: is a directory, not a file");
  }
}

TEST(CampaignConfig, FaultInjectionKeys) {
  const auto s =
      parse_scenario("[truth]\nvrw_shape = \"student_t4\"\nfix_delay = 3\n", "case.toml");
  EXPECT_EQ(s.truth.vrw_shape, cmkf::seed::NoiseShape::StudentT4);
  EXPECT_EQ(s.truth.fix_delay, 3);
  EXPECT_EQ(cmkf::mc::to_json(s)["truth"]["vrw_shape"], "student_t4");
  expect_input_error("[truth]\nvrw_shape = \"cauchy\"\n", {}, "case.toml:2", "truth.vrw_shape");
  expect_input_error("[truth]\nfix_delay = 1001\n", {}, "case.toml:2", "truth.fix_delay");
}

// `cmkf merge` rebuilds the plan from a shard's .chunks/config.json: a record whose
// configuration does not give its fingerprint is refused before any value is used, and one
// made consistent by hand (a checksum is not a signature) still meets make_plan's ranges.
TEST(CheckpointConfig, AlteredAndForgedRecordsAreRefusedBeforeUse) {
  namespace d = cmkf::mc::detail;
  const auto s = cmkf::mc::load_scenario("seed", {"duration=60.0", "campaign.runs=4"});
  const d::Plan plan = d::make_plan(s);
  const nlohmann::json doc = {{"fingerprint", plan.fingerprint}, {"config", plan.config}};
  EXPECT_EQ(d::plan_from_checkpoint_config(doc, "c.json").fingerprint, plan.fingerprint);
  const auto refused = [](const nlohmann::json& j, const std::string& fragment) {
    try {
      (void)d::plan_from_checkpoint_config(j, "c.json");
      ADD_FAILURE() << "accepted; expected '" << fragment << "'";
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), "c.json");
      EXPECT_EQ(e.line(), 0);
      EXPECT_NE(e.reason().find(fragment), std::string::npos) << e.what();
    }
  };
  nlohmann::json altered = doc;
  altered["config"]["campaign"]["chunk_runs"] = 0;
  refused(altered, "does not give the recorded fingerprint");
  auto zero = s;
  zero.campaign.chunk_runs = 0;
  nlohmann::json forged = altered;
  forged["fingerprint"] = d::plan_fingerprint(zero, nullptr);
  refused(forged, "campaign.chunk_runs = 0 must be in [1, 65536]");
  zero = s;
  zero.campaign.record_every = 0;
  forged = doc;
  forged["config"]["campaign"]["record_every"] = 0;
  forged["fingerprint"] = d::plan_fingerprint(zero, nullptr);
  refused(forged, "campaign.record_every = 0");
  refused(nlohmann::json::array({1, 2}), "expected a JSON object");
  refused(nlohmann::json{{"config", plan.config}}, "\"fingerprint\" is missing");
  nlohmann::json no_dt = doc;
  no_dt["config"].erase("dt");
  refused(no_dt, "unreadable configuration");
  nlohmann::json wrong_type = doc;
  wrong_type["config"]["campaign"]["runs"] = "four";
  refused(wrong_type, "unreadable configuration");
}

}  // namespace
