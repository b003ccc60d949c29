#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "cmkf/format/estimator_name.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/montecarlo/scenario.hpp"
#include "scenario_test_helpers.hpp"

namespace {

// Expect io::InputErrors whose text starts with "SOURCE:LINE: " and contains a fragment.
using cmkf::mc::testing::expect_file_errors;
using cmkf::mc::testing::expect_input_errors;

TEST(Scenario, SeedDefaultsHoldThePapersNumbers) {
  const auto s = cmkf::mc::load_scenario("seed");
  EXPECT_EQ(s.dt, 0.1);
  EXPECT_EQ(s.duration, 3600.0);
  EXPECT_EQ(s.steps(), 36000);
  EXPECT_EQ(s.truth.S_v[0], 1e-6);
  EXPECT_EQ(s.truth.tau[1], 3600.0);
  EXPECT_EQ(s.truth.R_diag[1], 1e-6);
  EXPECT_EQ(s.filter.S_v0[0], 2e-6);
  EXPECT_EQ(s.filter.estimator, "cm");
  EXPECT_EQ(s.filter.qa_form, cmkf::seed::QaForm::Note);
  EXPECT_NEAR(cmkf::seed::bias_noise_variance(s.dt, s.truth.tau[0], s.truth.sigma_ss[0]), 5.55e-11,
              0.01e-11);
}

TEST(Scenario, SetOverridesWithTomlValues) {
  const auto s = cmkf::mc::load_scenario(
      "seed", {"filter.tau=[1800,5400]", "truth.profile.radius=1.5", "filter.estimator=\"fixed\"",
               "filter.qa_form=\"paper\"", "duration=60"});
  EXPECT_EQ(s.filter.tau[0], 1800.0);
  EXPECT_EQ(s.filter.tau[1], 5400.0);
  EXPECT_EQ(s.truth.profile.radius, 1.5);
  EXPECT_EQ(s.filter.estimator, "fixed");
  EXPECT_EQ(s.filter.qa_form, cmkf::seed::QaForm::Paper);
  EXPECT_EQ(s.steps(), 600);
  EXPECT_EQ(s.truth.tau[0], 3600.0);  // truth untouched
}

TEST(Scenario, EstimatorListIsAPairedComparison) {
  const auto s = cmkf::mc::load_scenario("seed", {"filter.estimator=[\"cm\",\"ml\"]"});
  EXPECT_EQ(s.filter.estimators, (std::vector<std::string>{"cm", "ml"}));
  EXPECT_EQ(s.filter.estimator, "cm");
  const auto one = cmkf::mc::load_scenario("seed", {"filter.estimator=\"ml\""});
  EXPECT_EQ(one.filter.estimators, (std::vector<std::string>{"ml"}));
  EXPECT_EQ(cmkf::mc::to_json(s)["filter"]["estimator"],
            nlohmann::json(std::vector<std::string>{"cm", "ml"}));
  EXPECT_TRUE(s.notes.empty());
}

// Covariance matching's old name "seed" (docs/cli.md, "Estimator names") is read as "cm", alone,
// in a list, in a file and in --set, with exactly one note; it is recorded as "cm".
TEST(Scenario, TheOldNameOfCovarianceMatchingIsReadAsCmWithOneNote) {
  const std::vector<std::string> note{cmkf::io::old_estimator_name_note()};
  const auto one = cmkf::mc::load_scenario("seed", {"filter.estimator=\"seed\""});
  EXPECT_EQ(one.filter.estimator, "cm");
  EXPECT_EQ(one.filter.estimators, std::vector<std::string>{"cm"});
  EXPECT_EQ(one.notes, note);
  // Recorded as "cm" would be; only the overrides say what was given.
  nlohmann::json recorded = cmkf::mc::to_json(one);
  nlohmann::json cm =
      cmkf::mc::to_json(cmkf::mc::load_scenario("seed", {"filter.estimator=\"cm\""}));
  EXPECT_EQ(recorded["filter"]["estimator"], "cm");
  recorded.erase("overrides");
  cm.erase("overrides");
  EXPECT_EQ(recorded, cm);
  const auto list = cmkf::mc::parse_scenario("[filter]\nestimator = \"seed\"\n", "c.toml",
                                             {"filter.estimator=[\"ml\", \"seed\"]"});
  EXPECT_EQ(list.filter.estimators, (std::vector<std::string>{"ml", "cm"}));
  EXPECT_EQ(list.notes, note);
  EXPECT_EQ(cmkf::mc::parse_scenario("[filter]\nestimator = \"seed\"\n", "c.toml").notes, note);
  EXPECT_TRUE(cmkf::mc::load_scenario("seed").notes.empty());
  EXPECT_TRUE(cmkf::mc::load_scenario("seed", {"filter.estimator=\"cm\""}).notes.empty());
  expect_file_errors({{"[filter]\nestimator = [\"cm\", \"seed\"]\n", 2,
                       "lists \"cm\" twice (\"seed\" is its old name)"}});
}

TEST(Scenario, BaselineSettingsAreReadRecordedAndBounded) {
  const auto s = cmkf::mc::load_scenario(
      "seed", {"filter.estimator=[\"gls\",\"sage_husa\"]", "filter.gls.lags=4",
               "filter.als.solve_every=7", "filter.sage_husa.fading=0.999"});
  EXPECT_EQ(s.filter.gls.lags, 4);
  EXPECT_EQ(s.filter.als.solve_every, 7);
  EXPECT_EQ(s.filter.sage_husa.fading, 0.999);
  // Recorded for the listed baselines only (the others' configurations stay as they were).
  const auto j = cmkf::mc::to_json(s)["filter"];
  EXPECT_EQ(j["gls"]["lags"], 4);
  EXPECT_EQ(j["sage_husa"]["fading"], 0.999);
  EXPECT_FALSE(j.contains("als"));
  EXPECT_FALSE(cmkf::mc::to_json(cmkf::mc::load_scenario("seed"))["filter"].contains("gls"));
  expect_file_errors({
      {"[filter.gls]\nlags = 17\n", 2, "filter.gls.lags must be in [0, 16], got 17"},
      {"[filter.als]\nsolve_every = 0\n", 2,
       "filter.als.solve_every must be in [1, 1000000], got 0"},
      {"[filter.sage_husa]\nfading = 1.0\n", 2, "filter.sage_husa.fading must be in (0, 1), got 1"},
      {"[filter.sage_husa]\nfading = 0.0\n", 2, "filter.sage_husa.fading must be > 0"},
      {"[filter.gls]\nlag = 2\n", 2, "unknown key 'filter.gls.lag'"},
      {"[filter]\ngls = 2\n", 2, "filter.gls must be a table"},
      {"[filter.vb]\nrho = 1.5\n", 2, "filter.vb.rho must be <= 1"},
      {"[filter.vb]\niterations = 0\n", 2, "filter.vb.iterations must be in [1, 100], got 0"},
  });
  const auto v = cmkf::mc::load_scenario("seed", {"filter.estimator=\"vb\"", "filter.vb.tau=5.0"});
  EXPECT_EQ(v.filter.vb.tau, 5.0);
  EXPECT_EQ(cmkf::mc::to_json(v)["filter"]["vb"]["tau"], 5.0);
}

TEST(Scenario, FileErrorsAreLocated) {
  expect_file_errors({
      {"dt = 0.1\nbogus = 3\n", 2, "unknown key 'bogus'"},
      {"[truth]\nS_v = [1e-6]\n", 2, "truth.S_v must be an array of 2"},
      {"[filter]\nR_diag = [1e-8, 0, 1e-8, 1e-6]\n", 2, "filter.R_diag[1] must be > 0"},
      {"dt = \"fast\"\n", 1, "dt must be a number"},
      {"dt = nan\n", 1, "dt must be finite"},
      {"dt = -0.1\n", 1, "dt must be > 0"},
      {"\n\n[filter]\nestimator = \"magic\"\n", 4, "filter.estimator must be one of cm, fixed, ml"},
      {"[filter]\nestimator = [\"cm\", \"nope\"]\n", 2, "got \"nope\""},
      {"[filter]\nestimator = [\"ml\", \"ml\"]\n", 2, "lists \"ml\" twice"},
      {"[filter]\nestimator = []\n", 2, "must be a string or a non-empty array of strings"},
      {"[filter]\nestimator = [\"cm\", 3]\n", 2,
       "must be a string or a non-empty array of strings"},
      {"[filter]\nqa_form = \"cubic\"\n", 2, "qa_form"},
      {"dt = 0.1\n[truth\n", 2, ""},
      {"truth = 3\n", 1, "truth must be a table"},
      {"[truth.profile]\nperiod = 0\n", 2, "period must be >= 0.001"},
      {"[truth]\nS_v = [1e-6, -1e-6]\n", 2, "truth.S_v[1] must be >= 0"},
      {"duration = 0.2\n", 1, "at least 3"},
  });
}

TEST(Scenario, SetErrorsAreLocatedAtTheOption) {
  expect_input_errors({
      {"", {"dt=0.1", "filter.tau=[1,2,3]"}, "--set[2]:1", "filter.tau must be an array of 2"},
      {"", {"nokey"}, "--set[1]:1", "expected KEY=VALUE"},
      {"", {"filter.tau=[1,"}, "--set[1]:1", "not a TOML value"},
      {"", {"filter.oops=1"}, "--set[1]:1", "unknown key 'filter.oops'"},
      {"dt = 0.1\n", {"dt.x=1"}, "--set[1]:1", "'dt' in key 'dt.x' is not a table"},
  });
}

TEST(Scenario, MissingFileIsAnError) {
  EXPECT_THROW((void)cmkf::mc::load_scenario("/nonexistent/scenario.toml"), cmkf::io::InputError);
}

TEST(Scenario, ToJsonRecordsResolvedValues) {
  const auto s = cmkf::mc::load_scenario("seed", {"filter.S_v0=[1e-6,3e-6]"});
  const auto j = cmkf::mc::to_json(s);
  EXPECT_EQ(j["filter"]["S_v0"][1].get<double>(), 3e-6);
  EXPECT_EQ(j["overrides"][0].get<std::string>(), "filter.S_v0=[1e-6,3e-6]");
  EXPECT_EQ(j["truth"]["profile"]["period"].get<double>(), 20.0);
}

}  // namespace
