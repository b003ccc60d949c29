#include <gtest/gtest.h>

#include "cmkf/covariance_matching.hpp"
#include "cmkf/seed_model.hpp"
#include "cmkf/simulator.hpp"
#include "lti_fixtures.hpp"
#include "test_helpers.hpp"

namespace {

using cmkf::MatrixX;
using cmkf::VectorX;
using SeedEstimator = cmkf::CovarianceMatchingEstimator<6, 4, 2>;
using DynEstimator = cmkf::CovarianceMatchingEstimator<cmkf::Dynamic, cmkf::Dynamic, cmkf::Dynamic>;

// Feeding the exact Gamma(0) to the least-squares step returns theta (the affine moment model
// is exact and the design has full rank), to a tolerance of a few condition numbers times eps.
TEST(CovarianceMatching, ExactMomentReturnsThetaForSeed) {
  const auto model = cmkf::seed::make_model({});
  SeedEstimator est(model, VectorX::Constant(2, 2e-6));
  const VectorX theta = (VectorX(2) << 1e-6, 3.7e-7).finished();
  const MatrixX gamma0 =
      cmkf::autocovariance(est.moving_average(), MatrixX(model.Q(theta)), MatrixX(model.R()), 0);
  const VectorX got = est.theta_from_moment(gamma0);
  EXPECT_MATRIX_REL_NEAR(theta, got, 1e-9);
}

class ExactMomentGeneric : public ::testing::TestWithParam<int> {};
TEST_P(ExactMomentGeneric, ReturnsTheta) {
  const auto model = cmkf::testing::system_with_index(GetParam());
  DynEstimator est(model, VectorX::Constant(2, 1.0));
  const VectorX theta = (VectorX(2) << 0.25, 1.5).finished();
  const MatrixX g0 = cmkf::autocovariance(est.moving_average(), model.Q(theta), model.R(), 0);
  EXPECT_MATRIX_REL_NEAR(theta, est.theta_from_moment(g0), 1e-9);
}
INSTANTIATE_TEST_SUITE_P(Index, ExactMomentGeneric, ::testing::Values(1, 2, 3));

TEST(CovarianceMatching, FirstSampleAfterWindowAndOneStep) {
  const auto model = cmkf::seed::make_model({});
  SeedEstimator est(model, VectorX::Constant(2, 2e-6));
  cmkf::seed::TruthSimulator sim({}, 1, 0);
  est.start(sim.fix());
  auto u = sim.advance();
  est.update(u, sim.fix());  // z_1: window of 2 filled, no Z yet
  EXPECT_EQ(est.estimate().samples, 0);
  EXPECT_FALSE(est.estimate().admissible);
  EXPECT_TRUE(std::isnan(est.estimate().theta_latest(0)));
  EXPECT_MATRIX_NEAR(VectorX::Constant(2, 2e-6), est.estimate().theta, 0.0);
  u = sim.advance();
  est.update(u, sim.fix());  // z_2: first Z
  EXPECT_EQ(est.estimate().samples, 1);
  for (int k = 0; k < 100; ++k) {
    u = sim.advance();
    est.update(u, sim.fix());
  }
  EXPECT_EQ(est.estimate().samples, 101);
}

// The seed's admissibility rule: a non-positive raw estimate is not used; the last admissible
// one stays in force, and refusals are counted.
TEST(CovarianceMatching, InadmissibleEstimateKeepsLastAdmissible) {
  const auto model = cmkf::seed::make_model({});
  SeedEstimator est(model, VectorX::Constant(2, 2e-6));
  cmkf::seed::TruthParameters tp;
  tp.S_v = {0.0, 0.0};  // truth without VRW: raw estimates straddle zero
  cmkf::seed::TruthSimulator sim(tp, 3, 0);
  est.start(sim.fix());
  VectorX last_admissible = est.estimate().theta;
  std::int64_t refused = 0;
  for (int k = 0; k < 3000; ++k) {
    const auto u = sim.advance();
    est.update(u, sim.fix());
    const auto& e = est.estimate();
    if (e.samples == 0) continue;
    const bool positive = (e.theta_latest.array() > 0).all();
    ASSERT_EQ(e.admissible, positive);
    if (positive) {
      last_admissible = e.theta_latest;
    } else {
      ++refused;
    }
    ASSERT_TRUE(cmkf::testing::MatrixNear(last_admissible, e.theta, 0.0));
  }
  EXPECT_EQ(est.estimate().inadmissible_steps, refused);
  EXPECT_GT(refused, 0);
}

TEST(CovarianceMatching, RejectsBadConstruction) {
  const auto model = cmkf::seed::make_model({});
  EXPECT_THROW(SeedEstimator(model, VectorX::Constant(3, 1e-6)), cmkf::Error);
  EXPECT_THROW(SeedEstimator(model, VectorX::Constant(2, -1e-6)), cmkf::Error);
  SeedEstimator est(model, VectorX::Constant(2, 1e-6));
  EXPECT_THROW(est.update(Eigen::Vector2d::Zero(), Eigen::Vector4d::Zero()), cmkf::Error);
  est.start(Eigen::Vector4d::Zero());
  Eigen::Vector4d bad = Eigen::Vector4d::Zero();
  bad(2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(est.update(Eigen::Vector2d::Zero(), bad), cmkf::Error);
}

// Unidentifiable parameterisation: two parameters with proportional effect on Gamma(0).
TEST(CovarianceMatching, RefusesUnidentifiableParameters) {
  auto base = cmkf::testing::system_with_index(2);
  std::vector<MatrixX> phi{base.Phi()[0], 2.0 * base.Phi()[0]};
  const cmkf::DynamicModel m(base.F(), base.B(), base.H(), base.Q0(), phi, base.R());
  try {
    DynEstimator est(m, VectorX::Constant(2, 1.0));
    FAIL() << "unidentifiable basis accepted";
  } catch (const cmkf::Error& e) {
    EXPECT_NE(std::string(e.what()).find("rank 1 of 2"), std::string::npos) << e.what();
  }
}

TEST(CovarianceMatching, PsdRuleAcceptsNegativeParametersWhileQStaysPsd) {
  auto base = cmkf::testing::system_with_index(1);
  // With Q0 = I, theta_0 = -0.5 on e1 e1^T still gives a PSD Q; theta_0 = -2 does not.
  cmkf::CovarianceMatchingOptions o;
  o.admissibility = cmkf::Admissibility::PsdCovariance;
  const cmkf::DynamicModel m(base.F(), base.B(), base.H(), MatrixX::Identity(2, 2), base.Phi(),
                             base.R());
  DynEstimator psd(m, VectorX::Constant(2, 1.0), o);
  EXPECT_TRUE(psd.admissible((VectorX(2) << -0.5, 0.1).finished()));
  EXPECT_FALSE(psd.admissible((VectorX(2) << -2.0, 0.1).finished()));
  DynEstimator positive(m, VectorX::Constant(2, 1.0));
  EXPECT_FALSE(positive.admissible((VectorX(2) << -0.5, 0.1).finished()));
  EXPECT_TRUE(positive.admissible((VectorX(2) << 0.5, 0.1).finished()));
}

}  // namespace
