// The parameter checks hold only where the estimator's asymptotic theory does (docs/math.md,
// "The asymptotic regime"): synthetic seed campaigns of an "ml" estimator at its Cramer-Rao
// bound, at the wrong rate, on records too short for the theory, and of covariance matching,
// whose theory is exact.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "cmkf/verification/evidence.hpp"
#include "evidence_test_support.hpp"
#include "seed_synthetic.hpp"

namespace {

using cmkf::verification::testing::find;
using cmkf::verification::testing::not_verified;
using cmkf::verification::testing::seed_campaign;
using cmkf::verification::testing::Synthetic;
using cmkf::verification::testing::verify;

// The seed's Cramer-Rao bound on S_v: relative sd 0.0187 at 1 h, as 1 / sqrt(t).
constexpr double kCrbRelativeAtHour = 0.0187;
double crb_sd(double t) { return kCrbRelativeAtHour * 1e-6 * std::sqrt(3600.0 / t); }

TEST(AsymptoticRegime, EfficientEstimatorPassesAndOneAtTheWrongRateFails) {
  Synthetic s = seed_campaign("ml");
  s.theta_sd = [](double t, int) { return crb_sd(t); };
  const auto ev = verify(s, "regime_ml");
  const auto* rate = find(ev, "REQ-SV-04.S_v_x");
  ASSERT_NE(rate, nullptr);
  EXPECT_TRUE(rate->applicable);
  EXPECT_TRUE(rate->passed) << rate->note;
  // 60 s is outside the regime (relative bound 0.145 > 0.1 with 200 runs); 300 s on is inside.
  EXPECT_NE(rate->note.find("checkpoints 300 to 3600 s (7 of 8"), std::string::npos) << rate->note;
  // Converging as t^(-1/4) to the same sd at 1 h: the spread there is right, the rate is not.
  s.theta_sd = [](double t, int) { return crb_sd(3600.0) * std::pow(3600.0 / t, 0.25); };
  const auto slow = verify(s, "regime_slow");
  EXPECT_TRUE(find(slow, "REQ-SV-04.S_v_x")->applicable);
  EXPECT_FALSE(find(slow, "REQ-SV-04.S_v_x")->passed);
  EXPECT_FALSE(find(slow, "REQ-SV-04.S_v_y")->passed);
  EXPECT_TRUE(find(slow, "REQ-SV-02.S_v_x")->passed);
}

// A record that ends before the regime: the asymptotic checks are not verified there, with the
// relative sd and the bound in each check's note field; with fewer runs the bound is wider,
// 0.1 (200 / N)^(1/4), and the same record is judged.
TEST(AsymptoticRegime, RecordEndingBeforeTheRegimeIsNotJudgedAsymptotically) {
  Synthetic s = seed_campaign("ml");
  s.info.duration = 60.0;
  s.info.steps = 600;
  s.info.checkpoints = {50, 55, 60};
  s.block = 5.0;  // whole blocks in the windows of a 60 s record
  s.ensemble_every = 5.0;
  s.theta_sd = [](double t, int) { return crb_sd(t); };
  const auto ev = verify(s, "regime_short");
  for (const char* id : {"REQ-SV-01.S_v_x", "REQ-SV-02.S_v_x", "REQ-SV-03.S_v_x"})
    EXPECT_TRUE(not_verified(ev, id,
                             {"not in the asymptotic regime at t = 60 s",
                              "predicted relative sd 0.145", "above the 0.1", "200 runs"}));
  EXPECT_TRUE(not_verified(ev, "REQ-SV-04.S_v_x", {"0 of 3 checkpoints in the asymptotic regime"}));
  s.info.runs = 25;  // the bound is 0.1 * 8^(1/4) = 0.168
  const auto few = verify(s, "regime_short_few");
  EXPECT_TRUE(find(few, "REQ-SV-01.S_v_x")->applicable);
  EXPECT_TRUE(find(few, "REQ-SV-02.S_v_x")->applicable);
  EXPECT_TRUE(find(few, "REQ-SV-04.S_v_x")->applicable);
}

// Covariance matching's raw estimate is linear in the sample moments: unbiased at every step,
// its covariance the sandwich, so its checks need no regime (0.32 relative sd at 1 h).
TEST(AsymptoticRegime, ExactTheoryNeedsNoRegime) {
  const auto ev = verify(seed_campaign("cm"), "regime_cm");
  for (const char* id :
       {"REQ-SV-01.S_v_x", "REQ-SV-02.S_v_x", "REQ-SV-03.S_v_x", "REQ-SV-04.S_v_x"}) {
    ASSERT_NE(find(ev, id), nullptr) << id;
    EXPECT_TRUE(find(ev, id)->applicable) << id;
  }
}

}  // namespace
