#include <gtest/gtest.h>

#include "cmkf/lti_model.hpp"
#include "test_helpers.hpp"

namespace {

using cmkf::DynamicModel;
using cmkf::MatrixX;

struct Parts {
  MatrixX F = MatrixX::Identity(2, 2), B = MatrixX::Ones(2, 1), H = MatrixX::Identity(1, 2);
  MatrixX Q0 = MatrixX::Zero(2, 2), R = MatrixX::Identity(1, 1);
  std::vector<MatrixX> Phi{MatrixX::Identity(2, 2)};
  DynamicModel make() const { return DynamicModel(F, B, H, Q0, Phi, R); }
};

void expect_error(const Parts& p, const std::string& fragment) {
  try {
    (void)p.make();
    FAIL() << "expected cmkf::Error containing '" << fragment << "'";
  } catch (const cmkf::Error& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(LtiModel, AcceptsValidModelAndComputesQ) {
  Parts p;
  p.Phi.push_back(MatrixX::Ones(2, 2));
  const auto m = p.make();
  EXPECT_EQ(m.states(), 2);
  EXPECT_EQ(m.measurements(), 1);
  EXPECT_EQ(m.inputs(), 1);
  EXPECT_EQ(m.parameters(), 2);
  Eigen::VectorXd theta(2);
  theta << 2.0, 0.5;
  MatrixX expected = 2.0 * MatrixX::Identity(2, 2) + 0.5 * MatrixX::Ones(2, 2);
  EXPECT_MATRIX_NEAR(expected, m.Q(theta), 0.0);
}

TEST(LtiModel, RejectsBadDimensions) {
  Parts p;
  p.F = MatrixX::Identity(2, 3);
  expect_error(p, "F must be square");
  p = Parts{};
  p.B = MatrixX::Ones(3, 1);
  expect_error(p, "B must have 2 rows");
  p = Parts{};
  p.H = MatrixX::Ones(1, 3);
  expect_error(p, "H must be");
  p = Parts{};
  p.R = MatrixX::Identity(2, 2);
  expect_error(p, "R must be 1x1");
  p = Parts{};
  p.Phi = {};
  expect_error(p, "at least one parameter");
}

TEST(LtiModel, RejectsNonFiniteAndNonPsd) {
  Parts p;
  p.F(0, 1) = std::numeric_limits<double>::quiet_NaN();
  expect_error(p, "F has a non-finite");
  p = Parts{};
  p.R(0, 0) = 0.0;
  expect_error(p, "R must be positive definite");
  p = Parts{};
  p.R(0, 0) = -1.0;
  expect_error(p, "R must be positive definite");
  p = Parts{};
  p.Q0 << 1, 2, 0, 1;
  expect_error(p, "Q0 is not symmetric");
  p = Parts{};
  p.Phi[0] << 1, 2, 2, 1;  // eigenvalues 3, -1
  expect_error(p, "Phi_0 must be positive semidefinite");
  p = Parts{};
  p.Q0(1, 1) = std::numeric_limits<double>::infinity();
  expect_error(p, "Q0 has a non-finite");
}

TEST(LtiModel, FixedSizeRoundTripsToDynamic) {
  cmkf::LtiModel<2, 1, 1> m(Eigen::Matrix2d::Identity(), Eigen::Vector2d(0.5, 1.0),
                            Eigen::RowVector2d(1.0, 0.0), Eigen::Matrix2d::Zero(),
                            {Eigen::Matrix2d::Identity()}, Eigen::Matrix<double, 1, 1>(2.0));
  const auto d = cmkf::to_dynamic(m);
  EXPECT_MATRIX_NEAR(m.F(), d.F(), 0.0);
  EXPECT_MATRIX_NEAR(m.B(), d.B(), 0.0);
  EXPECT_MATRIX_NEAR(m.R(), d.R(), 0.0);
}

TEST(LtiModel, QRejectsWrongThetaSize) {
  Parts p;
  const auto m = p.make();
  EXPECT_THROW((void)m.Q(Eigen::VectorXd::Ones(3)), cmkf::Error);
}

}  // namespace
