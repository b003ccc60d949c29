// The paired comparison over a model file's campaigns (2 noise parameters, names from the
// layout), on synthetic campaign directories written in the one format: the numbers against a
// recomputation from runs.csv, one CSV row per estimator x parameter x checkpoint, refusal of
// unpaired campaigns at the differing value, byte reproducibility. (comparison_test.cpp runs
// the same on real seed campaigns through the engine.)
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cmkf/format/csv.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/reports/comparison.hpp"
#include "comparison_model.hpp"
#include "synthetic_campaign.hpp"
#include "test_dirs.hpp"

namespace {

// Synthetic campaigns carry evidence made in code: compared with the check of its records only.
cmkf::reports::ComparisonResult compare(const std::filesystem::path& out,
                                        const std::vector<std::filesystem::path>& dirs) {
  return cmkf::reports::detail::compare_campaigns(
      out, dirs, {}, cmkf::reports::detail::EvidenceCheck::kJudgedRecords);
}

namespace fs = std::filesystem;
using cmkf::reports::testing::model_campaign;
using cmkf::reports::testing::read_file;
using cmkf::reports::testing::SyntheticCampaign;
using cmkf::reports::testing::write_campaign;
using nlohmann::json;

class ComparisonSyntheticTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = cmkf::reports::testing::fresh_test_dir("cmkf_comparison_synthetic");
    write_campaign(root_ / "ml", campaign("ml", 1));
    write_campaign(root_ / "cm", campaign("cm", 2));
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(root_, ec);
  }
  static SyntheticCampaign campaign(const std::string& estimator, std::uint64_t data_seed) {
    SyntheticCampaign s = model_campaign();
    s.estimator = estimator;
    s.data_seed = data_seed;
    s.raw_runs = 0;
    return s;
  }
  fs::path root_;
};

TEST_F(ComparisonSyntheticTest, ComparesEveryParameterOfTheModelByName) {
  const auto r = compare(root_ / "out", {root_ / "ml", root_ / "cm"});
  EXPECT_EQ(r.estimators, (std::vector<std::string>{"ml", "cm"}));
  EXPECT_TRUE(r.warnings.empty()) << r.warnings.front();
  const json cmp = json::parse(read_file(r.json));
  EXPECT_EQ(cmp["format"], "cmkf-comparison-3");
  EXPECT_EQ(cmp["model"], "tracker");
  EXPECT_EQ(cmp["measure_every"], 2);
  EXPECT_EQ(cmp["parameters"].get<std::vector<std::string>>(),
            (std::vector<std::string>{"q_acc", "q_drift"}));
  const SyntheticCampaign s = model_campaign();
  for (const auto& est : cmp["estimators"]) {
    const std::string name = est["name"];
    SCOPED_TRACE(name);
    EXPECT_EQ(est["dir"], "../" + name);
    const auto runs = cmkf::io::parse_csv_any(read_file(root_ / name / "runs.csv"), "runs.csv");
    ASSERT_EQ(est["parameters"].size(), 2U);
    for (std::size_t i = 0; i < 2; ++i) {
      const json& p = est["parameters"][i];
      EXPECT_EQ(p["parameter"], s.layout.parameters[i]);
      EXPECT_EQ(p["truth"].get<double>(), s.theta_true[i]);
      ASSERT_EQ(p["checkpoints"].size(), s.checkpoints.size());
      for (std::size_t k = 0; k < s.checkpoints.size(); ++k) {
        const json& pt = p["checkpoints"][k];
        const std::size_t c = cmkf::io::column(
            runs, cmkf::io::col::theta_raw_at(s.layout.parameters[i], s.checkpoints[k]));
        double mean = 0.0, var = 0.0;
        for (const auto& row : runs.rows) mean += row[c];
        mean /= static_cast<double>(runs.rows.size());
        for (const auto& row : runs.rows) var += (row[c] - mean) * (row[c] - mean);
        const double sd = std::sqrt(var / static_cast<double>(runs.rows.size() - 1));
        EXPECT_NEAR(pt["mean"].get<double>(), mean, 1e-12 * std::abs(mean));
        EXPECT_NEAR(pt["sd"].get<double>(), sd, 1e-12 * sd);
        EXPECT_NEAR(pt["rel_bias"].get<double>(), mean / s.theta_true[i] - 1.0, 1e-12);
        EXPECT_NEAR(pt["mc_rel_sd"].get<double>(), sd / s.theta_true[i], 1e-12);
        const double crb = pt["crb_sd"].get<double>();
        EXPECT_NEAR(pt["efficiency"].get<double>(), crb * crb / (sd * sd), 1e-9);
      }
    }
  }
  // One CSV row per estimator x parameter x checkpoint, after the header.
  const std::string csv = read_file(r.csv);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 2 * 2 * 3);
  EXPECT_EQ(csv.rfind("estimator,parameter,t,", 0), 0U);
  EXPECT_NE(csv.find("\ncm,q_drift,600,"), std::string::npos);
  // The documents and figures name the parameters and say what the targets are.
  const std::string md = read_file(r.markdown);
  EXPECT_NE(md.find("Against the comparison targets"), std::string::npos);
  EXPECT_EQ(md.find("issue"), std::string::npos);
  EXPECT_NE(md.find("model 'tracker'"), std::string::npos);
  for (const auto& id : r.figures) {
    const std::string svg = read_file(root_ / "out/figures" / (id + ".svg"));
    EXPECT_NE(svg.find(">q_acc</text>"), std::string::npos) << id;
    EXPECT_NE(svg.find(">q_drift</text>"), std::string::npos) << id;
  }
  EXPECT_EQ(r.figures, (std::vector<std::string>{"compare_theta_spread", "compare_efficiency"}));
}

TEST_F(ComparisonSyntheticTest, UnpairedCampaignsAreRefusedAtTheDifferingValue) {
  SyntheticCampaign other = campaign("cm", 3);
  other.theta_true[1] = 3e-4;
  fs::remove_all(root_ / "cm");
  write_campaign(root_ / "cm", other);
  try {
    (void)compare(root_ / "out", {root_ / "ml", root_ / "cm"});
    ADD_FAILURE() << "unpaired campaigns were compared";
  } catch (const cmkf::io::InputError& e) {
    const std::string what = e.what();
    EXPECT_EQ(fs::path(e.file()), root_ / "cm" / "campaign.json") << what;
    EXPECT_GT(e.line(), 1) << what;
    EXPECT_NE(what.find("model.truth.theta[1]: 0.0003 here but 0.0002 in "), std::string::npos)
        << what;
  }
  EXPECT_FALSE(fs::exists(root_ / "out" / "comparison.json"));
}

TEST_F(ComparisonSyntheticTest, SameInputsGiveTheSameBytes) {
  const auto a = compare(root_ / "a", {root_ / "ml", root_ / "cm"});
  const auto b = compare(root_ / "b", {root_ / "ml", root_ / "cm"});
  for (const char* f : {"comparison.json", "comparison.csv", "comparison.md", "comparison.html",
                        "figures/compare_theta_spread.svg", "figures/compare_efficiency.svg"})
    EXPECT_EQ(read_file(root_ / "a" / f), read_file(root_ / "b" / f)) << f;
}

}  // namespace
