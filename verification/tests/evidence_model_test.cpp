// `cmkf verify` on a synthetic campaign of a model of other sizes than the seed's (3 states, 2
// measurements, 2 parameters, a measurement every 2nd step), and the requirements file: its
// reader's errors, its window forms, and every check kind dispatching to its check.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include "cmkf/covariance_matching.hpp"
#include "cmkf/lifting.hpp"
#include "cmkf/verification/evidence.hpp"
#include "evidence_test_support.hpp"
#include "seed_synthetic.hpp"
#include "verify_test_util.hpp"

namespace {

namespace fs = std::filesystem;
using cmkf::io::requirement_failed;
using namespace cmkf::verification::testing;  // the synthetic campaigns and their checks

// ---- a model of other sizes: 3 states, 2 measurements, 2 parameters, k = 2 -----------------
// (With one measurement component, covariance matching's lag-0 design had rank 1 for every
// 3-state model tried: its parameters would not be identifiable.)

constexpr int kMeasureEvery = 2;

cmkf::DynamicModel toy_model() {
  cmkf::MatrixX F{{0.9, 1.0, 0.0}, {0.0, 0.7, 1.0}, {0.0, 0.0, 0.5}};
  cmkf::MatrixX H{{1.0, 0.0, 0.0}, {0.0, 0.0, 1.0}};
  cmkf::MatrixX Q0 = cmkf::MatrixX::Zero(3, 3);
  Q0(0, 0) = 0.01;
  cmkf::MatrixX P1 = cmkf::MatrixX::Zero(3, 3), P2 = cmkf::MatrixX::Zero(3, 3);
  P1(1, 1) = 1.0;
  P2(2, 2) = 1.0;
  return cmkf::DynamicModel(F, cmkf::MatrixX(3, 0), H, Q0, {P1, P2},
                            cmkf::MatrixX::Identity(2, 2) * 0.1);
}
const Eigen::Vector2d kToyTheta{0.05, 0.2};

// Covariance matching on the lifted system (docs/math.md, "Multi-rate: the lifted system"):
// after t seconds K = floor(t / (dt k)) measurements, K - l + 1 residuals Z.
double toy_predicted_sd(double t, int i) {
  const cmkf::DynamicModel lifted = cmkf::lift_model(toy_model(), kMeasureEvery);
  const cmkf::CovarianceMatchingEstimator<cmkf::Dynamic, cmkf::Dynamic, cmkf::Dynamic> est(
      lifted, cmkf::VectorX::Constant(2, 1.0));
  const cmkf::MatrixX omega =
      cmkf::moment_covariance(est.moving_average(), lifted.Q(kToyTheta), lifted.R());
  const double K = std::floor(t / (1.0 * kMeasureEvery) + 1e-9);
  const double samples = K - est.moving_average().window + 1.0;
  return std::sqrt(
      cmkf::asymptotic_theta_covariance(est.design_pseudo_inverse(), omega, samples)(i, i));
}

Synthetic toy_campaign(const std::string& estimator = "cm") {
  Synthetic s;
  auto& c = s.info;
  c.kind = "model";
  c.name = "toy";
  c.layout.states = {"p", "q", "b"};
  c.layout.measurements = {"y_p", "y_b"};
  c.layout.parameters = {"s_q", "s_b"};
  c.layout.lags = 3;
  c.dt = 1.0;
  c.duration = 3600.0;
  c.steps = 3600;
  c.measure_every = kMeasureEvery;
  c.runs = 200;
  c.seed = 3;
  c.estimator = estimator;
  c.adaptive = estimator != "fixed";
  c.checkpoints = {300, 600, 1200, 2400, 3600};
  c.truth = matrices(toy_model(), kToyTheta);
  c.filter = matrices(toy_model(), Eigen::Vector2d(0.1, 0.1));
  s.theta_sd = toy_predicted_sd;
  return s;
}

TEST(VerifyModel, NullCampaignOfOtherSizesPasses) {
  const auto ev = verify(toy_campaign(), "toy");
  EXPECT_TRUE(ev.pass) << ev.message;
  EXPECT_EQ(ev.model, "toy");
  EXPECT_EQ(ev.model_kind, "model");
  // 2 NEES windows + 4 checkpoints >= 600 s + 3 x 2 components + 2 NIS windows + 4 NIS steps +
  // 2 x 3 whiteness lags + 2 kurtosis + 4 checks x 2 parameters.
  EXPECT_EQ(applicable(ev), 2 + 4 + 6 + 2 + 4 + 6 + 2 + 8);
  EXPECT_EQ(find(ev, "REQ-NEES-02.t600")->dof, 200.0 * 3);
  EXPECT_EQ(find(ev, "REQ-NIS-02.t600")->dof, 200.0 * 2);
  const auto* nis = find(ev, "REQ-NIS-01.w600-1800");
  EXPECT_LT(*nis->lower, 2.0);
  EXPECT_GT(*nis->upper, 2.0);
  EXPECT_NE(find(ev, "REQ-WHITE-01.y_b.lag3"), nullptr);
  EXPECT_EQ(find(ev, "REQ-WHITE-01.y_b.lag4"), nullptr);
  ASSERT_NE(find(ev, "REQ-SV-02.s_b"), nullptr);
  EXPECT_EQ(ev.theta_true, (std::vector<double>{0.05, 0.2}));
  EXPECT_DOUBLE_EQ(ev.theta_predicted_std[1], toy_predicted_sd(3600, 1));
  EXPECT_GT(ev.theta_crb_std[1], 0.0);
  EXPECT_LT(ev.theta_crb_std[1], ev.theta_predicted_std[1]);  // the bound is below any estimator
  EXPECT_FALSE(ev.to_json()["estimates"].contains("S_v_true"));
}

TEST(VerifyModel, SpreadCountsMeasurementsNotBaseSteps) {
  // Estimates that spread as if every base step brought a measurement (sd smaller by about
  // sqrt 2) must fail the spread requirement.
  Synthetic s = toy_campaign();
  s.theta_sd = [](double t, int i) { return toy_predicted_sd(t * kMeasureEvery, i); };
  const auto ev = verify(s, "toy_rate");
  EXPECT_FALSE(find(ev, "REQ-SV-02.s_q")->passed);
  EXPECT_FALSE(find(ev, "REQ-SV-02.s_b")->passed);
  EXPECT_TRUE(find(ev, "REQ-SV-01.s_q")->passed);
}

TEST(VerifyModel, CheckpointBetweenMeasurementsHasNoNisTest) {
  // A method reason, not missing data: at an odd base step no measurement arrives (k = 2), so
  // there is no NIS there; the NEES is defined at every step.
  Synthetic s = toy_campaign();
  s.info.checkpoints = {300, 600, 1201, 2400, 3600};
  s.ensemble_every = 1.0;
  const auto ev = verify(s, "toy_odd");
  EXPECT_TRUE(
      not_applicable(ev, "REQ-NIS-02.t1201", {"no measurement at t = 1201 s (one every 2 steps)"}));
  EXPECT_TRUE(find(ev, "REQ-NEES-02.t1201")->applicable);
  EXPECT_TRUE(find(ev, "REQ-NIS-02.t2400")->applicable);
}

TEST(VerifyModel, InflatedNeesAndNisFail) {
  Synthetic s = toy_campaign();
  s.nees_scale = 1.3;
  auto ev = verify(s, "toy_nees");
  EXPECT_TRUE(requirement_failed(ev, "REQ-NEES-01"));
  EXPECT_TRUE(requirement_failed(ev, "REQ-NEES-03"));
  EXPECT_FALSE(requirement_failed(ev, "REQ-NIS-01"));
  s = toy_campaign();
  s.nis_scale = 1.3;
  ev = verify(s, "toy_nis");
  EXPECT_TRUE(requirement_failed(ev, "REQ-NIS-01"));
  EXPECT_FALSE(requirement_failed(ev, "REQ-NEES-01"));
}

TEST(VerifyModel, UserEstimatorHasNoSpreadPredictionButABound) {
  const auto ev = verify(toy_campaign("my_filter"), "toy_user");
  // Nothing rejected, but the spread requirements cannot be verified without a prediction: the
  // verdict is incomplete, naming them (a user drops or tailors them in its requirements file).
  EXPECT_FALSE(ev.pass);
  EXPECT_TRUE(ev.incomplete) << ev.message;
  EXPECT_TRUE(ev.failed_requirements.empty());
  EXPECT_TRUE(find(ev, "REQ-SV-02.s_q")->not_verified);
  EXPECT_TRUE(
      not_verified(ev, "REQ-SV-02.s_q",
                   {"no asymptotic prediction for estimator my_filter", "Cramer-Rao bound sd"}));
  EXPECT_FALSE(find(ev, "REQ-SV-03.s_q")->applicable);
  // Its bias and rate are asymptotic properties, judged where the Cramer-Rao bound, below any
  // estimator's sd, says the estimate can be in its asymptotic regime (docs/math.md, "The
  // asymptotic regime"): s_b from 662 s on (relative bound 0.043 at 1 h), s_q not within the
  // hour (0.229 at 1 h, above the 0.1 of 200 runs).
  EXPECT_TRUE(find(ev, "REQ-SV-01.s_b")->applicable);
  EXPECT_TRUE(find(ev, "REQ-SV-04.s_b")->applicable);
  EXPECT_TRUE(
      not_verified(ev, "REQ-SV-01.s_q",
                   {"not in the asymptotic regime at t = 3600 s", "Cramer-Rao relative sd 0.229"}));
  EXPECT_TRUE(not_verified(ev, "REQ-SV-04.s_q", {"0 of 5 checkpoints in the asymptotic regime"}));
  EXPECT_TRUE(std::isnan(ev.theta_predicted_std[0]));
  EXPECT_GT(ev.theta_crb_std[0], 0.0);
  EXPECT_GT(ev.convergence[0].efficiency.back(), 0.0);
}

TEST(VerifyModel, ModelWithoutParametersVerifiesConsistencyOnly) {
  Synthetic s = toy_campaign("fixed");
  s.info.layout.parameters.clear();
  s.info.truth.Phi.clear();
  s.info.filter.Phi.clear();
  s.info.truth.theta.resize(0);
  s.info.filter.theta.resize(0);
  const auto ev = verify(s, "toy_none");
  EXPECT_TRUE(ev.pass) << ev.message;
  EXPECT_TRUE(ev.parameters.empty());
  EXPECT_TRUE(ev.convergence.empty());
  EXPECT_FALSE(find(ev, "REQ-SV-01")->applicable);
}

// ---- requirements and the check table ------------------------------------------------------

TEST(Requirements, BuiltinParsesAndErrorsAreLocated) {
  const auto set = cmkf::verification::load_requirements("builtin");
  EXPECT_EQ(set.alpha_family, 0.01);
  EXPECT_GE(set.requirements.size(), 10u);
  const fs::path p =
      fs::temp_directory_path() / ("cmkf_req_" + std::to_string(::getpid()) + ".toml");
  auto expect = [&](const std::string& text, const std::string& where) {
    expect_read_error(p, text, where, [](const std::string& file) {
      (void)cmkf::verification::load_requirements(file);
    });
  };
  const std::string ok =
      "[[requirement]]\nid = \"A\"\nstatement = \"s\"\nmethod = \"test\"\n"
      "level = \"system\"\napplies_to = \"all\"\n";
  expect(ok + "check = \"magic\"\nwindows = [[0, 1]]\n", ":7: unknown check 'magic' (known: ");
  expect(ok + "check = \"sv_bias\"\nwindows = [[0, 1]]\n", ":7: unknown check 'sv_bias'");
  expect(ok + "check = \"nees_window\"\nwindows = [[5, 1]]\n", ":8: window [5, 1]");
  expect("alpha_family = 2\n" + ok, ":1: alpha_family must be in");
  expect(ok + "check = \"nees_window\"\nwindows = [[0, 1]]\nextra = 1\n",
         ":9: unknown requirement key");
  // Fractions of the record: "a/b", "p%" or a decimal in [0, 1], ordered like seconds.
  const std::string nees = ok + "check = \"nees_window\"\nwindows = ";
  expect(nees + "[[\"abc\", \"1\"]]\n", ":8: window bound \"abc\" is not a fraction");
  expect(nees + "[[\"1/0\", \"1\"]]\n", ":8: window bound \"1/0\": divides by 0");
  expect(nees + "[[\"0\", \"150%\"]]\n", ":8: window bound \"150%\" = 1.5 of the record");
  expect(nees + "[[\"1/2\", \"1/4\"]]\n", ":8: window [0.5, 0.25] (of the record)");
  expect(nees + "[[true, 1]]\n", ":8: a window bound is seconds");
  expect(nees + "[[-1, 1]]\n", ":8: window bound -1 s");
  std::ofstream(p) << nees + "[[\"1/6\", \"50%\"], [\"0.5\", \"1\"], [100, \"1\"]]\n";
  auto fractions = cmkf::verification::load_requirements(p.string());
  cmkf::verification::resolve_windows(fractions, 180.0);
  EXPECT_EQ(fractions.requirements.front().windows,
            (std::vector<std::pair<double, double>>{{30, 90}, {90, 180}, {100, 180}}));
  cmkf::verification::resolve_windows(fractions, 60.0);  // [100 s, 60 s]: beyond the record
  EXPECT_EQ(fractions.requirements.front().windows.back(), (std::pair<double, double>{100, 60}));
  fs::remove(p);
}

TEST(Requirements, EveryCheckKindDispatchesToItsCheck) {
  // One requirement per row of the check table, each with one window: the results of each
  // requirement are the ones its check produces (count, dof, figure).
  struct Row {
    const char* check;
    int results;
    std::optional<double> dof;
    const char* figure;
  };
  // Toy campaign: n = 3, m = 2, 3 lags, 2 parameters, 200 runs, checkpoints 600, 1200, 2400 in
  // the window. dof is that of the reference distribution: t tests across runs N - 1, the
  // per-step chi-square N n or N m; none for the kurtosis z-test (normal reference).
  const std::vector<Row> rows{{"nees_window", 1, 199.0, "nees"},
                              {"nees_steps", 3, 600.0, "nees"},
                              {"nees_components", 3, 199.0, "nees_comp"},
                              {"nis_window", 1, 199.0, "nis"},
                              {"nis_steps", 3, 400.0, "nis"},
                              {"whiteness", 6, 199.0, "whiteness"},
                              {"kurtosis", 2, std::nullopt, "whiteness"},
                              {"theta_bias", 2, 199.0, "theta"},
                              {"theta_spread", 2, 199.0, "theta"},
                              {"theta_exceedance", 2, std::nullopt, "theta_exceedance"},
                              {"theta_rate", 2, std::nullopt, "theta_rate"}};
  std::string toml = "alpha_family = 0.01\n";
  for (const auto& r : rows)
    toml += fmt::format(
        "[[requirement]]\nid = \"R-{0}\"\nstatement = \"s\"\nmethod = \"test\"\ncheck = "
        "\"{0}\"\nwindows = [[600, 3000]]\nlevel = \"system\"\napplies_to = \"all\"\n",
        r.check);
  const fs::path p =
      fs::temp_directory_path() / ("cmkf_req_all_" + std::to_string(::getpid()) + ".toml");
  std::ofstream(p) << toml;
  cmkf::verification::VerifyOptions o;
  o.requirements = p.string();
  const auto ev = verify(toy_campaign(), "toy_table", o);
  fs::remove(p);
  for (const auto& r : rows) {
    int n = 0;
    for (const auto& t : ev.tests) {
      if (t.requirement != std::string("R-") + r.check) continue;
      ++n;
      EXPECT_TRUE(t.applicable) << t.id << ": " << t.note;
      EXPECT_EQ(t.figure, r.figure) << t.id;
      if (r.dof) {
        EXPECT_EQ(t.dof, r.dof) << t.id;
      }
    }
    EXPECT_EQ(n, r.results) << r.check;
  }
}

}  // namespace
