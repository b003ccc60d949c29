// evidence.json: what `cmkf verify` writes reads back to the same evidence, and a malformed
// document is refused with the key that is wrong.
#include "cmkf/format/evidence_format.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>

#include "cmkf/format/input_error.hpp"

namespace cmkf::io {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Evidence sample(const std::string& kind) {
  Evidence e;
  e.pass = false;
  e.alpha_family = 0.01;
  e.message = "fail: 1 of 2 checks rejected";
  e.runs = 40;
  e.estimator = "cm";
  e.model = kind == "seed" ? "seed" : "toy";
  e.model_kind = kind;
  Requirement a{"REQ-A",       "the NEES shall be n",       "test",
                "nees_window", {{600, 1800}, {1800, 3600}}, "system",
                "all"};
  Requirement b{"REQ-B", "unbiased", "test", "theta_bias", {{0, 3600}}, "system", "adaptive"};
  e.requirements = {a, b};
  CheckResult t1;
  t1.id = "REQ-A.w600-1800";
  t1.requirement = "REQ-A";
  t1.statistic = 6.1;
  t1.dof = 6;
  t1.lower = 5.5;
  t1.upper = 6.5;
  t1.p_value = 0.2;
  t1.p_adjusted = 0.4;
  t1.window = "[600, 1800] s";
  t1.figure = std::string(figure::kNees);
  CheckResult t2 = t1;
  t2.id = "REQ-A.w1800-3600";
  t2.statistic = 7.5;
  t2.p_value = 1e-9;
  t2.p_adjusted = 2e-9;
  t2.passed = false;
  t2.note = "mean of window averages";
  CheckResult t3;
  t3.id = "REQ-B.q";
  t3.requirement = "REQ-B";
  t3.applicable = false;
  t3.note = "not applicable: no asymptotic prediction for estimator mine";
  e.tests = {t1, t2, t3};
  e.failed_requirements = {"REQ-A"};
  e.parameters = {"q", "r"};
  e.theta_true = {1e-6, 2e-6};
  e.theta_final_mean = {1.1e-6, 1.9e-6};
  e.theta_final_std = {3e-7, 4e-7};
  e.theta_predicted_std = {3.2e-7, kNaN};
  e.theta_crb_std = {1.8e-8, kNaN};
  e.checkpoints = {60, 3600};
  for (const auto& p : e.parameters) {
    ParameterConvergence c;
    c.parameter = p;
    c.rms_error = {1e-6, 1e-7};
    c.predicted_sd = {kNaN, 3e-7};
    c.mean = {1e-6, 1.1e-6};
    c.mc_sd = {2e-6, 3e-7};
    c.crb_sd = {1e-7, 1.8e-8};
    c.efficiency = {0.01, kNaN};
    c.exceedance = {{60, 5e-7, 0.5, 0.4, 0.6}, {3600, 5e-7, 0.1, 0.05, 0.2}};
    e.convergence.push_back(c);
  }
  e.consistency.window_length = 600;
  e.consistency.alpha_each = 0.01 / 12;
  e.consistency.consistent_from = 1200.0;
  e.consistency.note = "NEES and NIS pass from 1200 s on";
  e.consistency.windows = {{0, 600, 9.0, 1e-5, 4.2, 0.3, false},
                           {600, 1200, 6.1, 0.4, 4.0, 0.9, true}};
  e.judged = {{"campaign.json", 1234, 56, std::string(64, 'a')}};
  e.requirements_source = "requirements/mine.toml";
  e.requirements_toml = "alpha_family = 0.01\n";
  e.requirements_sha256 = std::string(64, 'b');
  return e;
}

TEST(EvidenceFormat, RoundTripReproducesTheDocument) {
  for (const std::string kind : {"seed", "model"}) {
    const Evidence e = sample(kind);
    const nlohmann::json j = e.to_json();
    EXPECT_EQ(j["format"], kEvidenceFormat);
    EXPECT_EQ(j["model"], e.model);
    const Evidence back = evidence_from_json(j, "evidence.json");
    EXPECT_EQ(back.to_json(), j) << kind;
    EXPECT_EQ(back.pass, e.pass);
    EXPECT_EQ(back.requirements[0].windows, e.requirements[0].windows);
    ASSERT_EQ(back.tests.size(), 3u);
    EXPECT_EQ(back.tests[1].p_value, 1e-9);
    EXPECT_EQ(back.tests[0].dof, 6.0);
    EXPECT_FALSE(back.tests[2].applicable);
    EXPECT_TRUE(std::isnan(back.theta_predicted_std[1]));  // null reads back as undefined
    EXPECT_EQ(back.theta_crb_std[0], 1.8e-8);
    EXPECT_EQ(back.convergence[1].parameter, "r");
    EXPECT_EQ(back.consistency.consistent_from, 1200.0);
    // The seed keeps format 1's S_v_* names, with the same values; a model file does not.
    EXPECT_EQ(j["estimates"].contains("S_v_true"), kind == "seed");
    if (kind == "seed") {
      EXPECT_EQ(j["estimates"]["S_v_crb_std"], j["estimates"]["theta_crb_std"]);
    }
  }
}

TEST(EvidenceFormat, ReadsAFileAndLocatesMalformedJson) {
  const auto p = std::filesystem::temp_directory_path() /
                 ("cmkf_evidence_" + std::to_string(::getpid()) + ".json");
  std::ofstream(p) << sample("model").to_json().dump(2);
  EXPECT_EQ(read_evidence(p.string()).to_json(), sample("model").to_json());
  std::ofstream(p) << "{\n\"format\": \"cmkf-evidence-2\",\n";
  try {
    (void)read_evidence(p.string());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(":3: malformed JSON"), std::string::npos) << e.what();
  }
  std::filesystem::remove(p);
  EXPECT_THROW((void)read_evidence(p.string()), InputError);
}

