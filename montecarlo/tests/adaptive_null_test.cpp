// An adaptive filter's null on real campaigns of a model the seed scenario is not
// (tests/data/oscillator-3state.toml; docs/math.md, "The adaptive filter's null" and "The
// asymptotic regime"): the correct "ml" filter's NEES, per-state NEES and NIS stay within the
// band its estimate's error allows, the predicted curvature term beside the measured departure,
// and nothing is rejected (the verdict is incomplete: the record ends before the asymptotic
// regime of q_b); the filter that knows theta passes; a filter with R twice the truth's
// fails however its theta is estimated.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "campaign_test_support.hpp"
#include "cmkf/montecarlo/campaign.hpp"
#include "cmkf/verification/evidence.hpp"

namespace {

namespace fs = std::filesystem;
using cmkf::mc::testing::TempDir;

const std::string kModel = std::string(CMKF_TEST_DATA_DIR) + "/oscillator-3state.toml";

cmkf::io::Evidence campaign(const fs::path& out, const std::vector<std::string>& sets,
                            std::uint64_t seed) {
  cmkf::mc::CampaignOptions o;
  o.scenario = kModel;
  o.sets = sets;
  o.sets.push_back("campaign.raw_runs=0");
  o.runs = 200;
  o.seed = seed;
  o.threads = 2;
  o.out = out.string();
  o.command = {"cmkf", "campaign", "(test)"};
  EXPECT_EQ(cmkf::mc::run_campaign(o).outcome, cmkf::io::Outcome::Done);
  return cmkf::verification::verify_campaign(out);
}

const cmkf::io::CheckResult* find(const cmkf::io::Evidence& ev, const std::string& id) {
  for (const auto& c : ev.tests)
    if (c.id == id) return &c;
  return nullptr;
}

// The band's half-width, as the check's note states it ("null mean within +-X of the dof").
double band(const cmkf::io::CheckResult& c) {
  const auto at = c.note.find("null mean within +-");
  if (at == std::string::npos) return NAN;
  return std::stod(c.note.substr(at + std::string("null mean within +-").size()));
}

TEST(AdaptiveNull, CorrectMlFilterStaysInItsBandAndNothingIsRejected) {
  const TempDir dir("cmkf_adaptive_null_", "ml");
  for (std::uint64_t seed : {11u, 12u}) {
    const auto ev = campaign(dir / ("ml" + std::to_string(seed)), {}, seed);
    // Nothing rejected; q_b's parameter checks (and q_osc's rate: 2 checkpoints in the regime)
    // are not verified in 5000 s: the verdict is incomplete, not a pass.
    EXPECT_TRUE(ev.failed_requirements.empty()) << ev.message;
    EXPECT_TRUE(ev.incomplete) << ev.message;
    EXPECT_EQ(ev.unverified_requirements,
              (std::vector<std::string>{"REQ-SV-01", "REQ-SV-02", "REQ-SV-03", "REQ-SV-04"}));
    struct Stat {
      const char* id;
      double dof;
    };
    // The built-in windows on 5000 s: [1/6, 1/2] and [1/2, 1] of the run.
    for (const Stat s :
         {Stat{"REQ-NEES-01.w833.333-2500", 3.0}, Stat{"REQ-NEES-01.w2500-5000", 3.0},
          Stat{"REQ-NEES-03.b.w833.333-2500", 1.0}, Stat{"REQ-NIS-01.w833.333-2500", 1.0},
          Stat{"REQ-NIS-01.w2500-5000", 1.0}}) {
      const auto* c = find(ev, s.id);
      ASSERT_NE(c, nullptr) << s.id;
      const double margin = band(*c);
      ASSERT_GT(margin, 0.0) << s.id << ": " << c->note;  // the band is predicted
      // The prediction beside the measurement: the curvature term (half the band) and the
      // measured departure of the Monte Carlo mean from the dof.
      std::printf("%s seed %u: measured departure %+.4f, curvature term %.4f, band +-%.4f\n", s.id,
                  static_cast<unsigned>(seed), c->statistic - s.dof, margin / 2, margin);
      EXPECT_TRUE(c->passed) << s.id << ": " << c->note;
    }
    // Outside the asymptotic regime at the end of the run, q_b's parameter checks are not
    // verified (relative sd 0.14 > 0.1 with 200 runs), q_osc's spread is judged.
    EXPECT_TRUE(find(ev, "REQ-SV-02.q_b")->not_verified);
    EXPECT_TRUE(find(ev, "REQ-SV-02.q_osc")->applicable);
  }
}

TEST(AdaptiveNull, KnownThetaPassesAndWrongRFails) {
  const TempDir dir("cmkf_adaptive_null_", "fixed");
  const auto known =
      campaign(dir / "fixed", {"filter.estimator=\"fixed\"", "filter.theta0=[0.01,0.02]"}, 21);
  EXPECT_TRUE(known.pass) << known.message;
  // No band for a filter that does not adapt.
  const auto* nees = find(known, "REQ-NEES-01.w833.333-2500");
  ASSERT_NE(nees, nullptr);
  EXPECT_EQ(nees->note.find("null mean within"), std::string::npos);
  const auto wrong_r = campaign(dir / "ml_r2", {"filter.R=[[2.0]]"}, 22);
  EXPECT_FALSE(wrong_r.pass);
  EXPECT_TRUE(cmkf::io::requirement_failed(wrong_r, "REQ-NIS-01"));
}

}  // namespace
