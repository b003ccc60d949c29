#pragma once
// The seed scenario's layout as a synthetic campaign (synthetic_campaign.hpp) for the `cmkf
// verify` tests: the seed model's matrices, its predicted sd of the raw estimate, 200 runs of
// 1 h.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "cmkf/covariance_matching.hpp"
#include "cmkf/fisher.hpp"
#include "cmkf/lifting.hpp"
#include "cmkf/seed_model.hpp"
#include "synthetic_campaign.hpp"

namespace cmkf::verification::testing {

inline cmkf::io::ModelMatrices matrices(const cmkf::DynamicModel& m, Eigen::VectorXd theta) {
  cmkf::io::ModelMatrices x;
  x.F = m.F();
  x.B = m.B();
  x.H = m.H();
  x.Q0 = m.Q0();
  x.Phi = m.Phi();
  x.R = m.R();
  x.theta = std::move(theta);
  return x;
}

// ---- the seed's layout ---------------------------------------------------------------------

// Asymptotic sd of the seed's raw estimate after t seconds, computed as before the campaign
// format was generic: the fixed-size seed model, first Z at step 2 (round(t / dt) - 1 samples).
inline double seed_predicted_sd(double t) {
  const auto m = cmkf::seed::make_model({});
  cmkf::CovarianceMatchingEstimator<6, 4, 2> est(m, cmkf::VectorX::Constant(2, 1.0));
  const cmkf::MatrixX omega = cmkf::moment_covariance(
      est.moving_average(), cmkf::MatrixX(m.Q(cmkf::VectorX::Constant(2, 1e-6))),
      cmkf::MatrixX(m.R()));
  return std::sqrt(cmkf::asymptotic_theta_covariance(est.design_pseudo_inverse(), omega,
                                                     std::round(t / 0.1) - 1.0)(0, 0));
}

inline Synthetic seed_campaign(const std::string& estimator = "cm") {
  Synthetic s;
  auto& c = s.info;
  c.kind = "seed";
  c.name = "seed";
  c.layout.states = {"r_x", "v_x", "b_x", "r_y", "v_y", "b_y"};
  c.layout.measurements = {"r_x", "v_x", "r_y", "v_y"};
  c.layout.parameters = {"S_v_x", "S_v_y"};
  c.layout.raw_extra = {"acc_err_x", "acc_err_y"};
  c.dt = 0.1;
  c.duration = 3600.0;
  c.steps = 36000;
  c.runs = 200;
  c.seed = 1;
  c.estimator = estimator;
  c.adaptive = estimator != "fixed";
  c.checkpoints = {60, 300, 600, 1200, 1800, 2400, 3000, 3600};
  const cmkf::DynamicModel m = cmkf::to_dynamic(cmkf::seed::make_model({}));
  c.truth = matrices(m, Eigen::VectorXd::Constant(2, 1e-6));
  c.filter = matrices(m, Eigen::VectorXd::Constant(2, 2e-6));
  s.theta_sd = [](double t, int) { return seed_predicted_sd(t); };
  return s;
}

/// Tests on small seed campaigns: `s` is the seed's with 20 runs (few to write, enough for every
/// check), and what write() and remove_later() name is removed when the test ends.
class SeedCampaignTest : public ::testing::Test {
 protected:
  SeedCampaignTest() { s.info.runs = 20; }
  ~SeedCampaignTest() override {
    for (const auto& p : written_) std::filesystem::remove_all(p);
  }
  /// Writes `s` as the campaign folder `name`.
  std::filesystem::path write(const std::string& name) {
    written_.push_back(write_campaign(s, name));
    return written_.back();
  }
  void remove_later(std::filesystem::path p) { written_.push_back(std::move(p)); }

  Synthetic s = seed_campaign();

 private:
  std::vector<std::filesystem::path> written_;
};

}  // namespace cmkf::verification::testing