TEST(EvidenceFormat, MalformedEvidenceIsRejectedNamingTheKey) {
  auto expect = [](const std::function<void(nlohmann::json&)>& edit, const std::string& what) {
    nlohmann::json j = sample("model").to_json();
    edit(j);
    try {
      (void)evidence_from_json(j, "ev.json");
      ADD_FAILURE() << "accepted: " << what;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("ev.json:0: " + what), std::string::npos) << e.what();
    }
  };
  expect([](auto& j) { j["format"] = "cmkf-evidence-2"; },
         "not evidence of format " + std::string(kEvidenceFormat));
  // Format 3 (covariance matching as "seed") is made again by `cmkf verify`, never read: a
  // report recomputes the evidence and requires the file's very bytes.
  expect([](auto& j) { j["format"] = "cmkf-evidence-3"; },
         "not evidence of format " + std::string(kEvidenceFormat));
  // What the verdict was computed from is part of the evidence: without it a report could not
  // tell evidence of this folder's data from another's.
  expect([](auto& j) { j.erase("judged"); }, "missing key 'judged'");
  expect([](auto& j) { j["judged"]["files"] = nlohmann::json::array(); }, "\"files\" must be");
  expect([](auto& j) { j.erase("requirements_applied"); }, "missing key 'requirements_applied'");
  expect([](auto& j) { j["requirements_applied"]["toml"] = 5; },
         "'requirements_applied.toml' must be a string");
  expect([](auto& j) { j.erase("verdict"); }, "missing key 'verdict'");
  expect([](auto& j) { j["verdict"] = "maybe"; }, "'verdict' must be");
  // An incomplete verdict names what was not verified, and a check is one or the other.
  expect([](auto& j) { j["verdict"] = "incomplete"; },
         "'verdict' is \"incomplete\" exactly when no requirement failed");
  expect([](auto& j) { j.erase("unverified_requirements"); },
         "missing key 'unverified_requirements'");
  expect([](auto& j) { j["unverified_requirements"] = {"REQ-Z"}; },
         "'unverified_requirements' names an unknown requirement 'REQ-Z'");
  expect([](auto& j) { j["tests"][0].erase("not_verified"); },
         "missing key 'tests[0].not_verified'");
  expect([](auto& j) { j["tests"][0]["not_verified"] = true; },
         "'tests[0].' is applicable and not verified at once");
  expect([](auto& j) { j["runs"] = -1; }, "'runs' must be a non-negative integer");
  expect([](auto& j) { j["tests"][0]["p_value"] = 1.5; },
         "'tests[0].' p-values must lie in [0, 1]");
  expect([](auto& j) { j["tests"][0]["statistic"] = nullptr; },
         "'tests[0].statistic' must be a number");
  expect([](auto& j) { j["tests"][1]["requirement"] = "REQ-Z"; },
         "'tests[1].requirement' names an unknown requirement 'REQ-Z'");
  expect([](auto& j) { j["requirements"][0]["windows"][0] = {1}; },
         "'requirements[0].windows[0]' must be [start, end]");
  expect([](auto& j) { j["estimates"]["theta_true"].push_back(1.0); },
         "'estimates.theta_true' has 3 entries, the model 2 parameters");
  expect([](auto& j) { j["estimates"]["theta_true"][0] = nullptr; },
         "'estimates.theta_true[0]' must be a number");
  expect([](auto& j) { j["convergence"]["parameters"][1]["parameter"] = "q"; },
         "'convergence.parameters[1].parameter' is 'q', expected 'r'");
  expect([](auto& j) { j["convergence"]["parameters"][0]["mc_sd"].push_back(1.0); },
         "'convergence.parameters[0].mc_sd' has 3 entries, expected 2");
  expect([](auto& j) { j["consistency"].erase("windows"); }, "missing key 'consistency.windows'");
  expect([](auto& j) { j["model_kind"] = "toy"; }, "'model_kind' must be");
}

}  // namespace
}  // namespace cmkf::io
