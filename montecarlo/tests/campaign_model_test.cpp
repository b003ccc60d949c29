// `cmkf campaign` on a model file, in-process: the generic kernel's campaigns keep the engine's
// exactness (byte-identical outputs for 1 vs 2 threads, shards merged vs one campaign, an
// interruption followed by --resume), write the one campaign format with the model's names,
// refuse recording grids off the measurement cadence, and run a user filter through
// CampaignOptions::filter_factory (merge rebuilds its plan without the filter).
#include <gtest/gtest.h>

#include <unistd.h>

#include <Eigen/Cholesky>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "campaign_test_support.hpp"
#include "cmkf/filter_under_test.hpp"
#include "cmkf/format/campaign_format.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/montecarlo/campaign.hpp"

namespace {

namespace fs = std::filesystem;
using cmkf::mc::testing::expect_same_outputs;
using cmkf::mc::testing::slurp;
using cmkf::mc::testing::TempDir;
using cmkf::io::InputError;
using cmkf::mc::CampaignOptions;

// A planar constant-velocity target measured in position every second base step; q is the
// white-noise acceleration PSD (Phi = q [dt^3/3 dt^2/2; dt^2/2 dt] per axis).
constexpr const char* kModel = R"(dt = 0.5
duration = 60.0

[model]
states = ["p_x", "v_x", "p_y", "v_y"]
state_units = ["m", "m/s", "m", "m/s"]
inputs = []
measurements = ["p_x", "p_y"]
parameters = ["q"]
F = [[1.0, 0.5, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.5], [0.0, 0.0, 0.0, 1.0]]
H = [[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]]
Q0 = [[0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]]
Phi = [[[0.041666666666666664, 0.125, 0.0, 0.0], [0.125, 0.5, 0.0, 0.0],
        [0.0, 0.0, 0.041666666666666664, 0.125], [0.0, 0.0, 0.125, 0.5]]]
R = [[1.0, 0.0], [0.0, 1.0]]
x0 = [0.0, 1.0, 0.0, 1.0]
P0 = [[100.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 100.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
measure_every = 2

[model.input]
kind = "zero"

[truth]
theta = [0.01]

[filter]
theta0 = [0.02]
estimator = "cm"

[campaign]
runs = 24
seed = 5
record_every = 4
block = 10.0
raw_runs = 2
checkpoints = [10.0, 30.0, 60.0]
chunk_runs = 4
)";

// A scratch directory holding the model file as tracker.toml.
struct ModelDir : TempDir {
  explicit ModelDir(const std::string& name) : TempDir("cmkf_campaign_model_", name) {
    std::ofstream(*this / "tracker.toml") << kModel;
  }
};

CampaignOptions options(const TempDir& d, const std::string& out, std::vector<std::string> sets) {
  CampaignOptions o;
  o.scenario = (d / "tracker.toml").string();
  o.sets = std::move(sets);
  o.out = (d / out).string();
  o.command = {"cmkf", "campaign", "(test)"};
  return o;
}


std::string first_line(const fs::path& f) {
  std::ifstream in(f);
  std::string line;
  std::getline(in, line);
  return line;
}

std::vector<std::string> lines(const fs::path& f) {
  std::ifstream in(f);
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

TEST(CampaignModel, ThreadsShardsAndResumeGiveIdenticalBytes) {
  ModelDir d("exact");
  ASSERT_EQ(cmkf::mc::run_campaign(options(d, "one", {})).outcome, cmkf::io::Outcome::Done);
  CampaignOptions two = options(d, "two", {});
  two.threads = 2;
  ASSERT_EQ(cmkf::mc::run_campaign(two).outcome, cmkf::io::Outcome::Done);
  expect_same_outputs(d / "one", d / "two", 2);

  cmkf::mc::MergeOptions m;
  for (int k = 0; k < 3; ++k) {
    CampaignOptions s = options(d, "s" + std::to_string(k), {});
    s.shard = std::to_string(k) + "/3";
    ASSERT_EQ(cmkf::mc::run_campaign(s).outcome, cmkf::io::Outcome::Done);
    m.inputs.push_back((d / ("s" + std::to_string(k))).string());
  }
  m.out = (d / "merged").string();
  ASSERT_EQ(cmkf::mc::run_merge(m).outcome, cmkf::io::Outcome::Done);
  expect_same_outputs(d / "one", d / "merged", 2);

  // Stopped before the first run, then resumed.
  std::atomic<bool> stop{true};
  CampaignOptions a = options(d, "resumed", {});
  a.stop = &stop;
  EXPECT_EQ(cmkf::mc::run_campaign(a).outcome, cmkf::io::Outcome::Stopped);
  a.stop = nullptr;
  a.resume = true;
  ASSERT_EQ(cmkf::mc::run_campaign(a).outcome, cmkf::io::Outcome::Done);
  expect_same_outputs(d / "one", d / "resumed", 2);
}

TEST(CampaignModel, WritesTheSharedFormatWithTheModelsNames) {
  ModelDir d("format");
  ASSERT_EQ(cmkf::mc::run_campaign(options(d, "c", {})).outcome, cmkf::io::Outcome::Done);
  const cmkf::io::CampaignInfo info =
      cmkf::io::read_campaign_info((d / "c" / "campaign.json").string());
  EXPECT_EQ(info.kind, "model");
  EXPECT_EQ(info.name, "tracker");
  EXPECT_EQ(info.layout.states, (std::vector<std::string>{"p_x", "v_x", "p_y", "v_y"}));
  EXPECT_EQ(info.layout.measurements, (std::vector<std::string>{"p_x", "p_y"}));
  EXPECT_EQ(info.layout.parameters, std::vector<std::string>{"q"});
  EXPECT_EQ(info.measure_every, 2);
  EXPECT_EQ(info.steps, 120);
  EXPECT_EQ(info.runs, 24);
  EXPECT_EQ(info.seed, 5u);
  EXPECT_EQ(info.estimator, "cm");
  EXPECT_TRUE(info.adaptive);
  EXPECT_EQ(info.truth.theta, Eigen::VectorXd::Constant(1, 0.01));
  EXPECT_EQ(info.filter.theta, Eigen::VectorXd::Constant(1, 0.02));
  EXPECT_EQ(info.filter.H.rows(), 2);
  EXPECT_EQ(first_line(d / "c" / "ensemble.csv"), cmkf::io::ensemble_header(info.layout));
  EXPECT_EQ(first_line(d / "c" / "runs.csv"),
            cmkf::io::runs_header(info.layout, info.checkpoints));
  EXPECT_EQ(first_line(d / "c" / "blocks.csv"), cmkf::io::blocks_header(info.layout));
  EXPECT_EQ(first_line(d / "c" / "raw" / "run_0001.csv"), cmkf::io::raw_header(info.layout));
  // Rows at k = 0, 4, ..., 120 (every one a measurement step), one per run, one per run and
  // 10 s block.
  EXPECT_EQ(lines(d / "c" / "ensemble.csv").size(), 1u + 31u);
  EXPECT_EQ(lines(d / "c" / "runs.csv").size(), 1u + 24u);
  EXPECT_EQ(lines(d / "c" / "blocks.csv").size(), 1u + 24u * 6u);
  // The model as the campaign ran it, for merge and --resume.
  const auto j = nlohmann::json::parse(slurp(d / "c" / "campaign.json"));
  EXPECT_TRUE(j["config"].contains("model"));
  EXPECT_EQ(j["runs_in_outputs"], 24);
}

TEST(CampaignModel, RecordingOffTheMeasurementCadenceIsRefused) {
  ModelDir d("cadence");
  for (const char* set : {"campaign.record_every=3", "campaign.block=10.5"}) {
    try {
      cmkf::mc::run_campaign(options(d, "c", {set}));
      ADD_FAILURE() << set << " accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("measure_every"), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(d / "c" / "campaign.json"));
  }
}

// A user's filter: the textbook Kalman filter with the true q (no parameters estimated).
class UserKf final : public cmkf::FilterUnderTest {
 public:
  std::string_view name() const override { return "user_kf"; }
  void start(const cmkf::FilterContext& c) override {
    x_ = c.x0;
    P_ = c.P0;
    F_.setIdentity(4, 4);
    F_(0, 1) = F_(2, 3) = c.dt;
    H_.setZero(2, 4);
    H_(0, 0) = H_(1, 2) = 1.0;
    const double dt = c.dt, q = 0.01;
    Q_.setZero(4, 4);
    for (int a = 0; a < 2; ++a) {
      Q_(2 * a, 2 * a) = q * dt * dt * dt / 3.0;
      Q_(2 * a, 2 * a + 1) = Q_(2 * a + 1, 2 * a) = q * dt * dt / 2.0;
      Q_(2 * a + 1, 2 * a + 1) = q * dt;
    }
  }
  void predict(const Eigen::VectorXd&) override {
    x_ = F_ * x_;
    P_ = F_ * P_ * F_.transpose() + Q_;
  }
  void update(const Eigen::VectorXd& z) override {
    nu_ = z - H_ * x_;
    S_ = H_ * P_ * H_.transpose() + Eigen::MatrixXd::Identity(2, 2);
    const Eigen::MatrixXd K = Eigen::LLT<Eigen::MatrixXd>(S_).solve(H_ * P_).transpose();
    x_ += K * nu_;
    const Eigen::MatrixXd M = Eigen::MatrixXd::Identity(4, 4) - K * H_;
    P_ = M * P_ * M.transpose() + K * K.transpose();  // Joseph form, R = I
  }
  const Eigen::VectorXd& state() const override { return x_; }
  const Eigen::MatrixXd& covariance() const override { return P_; }
  const Eigen::VectorXd& innovation() const override { return nu_; }
  const Eigen::MatrixXd& innovation_covariance() const override { return S_; }

 private:
  Eigen::MatrixXd F_, H_, Q_, P_, S_;
  Eigen::VectorXd x_, nu_;
};

TEST(CampaignModel, UserFilterRunsThroughTheFactoryAndMergesWithoutIt) {
  ModelDir d("user");
  const auto with_user = [&](const std::string& out, const std::string& shard) {
    CampaignOptions o = options(d, out, {});
    o.filter_factory = [] { return std::make_unique<UserKf>(); };
    o.filter_name = "user_kf";
    o.shard = shard;
    return cmkf::mc::run_campaign(o).outcome;
  };
  ASSERT_EQ(with_user("one", ""), cmkf::io::Outcome::Done);
  const cmkf::io::CampaignInfo info =
      cmkf::io::read_campaign_info((d / "one" / "campaign.json").string());
  EXPECT_EQ(info.estimator, "user_kf");
  EXPECT_FALSE(info.adaptive);  // it reports no parameters
  const auto j = nlohmann::json::parse(slurp(d / "one" / "campaign.json"));
  EXPECT_EQ(j["config"]["user_filter"]["name"], "user_kf");

  ASSERT_EQ(with_user("s0", "0/2"), cmkf::io::Outcome::Done);
  ASSERT_EQ(with_user("s1", "1/2"), cmkf::io::Outcome::Done);
  cmkf::mc::MergeOptions m;
  m.inputs = {(d / "s0").string(), (d / "s1").string()};
  m.out = (d / "merged").string();
  ASSERT_EQ(cmkf::mc::run_merge(m).outcome, cmkf::io::Outcome::Done);
  expect_same_outputs(d / "one", d / "merged", 2);

  // The built-in filter's shards are another configuration.
  CampaignOptions builtin = options(d, "b1", {});
  builtin.shard = "1/2";
  ASSERT_EQ(cmkf::mc::run_campaign(builtin).outcome, cmkf::io::Outcome::Done);
  m.inputs = {(d / "s0").string(), (d / "b1").string()};
  m.out = (d / "mixed").string();
  EXPECT_THROW(cmkf::mc::run_merge(m), InputError);
}

// verify chooses the predicted spread of theta by the recorded estimator's name: a user's
// filter may not take a built-in estimator's name (nor covariance matching's old one).
TEST(CampaignModel, UserFilterNamedLikeABuiltInEstimatorIsRefused) {
  ModelDir d("user_name");
  for (const char* name : {"ml", "cm", "gls", "seed", "fixed"}) {
    CampaignOptions o = options(d, std::string("out_") + name, {});
    o.filter_factory = [] { return std::make_unique<UserKf>(); };
    o.filter_name = name;
    try {
      (void)cmkf::mc::run_campaign(o);
      ADD_FAILURE() << name << " was accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("a built-in estimator's"), std::string::npos)
          << e.what();
    }
    EXPECT_FALSE(fs::exists(d / (std::string("out_") + name) / "campaign.json")) << name;
  }
}

}  // namespace
