// cmkf verify on synthetic campaign directories (synthetic_campaign.hpp) whose statistics are
// drawn from the null distributions the checks assume (pass), or from a named departure (fail
// naming the requirement), for the seed's layout (a model of other sizes and the requirements
// file: evidence_model_test.cpp). Real campaigns are verified in montecarlo's campaign tests.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <iostream>
#include <iterator>
#include <limits>
#include <ostream>

#include "cmkf/covariance_matching.hpp"
#include "cmkf/fisher.hpp"
#include "cmkf/format/campaign_format.hpp"
#include "cmkf/format/file_records.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/lifting.hpp"
#include "cmkf/seed_model.hpp"
#include "cmkf/verification/evidence.hpp"
#include "evidence_test_support.hpp"
#include "seed_synthetic.hpp"
#include "synthetic_campaign.hpp"
#include "verify_test_util.hpp"

namespace {

namespace fs = std::filesystem;
using cmkf::io::CheckResult;
using cmkf::io::Evidence;
using cmkf::verification::verify_campaign;
using cmkf::verification::testing::expect_read_error;
using cmkf::verification::testing::matrices;
using cmkf::verification::testing::seed_campaign;
using cmkf::verification::testing::seed_predicted_sd;
using cmkf::verification::testing::Synthetic;
using cmkf::verification::testing::write_campaign;

using cmkf::io::requirement_failed;
using cmkf::verification::testing::applicable;
using cmkf::verification::testing::find;
using cmkf::verification::testing::not_applicable;
using cmkf::verification::testing::not_verified;
using cmkf::verification::testing::verify;

TEST(VerifySeed, NullCampaignPasses) {
  const auto ev = verify(seed_campaign(), "null");
  EXPECT_TRUE(ev.pass) << ev.message;
  EXPECT_EQ(ev.model, "seed");
  // Every requirement has at least one check, every check names a known requirement.
  for (const auto& r : ev.requirements) {
    int n = 0;
    for (const auto& t : ev.tests) n += t.requirement == r.id;
    EXPECT_GT(n, 0) << r.id;
  }
  // 2 NEES windows + 6 checkpoints >= 600 s + 12 components + 2 NIS windows + 6 NIS steps + 20
  // whiteness + 4 kurtosis + 8 parameter checks.
  EXPECT_EQ(applicable(ev), 2 + 6 + 12 + 2 + 6 + 20 + 4 + 8);
  const auto* w = find(ev, "REQ-NEES-01.w600-1800");
  ASSERT_NE(w, nullptr);
  EXPECT_EQ(w->window, "[600, 1800] s");
  ASSERT_TRUE(w->lower && w->upper);
  EXPECT_LT(*w->lower, 6.0);
  EXPECT_GT(*w->upper, 6.0);
  EXPECT_EQ(find(ev, "REQ-NEES-02.t600")->dof, 200.0 * 6);  // N runs x n states
  EXPECT_EQ(find(ev, "REQ-NIS-02.t600")->dof, 200.0 * 4);   // N runs x m components
  ASSERT_NE(find(ev, "REQ-SV-01.S_v_x"), nullptr);
  ASSERT_NE(find(ev, "REQ-NEES-03.b_y.w1800-3600"), nullptr);
  ASSERT_NE(find(ev, "REQ-WHITE-01.v_y.lag5"), nullptr);
  // The seed's numbers are those of the fixed-size seed model: the generic path (campaign.json
  // matrices, dynamic sizes, lifting with k = 1) reproduces them exactly.
  ASSERT_EQ(ev.parameters, (std::vector<std::string>{"S_v_x", "S_v_y"}));
  EXPECT_EQ(ev.theta_predicted_std[0], seed_predicted_sd(3600.0));
  EXPECT_NEAR(ev.theta_predicted_std[0] / 1e-6, 0.32, 0.01);
  // The Cramer-Rao bound next to the estimator's own prediction (relative sd 0.0187 at 1 h,
  // against 0.32 for the seed's estimator), and the efficiency it implies.
  EXPECT_NEAR(ev.theta_crb_std[0] / 1e-6, 0.0187, 0.0002);
  const auto& cx = ev.convergence[0];
  EXPECT_EQ(cx.parameter, "S_v_x");
  ASSERT_EQ(cx.crb_sd.size(), ev.checkpoints.size());
  for (std::size_t k = 0; k < cx.crb_sd.size(); ++k) {
    EXPECT_NEAR(cx.efficiency[k], cx.crb_sd[k] * cx.crb_sd[k] / (cx.mc_sd[k] * cx.mc_sd[k]), 1e-12);
    EXPECT_NEAR(cx.crb_sd[k] * std::sqrt(ev.checkpoints[k]),
                ev.theta_crb_std[0] * std::sqrt(ev.checkpoints.back()), 1e-12);  // 1/sqrt(t)
  }
  const auto j = ev.to_json();
  EXPECT_EQ(j["verdict"], "pass");
  EXPECT_EQ(j["alpha_family"], 0.01);
  EXPECT_EQ(j["estimates"]["S_v_predicted_std"], j["estimates"]["theta_predicted_std"]);
  EXPECT_TRUE(j["convergence"]["parameters"][0].contains("crb_sd"));
  // NEES and NIS are on target in every window: consistent from the start.
  ASSERT_TRUE(ev.consistency.consistent_from.has_value());
  EXPECT_EQ(*ev.consistency.consistent_from, 0.0);
  EXPECT_EQ(ev.consistency.windows.size(), 6u);
}

TEST(VerifySeed, MlSpreadIsJudgedAgainstTheCramerRaoBound) {
  // The synthetic estimates spread as the seed's estimator does (0.32 relative at 1 h): right
  // for "cm", but 17 times the bound an efficient "ml" estimator must reach.
  const auto ev = verify(seed_campaign("ml"), "ml");
  EXPECT_FALSE(ev.pass);
  EXPECT_FALSE(find(ev, "REQ-SV-02.S_v_x")->passed);
  EXPECT_TRUE(find(ev, "REQ-SV-01.S_v_x")->passed);
  EXPECT_EQ(ev.theta_predicted_std[0], ev.theta_crb_std[0]);
}

TEST(VerifySeed, GlsSpreadIsJudgedAgainstItsSandwich) {
  // Estimates spreading as the lag-0 seed estimator's (0.32 relative at 1 h) are 2.8 times what
  // GLS on lags 0..2 predicts (docs/baselines.md, "gls: its predicted spread"): REQ-SV-02 fails.
  // 100 runs: GLS's relative sd 0.116 at 1 h is then inside the asymptotic regime (at most
  // 0.1 (200 / N)^(1/4) = 0.119, docs/math.md, "The asymptotic regime").
  Synthetic base = seed_campaign("gls");
  base.info.runs = 100;
  const auto wide = verify(base, "gls_wide");
  EXPECT_FALSE(find(wide, "REQ-SV-02.S_v_x")->passed);
  EXPECT_NEAR(wide.theta_predicted_std[0] / 1e-6, 0.116, 0.005);
  // Spreading as predicted: passes.
  Synthetic s = base;
  const std::vector<double> ts = wide.checkpoints, sd = wide.convergence[0].predicted_sd;
  s.theta_sd = [ts, sd](double t, int) {
    for (std::size_t k = 0; k < ts.size(); ++k)
      if (ts[k] == t) return sd[k];
    return std::numeric_limits<double>::quiet_NaN();
  };
  const auto own = verify(s, "gls_own");
  EXPECT_TRUE(find(own, "REQ-SV-02.S_v_x")->applicable);
  EXPECT_TRUE(find(own, "REQ-SV-02.S_v_x")->passed);
  EXPECT_TRUE(find(own, "REQ-SV-02.S_v_y")->passed);
}

TEST(VerifySeed, NoApplicableCheckIsNotAPass) {
  Synthetic s = seed_campaign("fixed");
  s.info.duration = 300;
  s.info.steps = 3000;
  s.info.checkpoints = {60, 300};
  // Windows in seconds, all beyond the 300 s campaign.
  const auto ev = verify(s, "empty", cmkf::verification::testing::seconds_options());
  EXPECT_FALSE(ev.pass);
  EXPECT_NE(ev.message.find("no applicable check"), std::string::npos) << ev.message;
  EXPECT_FALSE(ev.consistency.consistent_from.has_value());  // shorter than one window
}

// One departure from the null on the seed campaign and the verdict it must give: a fail, with
// these requirements failed (`only`: and no other), none of `held`, these checks rejected and
// these passed.
struct SeedDeparture {
  const char* name;
  void (*depart)(Synthetic&);
  std::vector<std::string> failed;
  bool only = false;
  std::vector<std::string> held, rejected_checks, passed_checks;
  bool never_consistent = false;  ///< no window from which NEES and NIS stay on target
};

const SeedDeparture kDepartures[] = {
    {.name = "nees",
     .depart = [](Synthetic& s) { s.nees_scale = 1.3; },
     .failed = {"REQ-NEES-01"},
     .rejected_checks = {"REQ-NEES-01.w1800-3600"},
     .passed_checks = {"REQ-NIS-01.w1800-3600"},
     .never_consistent = true},
    // A filter whose R is too small: its innovations are larger than it predicts.
    {.name = "nis",
     .depart = [](Synthetic& s) { s.nis_scale = 1.3; },
     .failed = {"REQ-NIS-01", "REQ-NIS-02"},
     .held = {"REQ-NEES-01"}},
    {.name = "bias",
     .depart = [](Synthetic& s) { s.theta_bias = 0.2; },
     .rejected_checks = {"REQ-SV-01.S_v_x", "REQ-SV-01.S_v_y"}},
    // About 3.7 standard errors of a 200-run mean per check.
    {.name = "white",
     .depart = [](Synthetic& s) { s.rho_mean = 0.003; },
     .failed = {"REQ-WHITE-01"},
     .only = true},
    // A per-run sd of sqrt(24/30000) = 0.028 gives a 200-run standard error of 0.002: 0.02 is
    // about 10 standard errors per check.
    {.name = "kurt",
     .depart = [](Synthetic& s) { s.kurt_shift = 0.02; },
     .failed = {"REQ-GAUSS-01"},
     .only = true,
     .rejected_checks = {"REQ-GAUSS-01.r_x", "REQ-GAUSS-01.v_x", "REQ-GAUSS-01.r_y",
                         "REQ-GAUSS-01.v_y"}},
};

// Named by the departure in test listings (not by its bytes).
void PrintTo(const SeedDeparture& d, std::ostream* os) { *os << d.name; }

class VerifySeedDeparture : public ::testing::TestWithParam<SeedDeparture> {};

TEST_P(VerifySeedDeparture, FailsNamingTheRequirement) {
  const SeedDeparture& d = GetParam();
  Synthetic s = seed_campaign();
  d.depart(s);
  const auto ev = verify(s, d.name);
  EXPECT_FALSE(ev.pass);
  if (d.only) {
    EXPECT_EQ(ev.failed_requirements, d.failed);
  } else {
    for (const auto& id : d.failed) EXPECT_TRUE(requirement_failed(ev, id)) << id;
  }
  for (const auto& id : d.held) EXPECT_FALSE(requirement_failed(ev, id)) << id;
  for (const auto& [ids, passed] : {std::pair{&d.rejected_checks, false}, {&d.passed_checks, true}})
    for (const auto& id : *ids) {
      const auto* t = find(ev, id);
      ASSERT_NE(t, nullptr) << id;
      EXPECT_EQ(t->passed, passed) << id;
    }
  if (d.never_consistent) {
    EXPECT_FALSE(ev.consistency.consistent_from.has_value()) << ev.consistency.note;
  }
}

INSTANTIATE_TEST_SUITE_P(VerifySeed, VerifySeedDeparture, ::testing::ValuesIn(kDepartures),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(VerifySeed, DivergedRunFailsEveryCheckItEntersWithPZero) {
  // One run of 200 goes non-finite at 1200 s (docs/math.md, "Divergent runs"): every check
  // whose statistic includes it is rejected with p = 0 and names the run; the checks before the
  // divergence are evaluated as usual.
  Synthetic s = seed_campaign();
  s.diverged_run = 7;
  s.diverged_at = 1200.0;
  const auto ev = verify(s, "diverged");
  EXPECT_FALSE(ev.pass);
  for (const char* id :
       {"REQ-NEES-01.w600-1800", "REQ-NEES-01.w1800-3600", "REQ-NEES-02.t1200", "REQ-NEES-02.t3600",
        "REQ-NIS-01.w1800-3600", "REQ-NIS-02.t1800", "REQ-NEES-03.b_y.w600-1800",
        "REQ-WHITE-01.v_y.lag5", "REQ-GAUSS-01.r_x"}) {
    const auto* t = find(ev, id);
    ASSERT_NE(t, nullptr) << id;
    EXPECT_FALSE(t->passed) << id;
    EXPECT_EQ(t->p_value, 0.0) << id;
    EXPECT_NE(t->note.find("1 of 200 runs diverged (runs 7)"), std::string::npos) << t->note;
  }
  // Before 1200 s every run is defined: tested, and passed.
  EXPECT_TRUE(find(ev, "REQ-NEES-02.t600")->passed);
  EXPECT_NE(find(ev, "REQ-NEES-02.t600")->p_value, 0.0);
  // The estimates stayed finite: the parameter checks are evaluated on all runs.
  EXPECT_TRUE(find(ev, "REQ-SV-01.S_v_x")->passed);
  // Consistent in the first two windows only: never from one on to the end.
  EXPECT_FALSE(ev.consistency.consistent_from.has_value()) << ev.consistency.note;
  ASSERT_EQ(ev.consistency.windows.size(), 6u);
  EXPECT_TRUE(ev.consistency.windows[0].passed);
  EXPECT_FALSE(ev.consistency.windows[2].passed);
}

TEST(VerifySeed, FixedEstimatorMakesParameterChecksNotApplicable) {
  const auto ev = verify(seed_campaign("fixed"), "fixed");
  EXPECT_TRUE(ev.pass) << ev.message;
  EXPECT_TRUE(not_applicable(ev, "REQ-SV-01", {"\"fixed\""}));
  EXPECT_TRUE(std::isnan(ev.theta_predicted_std[0]));  // a fixed estimate has no spread theory
  EXPECT_EQ(ev.theta_final_std[0], 0.0);
}

TEST(VerifySeed, ShortCampaignWindowsAreClippedOrNotApplicable) {
  Synthetic s = seed_campaign();
  s.info.duration = 1200;
  s.info.steps = 12000;
  s.info.checkpoints = {60, 300, 600, 1200};
  // A requirements file in seconds: windows clipped to the campaign or beyond it.
  const auto ev = verify(s, "short", cmkf::verification::testing::seconds_options());
  EXPECT_NE(find(ev, "REQ-NEES-01.w600-1200"), nullptr);
  EXPECT_TRUE(not_verified(ev, "REQ-NEES-01.w1800-1200"));
  // The built-in requirements are fractions of the record: every window is inside it.
  const auto scaled = verify(s, "short_scaled");
  EXPECT_TRUE(find(scaled, "REQ-NEES-01.w200-600")->applicable);
  EXPECT_TRUE(find(scaled, "REQ-NEES-01.w600-1200")->applicable);
  EXPECT_TRUE(find(scaled, "REQ-WHITE-01.r_x.lag1")->applicable);
  EXPECT_EQ(scaled.requirements.front().windows,
            (std::vector<std::pair<double, double>>{{200, 600}, {600, 1200}}));
}

// ---- integrity: missing data is an input error, never "not applicable" ---------------------

void expect_input_error(const fs::path& dir, const std::string& where) {
  try {
    (void)verify_campaign(dir);
    ADD_FAILURE() << "accepted, expected " << where;
  } catch (const cmkf::io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(where), std::string::npos) << e.what();
  }
}

// A spoiled file resealed (as a tool writing its own folder would): the records in
// campaign.json match again, so the error is the parser's own.
void expect_sealed_error(const fs::path& dir, const std::string& where) {
  cmkf::io::seal_campaign_files(dir);
  expect_input_error(dir, where);
}

// Keeps the first `lines` lines of a file.
void truncate_lines(const fs::path& p, int lines) {
  std::ifstream in(p);
  std::string text, line;
  for (int i = 0; i < lines && std::getline(in, line); ++i) text += line + "\n";
  in.close();
  std::ofstream(p) << text;
}

// The integrity tests write 20-run seed campaigns and spoil one of their files.
class VerifyIntegrity : public cmkf::verification::testing::SeedCampaignTest {};

TEST_F(VerifyIntegrity, BadInputIsLocated) {
  const auto dir = write("bad");
  fs::remove(dir / "blocks.csv");
  expect_input_error(dir, "blocks.csv:0: missing: campaign.json records this data file");
  std::ofstream(dir / "blocks.csv") << "run,block,t_start,t_end\n0,0,0,60\n";
  expect_input_error(dir, "blocks.csv:0: 33 bytes, campaign.json records");
  // Resealed (as a tool writing its own folder would): the parser's own check is reached.
  expect_sealed_error(dir, "blocks.csv:1: missing column");
  std::ofstream(dir / "campaign.json") << "{\"runs\": 20,";
  expect_input_error(dir, "campaign.json:1: malformed JSON");
  std::ofstream(dir / "campaign.json") << R"({"format": "cmkf-campaign-1", "runs": 20})";
  expect_input_error(dir, std::string("campaign.json:0: not a campaign of format ") +
                              std::string(cmkf::io::kCampaignFormat));
}

TEST_F(VerifyIntegrity, TruncatedEnsembleIsAnInputError) {
  const auto dir = write("trunc");
  // Header plus rows t = 0 .. 1200 s: the checkpoints 1800 .. 3600 s have no row.
  truncate_lines(dir / "ensemble.csv", 1 + 21);
  expect_input_error(dir, "bytes, campaign.json records");  // cut after the campaign wrote it
  cmkf::io::seal_campaign_files(dir);  // a folder sealed short: the parser still refuses it
  expect_input_error(dir, "ensemble.csv:0: no row at the checkpoint t = 1800 s");
}

TEST_F(VerifyIntegrity, MissingCheckpointColumnIsAnInputError) {
  const auto dir = write("column");
  // campaign.json announces a checkpoint that runs.csv does not hold.
  auto c = s.info;
  c.checkpoints.insert(c.checkpoints.end() - 1, 3300.0);
  cmkf::verification::testing::write_campaign_json(c, dir);
  expect_input_error(dir, "runs.csv:1: missing column 'theta_raw_S_v_x@3300'");
}

TEST_F(VerifyIntegrity, RunWithoutBlocksInAWindowIsAnInputError) {
  const auto dir = write("blocks");
  // Drops the last run's blocks (60 per run).
  truncate_lines(dir / "blocks.csv", 1 + 19 * 60);
  expect_sealed_error(dir, "blocks.csv:0: run 19 has no block inside [600, 1800] s");
}

TEST_F(VerifyIntegrity, TooFewRunsOrRowsAreInputErrors) {
  const auto dir = write("rows");
  truncate_lines(dir / "runs.csv", 1 + 19);
  expect_sealed_error(dir, "runs.csv:0: 19 rows, campaign.json says 20 runs");
  s.info.runs = 1;
  const auto one = write("one");
  expect_input_error(one, "campaign.json:0: need at least 2 runs, got 1");
}

TEST_F(VerifyIntegrity, UndefinedValueOfARunThatDidNotDivergeIsAnInputError) {
  // An empty cell is accepted only from a run whose NEES shows it diverged, and only from then
  // on: anywhere else it is missing data, located at its row.
  const auto dir = write("undefined");
  const auto blank = [](const fs::path& d, const char* file, int line, int column) {
    std::ifstream in(d / file);
    std::vector<std::string> rows;
    for (std::string l; std::getline(in, l);) rows.push_back(l);
    in.close();
    auto cells =
        cmkf::verification::testing::split_header(rows[static_cast<std::size_t>(line - 1)]);
    cells[static_cast<std::size_t>(column)].clear();
    std::string joined;
    for (std::size_t i = 0; i < cells.size(); ++i) joined += (i ? "," : "") + cells[i];
    rows[static_cast<std::size_t>(line - 1)] = joined;
    std::ofstream out(d / file);
    for (const auto& r : rows) out << r << '\n';
  };
  const auto header = cmkf::verification::testing::split_header(
      cmkf::io::runs_header(s.info.layout, s.info.checkpoints));
  const auto kurt =
      static_cast<int>(std::find(header.begin(), header.end(), "kurt_r_x") - header.begin());
  blank(dir, "runs.csv", 5, kurt);  // run 3
  expect_sealed_error(dir, "runs.csv:5: kurt_r_x is undefined");
  // Run 3 diverges at 1800 s; a NEES component of its block at 1200 s (before) is empty too.
  s.diverged_run = 3;
  s.diverged_at = 1800.0;
  const auto d2 = write("before");
  const int block20 = 1 + 3 * 60 + 20 + 1;  // the line of run 3's block 20 (1200 s)
  blank(d2, "blocks.csv", block20, 6);      // nees_comp_avg_r_x
  expect_sealed_error(d2, "blocks.csv:202: nees_comp_avg_r_x is undefined");
  // An undefined NIS in a block with a measurement is itself a divergence (NEES defined).
  s.diverged_run = -1;
  const auto d3 = write("nis");
  blank(d3, "blocks.csv", block20, 5);  // nis_avg
  cmkf::io::seal_campaign_files(d3);
  const Evidence ev = verify_campaign(d3);
  const auto* t = find(ev, "REQ-NIS-01.w600-1800");
  ASSERT_NE(t, nullptr);
  EXPECT_EQ(t->p_value, 0.0);
  EXPECT_NE(t->note.find("nis_avg undefined: 1 of 20 runs diverged (runs 3)"), std::string::npos)
      << t->note;
  EXPECT_TRUE(find(ev, "REQ-NEES-01.w600-1800")->passed);
}

TEST_F(VerifyIntegrity, AlteredOrMissingDataFileIsRefused) {
  const auto dir = write("altered");
  ASSERT_NO_THROW((void)verify_campaign(dir));
  // One digit of ensemble.csv changed, same size: only the SHA-256 tells.
  std::string text;
  {
    std::ifstream in(dir / "ensemble.csv", std::ios::binary);
    text.assign(std::istreambuf_iterator<char>(in), {});
  }
  const auto pos = text.find_first_of("123456789", text.find('\n') + 1);
  ASSERT_NE(pos, std::string::npos);
  text[pos] = text[pos] == '9' ? '8' : static_cast<char>(text[pos] + 1);
  std::ofstream(dir / "ensemble.csv", std::ios::binary) << text;
  expect_input_error(dir, "ensemble.csv:0: SHA-256");
  expect_input_error(dir, "does not match campaign.json");
  cmkf::io::seal_campaign_files(dir);
  fs::remove(dir / "runs.csv");
  expect_input_error(dir, "runs.csv:0: missing: campaign.json records this data file");
}

}  // namespace
