// `cmkf plan` (cmkf/verification/plan.hpp) against real campaigns: the family it predicts is
// the verdict's family check for check, the statistics it predicts are the ones measured (the
// seed scenario and a multi-rate model file), a filter that matches the truth is predicted at
// the false-alarm rate, the size it gives is the smallest that reaches the power, and what it
// cannot predict is refused. (The detection rates themselves are validated against many
// campaigns by ci/plan-validation in the nightly profile.)
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "campaign_test_support.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/montecarlo/campaign.hpp"
#include "cmkf/montecarlo/scenario.hpp"
#include "cmkf/verification/evidence.hpp"
#include "cmkf/verification/plan.hpp"

namespace {

namespace fs = std::filesystem;
using cmkf::io::InputError;
using cmkf::mc::testing::TempDir;
using cmkf::verification::PlanOptions;
using cmkf::verification::PlanResult;

const std::vector<std::string> kFixed{"filter.estimator=\"fixed\"", "filter.S_v0=[1e-6,1e-6]",
                                      "campaign.raw_runs=0"};

std::vector<std::string> with(std::vector<std::string> sets, const std::vector<std::string>& more) {
  sets.insert(sets.end(), more.begin(), more.end());
  return sets;
}

PlanResult plan(const std::string& scenario, const std::vector<std::string>& sets,
                std::int64_t runs, double power = 0.95) {
  const auto s = cmkf::mc::load_scenario(scenario, sets);
  PlanOptions o;
  o.runs = runs;
  o.power = power;
  o.max_runs = cmkf::mc::kMaxCampaignRuns;
  return cmkf::verification::plan_campaign(cmkf::mc::planned_campaign(s), o);
}

cmkf::io::Evidence campaign(const fs::path& out, const std::string& scenario,
                            const std::vector<std::string>& sets, std::int64_t runs) {
  cmkf::mc::CampaignOptions o;
  o.scenario = scenario;
  o.sets = sets;
  o.runs = runs;
  o.seed = 4242;
  o.threads = 2;
  o.out = out.string();
  o.command = {"cmkf", "campaign", "(test)"};
  EXPECT_EQ(cmkf::mc::run_campaign(o).outcome, cmkf::io::Outcome::Done);
  return cmkf::verification::verify_campaign(out);
}

const cmkf::io::CheckResult& result(const cmkf::io::Evidence& ev, const std::string& id) {
  const auto it =
      std::find_if(ev.tests.begin(), ev.tests.end(), [&](const auto& c) { return c.id == id; });
  if (it == ev.tests.end()) throw std::runtime_error("no check " + id);
  return *it;
}
const cmkf::verification::CheckForecast& forecast(const PlanResult& p, const std::string& id) {
  const auto it =
      std::find_if(p.checks.begin(), p.checks.end(), [&](const auto& c) { return c.id == id; });
  if (it == p.checks.end()) throw std::runtime_error("no forecast " + id);
  return *it;
}

// The measured mean of a check's per-run values lies within 4 standard errors of the prediction.
void expect_predicted(const PlanResult& p, const cmkf::io::Evidence& ev, const std::string& id,
                      std::int64_t runs) {
  const auto& f = forecast(p, id);
  const double se = f.sd / std::sqrt(static_cast<double>(runs));
  EXPECT_NEAR(result(ev, id).statistic, f.mean, 4.0 * se)
      << id << ": predicted " << f.mean << " (sd per run " << f.sd << "), expected if consistent "
      << f.expected;
  // And the mismatch is resolved: the prediction is away from the consistent value.
  EXPECT_GT(std::abs(f.mean - f.expected), 4.0 * se) << id;
}

TEST(Plan, FamilyIsTheVerdictsFamilyCheckForCheck) {
  const TempDir dir("cmkf_plan_", "family");
  const auto sets = with(kFixed, {"duration=1800.0", "filter.R_diag=[2e-8,2e-6,2e-8,2e-6]"});
  const auto ev = campaign(dir / "c", "seed", sets, 8);
  const PlanResult p = plan("seed", sets, 8);
  std::vector<std::string> verified, planned;
  for (const auto& c : ev.tests)
    if (c.applicable) verified.push_back(c.id);
  for (const auto& c : p.checks) planned.push_back(c.id);
  std::sort(verified.begin(), verified.end());
  std::sort(planned.begin(), planned.end());
  EXPECT_EQ(planned, verified);
  EXPECT_EQ(p.tests, verified.size());
  EXPECT_DOUBLE_EQ(p.alpha_each, 0.01 / static_cast<double>(verified.size()));
}

TEST(Plan, PredictsTheMeasuredStatisticsOfTheSeedScenario) {
  const TempDir dir("cmkf_plan_", "seed");
  constexpr std::int64_t runs = 40;
  // R held at 0.7 of the truth's, S_v at 1.5 times: NIS above m, NEES components off 1.
  const auto sets = with(kFixed, {"duration=1800.0", "filter.R_diag=[7e-9,7e-7,7e-9,7e-7]",
                                  "filter.S_v0=[1.5e-6,1.5e-6]"});
  const auto ev = campaign(dir / "c", "seed", sets, runs);
  const PlanResult p = plan("seed", sets, runs);
  for (const char* id :
       {"REQ-NIS-01.w900-1800", "REQ-NEES-01.w900-1800", "REQ-NEES-03.r_x.w900-1800",
        "REQ-NEES-03.v_y.w900-1800", "REQ-WHITE-01.v_x.lag1"})
    expect_predicted(p, ev, id, runs);
  EXPECT_FALSE(ev.pass);
  EXPECT_GT(p.detection_at_runs, 0.99);
}

TEST(Plan, PredictsTheMeasuredStatisticsOfAMultiRateModel) {
  const TempDir dir("cmkf_plan_", "gnss");
  constexpr std::int64_t runs = 16;
  const std::string model = std::string(CMKF_MODELS_DIR) + "/gnss-10hz.toml";
  // The filter holds a VRW PSD 10 times the truth's and a measurement noise half of it.
  const std::vector<std::string> sets{"duration=900.0",
                                      "filter.estimator=\"fixed\"",
                                      "filter.theta0=[1e-3,1e-6]",
                                      "filter.R=[[0.005,0],[0,5e-5]]",
                                      "campaign.raw_runs=0",
                                      "campaign.checkpoints=[60.0,300.0,600.0,900.0]"};
  const auto ev = campaign(dir / "c", model, sets, runs);
  const PlanResult p = plan(model, sets, runs);
  for (const char* id : {"REQ-NIS-01.w450-900", "REQ-NEES-03.r.w450-900", "REQ-NEES-03.v.w450-900"})
    expect_predicted(p, ev, id, runs);
}

TEST(Plan, PredictsTheMeasuredStatisticsOfABiasTimeConstantMismatch) {
  // The filter's bias time constant a tenth of the truth's (a dynamics mismatch: the truth's
  // bias enters the error): its bias variance is too small, so the bias NEES components rise.
  const TempDir dir("cmkf_plan_", "tau");
  constexpr std::int64_t runs = 40;
  const auto sets = with(kFixed, {"duration=1800.0", "filter.tau=[360.0,360.0]"});
  const auto ev = campaign(dir / "c", "seed", sets, runs);
  const PlanResult p = plan("seed", sets, runs);
  for (const char* id :
       {"REQ-NEES-01.w900-1800", "REQ-NEES-03.b_x.w900-1800", "REQ-NEES-03.b_y.w900-1800"})
    expect_predicted(p, ev, id, runs);
  EXPECT_FALSE(ev.pass);
  EXPECT_GT(p.detection_at_runs, 0.99);
}

TEST(Plan, AFilterThatMatchesTheTruthIsDetectedAtTheFalseAlarmRate) {
  const PlanResult p = plan("seed", kFixed, 100);
  EXPECT_FALSE(p.runs.has_value());
  EXPECT_LE(p.detection_at_runs, 0.0101);
  EXPECT_GE(p.detection_at_runs, 0.009);
  for (const auto& c : p.checks) EXPECT_NEAR(c.detection_at_runs, p.alpha_each, 1e-6) << c.id;
}

TEST(Plan, ItsSizeIsTheSmallestThatReachesThePower) {
  const auto sets = with(kFixed, {"filter.R_diag=[1.005e-8,1.005e-6,1.005e-8,1.005e-6]"});
  const PlanResult p = plan("seed", sets, 100, 0.95);
  ASSERT_TRUE(p.runs.has_value());
  EXPECT_GE(p.detection, 0.95);
  const PlanResult below = plan("seed", sets, *p.runs - 1, 0.95);
  EXPECT_LT(below.detection_at_runs, 0.95);
  EXPECT_EQ(p.carried_by.front().rfind("REQ-NIS-01", 0), 0U) << p.carried_by.front();
}

TEST(Plan, RefusesWhatItCannotPredict) {
  // An adaptive filter, a non-Gaussian or delayed truth, bad options.
  EXPECT_THROW((void)plan("seed", {}, 100), InputError);
  EXPECT_THROW((void)plan("seed", with(kFixed, {"truth.vrw_shape=\"student_t4\""}), 100),
               InputError);
  EXPECT_THROW((void)plan("seed", with(kFixed, {"truth.fix_delay=1"}), 100), InputError);
  EXPECT_THROW((void)plan("seed", kFixed, 100, 1.0), InputError);
  EXPECT_THROW((void)plan("seed", kFixed, 1), InputError);
}

TEST(Plan, RefusesADynamicsMismatchItsMomentsDoNotDescribe) {
  const auto s = cmkf::mc::load_scenario("seed", kFixed);
  const cmkf::io::PlannedCampaign base = cmkf::mc::planned_campaign(s);
  PlanOptions o;
  o.max_runs = cmkf::mc::kMaxCampaignRuns;
  const auto refused = [&](const cmkf::io::PlannedCampaign& c, const std::string& what) {
    try {
      (void)cmkf::verification::plan_campaign(c, o);
      ADD_FAILURE() << "not refused: " << what;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  // The truth's velocity decays: its velocity, which the input drives, enters the error.
  cmkf::io::PlannedCampaign c = base;
  c.info.truth.F(1, 1) = 0.999;
  refused(c, "'v_x', which the input drives");
  // The bias alone enters, but it starts away from zero.
  c = base;
  c.info.truth.F(2, 2) *= 0.999;
  c.truth_mean0(2) = 1e-3;
  refused(c, "'b_x', whose initial mean is not zero");
  c.truth_mean0(2) = 0.0;
  EXPECT_NO_THROW((void)cmkf::verification::plan_campaign(c, o));
  // B and H must agree.
  c = base;
  c.info.truth.H(0, 0) = 0.5;
  refused(c, "H differs");
}

}  // namespace
