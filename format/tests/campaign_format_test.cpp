#include "cmkf/format/campaign_format.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cmkf/format/input_error.hpp"

namespace cmkf::io {
namespace {

CampaignInfo two_state() {
  CampaignInfo c;
  c.kind = "model";
  c.name = "toy";
  c.layout.states = {"p", "v"};
  c.layout.measurements = {"y"};
  c.layout.parameters = {"q"};
  c.dt = 0.5;
  c.duration = 10.0;
  c.steps = 20;
  c.measure_every = 2;
  c.runs = 3;
  c.seed = 7;
  c.estimator = "ml";
  c.checkpoints = {5.0, 10.0};
  ModelMatrices m;
  m.F = Eigen::MatrixXd{{1.0, 0.5}, {0.0, 1.0}};
  m.B = Eigen::MatrixXd(2, 0);
  m.H = Eigen::MatrixXd{{1.0, 0.0}};
  m.Q0 = Eigen::MatrixXd::Zero(2, 2);
  m.Phi = {Eigen::MatrixXd{{0.125, 0.25}, {0.25, 0.5}}};
  m.R = Eigen::MatrixXd{{0.01}};
  m.theta = Eigen::VectorXd::Constant(1, 0.3);
  c.truth = m;
  c.filter = m;
  c.filter.theta[0] = 0.6;
  return c;
}

nlohmann::json document(const CampaignInfo& c) {
  return {{"format", kCampaignFormat}, {"runs", c.runs}, {"seed", c.seed}, {"model", c.model_json()}};
}

TEST(CampaignFormat, HeadersFollowTheLayout) {
  const CampaignInfo c = two_state();
  EXPECT_EQ(blocks_header(c.layout), "run,block,t_start,t_end,nees_avg,nis_avg,nees_comp_avg_p,"
                                     "nees_comp_avg_v,steps");
  const std::string runs = runs_header(c.layout, c.checkpoints);
  EXPECT_NE(runs.find(",theta_q@5,theta_raw_q@5,theta_q@10,theta_raw_q@10,rho_y_1,"), std::string::npos);
  EXPECT_NE(runs.find(",rho_y_5,white_steps,kurt_y"), std::string::npos);
  EXPECT_EQ(raw_header(c.layout), "t,true_p,true_v,est_p,est_v,sd_p,sd_v,theta_q,theta_raw_q,nees,nis");
  EXPECT_EQ(files::raw_file_name(3), "run_0003.csv");
}

TEST(CampaignFormat, ModelRoundTrips) {
  const CampaignInfo c = two_state();
  const CampaignInfo r = campaign_info_from_json(document(c), "campaign.json");
  EXPECT_EQ(r.layout.states, c.layout.states);
  EXPECT_EQ(r.layout.parameters, c.layout.parameters);
  EXPECT_EQ(r.measure_every, 2);
  EXPECT_EQ(r.truth.F, c.truth.F);
  EXPECT_EQ(r.truth.B.rows(), 2);
  EXPECT_EQ(r.truth.B.cols(), 0);
  EXPECT_EQ(r.filter.theta[0], 0.6);
  EXPECT_EQ(r.checkpoints, c.checkpoints);
}

// Format 4 differs from 5 only in covariance matching's old name "seed", read as "cm" in the
// model and in the recorded configuration (estimator_name.hpp); format 5 keeps every name.
TEST(CampaignFormat, Format4IsReadWithTheCurrentEstimatorName) {
  CampaignInfo c = two_state();
  c.estimator = "seed";
  nlohmann::json j = document(c);
  j["config"] = {{"filter", {{"estimator", "seed"}}}};
  EXPECT_EQ(campaign_info_from_json(j, "c.json").estimator, "seed");
  j["format"] = std::string(kCampaignFormatOldEstimatorName);
  const CampaignInfo r = campaign_info_from_json(j, "c.json");
  EXPECT_EQ(r.estimator, "cm");
  ASSERT_TRUE(r.config);
  EXPECT_EQ((*r.config)["filter"]["estimator"], "cm");
  j["config"]["filter"]["estimator"] = {"ml", "seed"};
  EXPECT_EQ((*campaign_info_from_json(j, "c.json").config)["filter"]["estimator"],
            nlohmann::json({"ml", "cm"}));
  j["model"]["estimator"] = "ml";
  j["config"] = {{"filter", {{"gls", {{"lags", 2}}}}}};
  const CampaignInfo ml = campaign_info_from_json(j, "c.json");
  EXPECT_EQ(ml.estimator, "ml");
  EXPECT_EQ(*ml.config, j["config"]);
  j["format"] = "cmkf-campaign-3";
  EXPECT_THROW((void)campaign_info_from_json(j, "c.json"), InputError);
}

TEST(CampaignFormat, MalformedModelIsLocated) {
  nlohmann::json j = document(two_state());
  j["model"]["truth"]["F"] = {{1.0, 2.0}};
  try {
    (void)campaign_info_from_json(j, "c.json");
    FAIL() << "accepted a 1x2 F";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "c.json");
    EXPECT_NE(std::string(e.what()).find("model.truth.F"), std::string::npos);
  }
  j = document(two_state());
  j["format"] = "cmkf-campaign-1";
  EXPECT_THROW((void)campaign_info_from_json(j, "c.json"), InputError);
  j = document(two_state());
  j["model"].erase("states");
  EXPECT_THROW((void)campaign_info_from_json(j, "c.json"), InputError);
  EXPECT_THROW((void)campaign_info_from_json(nlohmann::json::array({1, 2}), "c.json"), InputError);
}

}  // namespace
}  // namespace cmkf::io
