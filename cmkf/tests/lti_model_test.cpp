#include <gtest/gtest.h>

#include <initializer_list>
#include <limits>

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

// One spoiled part of a valid model and a fragment of the error it must raise.
struct Spoiled {
  void (*spoil)(Parts&);
  const char* fragment;
};

void expect_errors(std::initializer_list<Spoiled> cases) {
  for (const auto& c : cases) {
    Parts p;
    c.spoil(p);
    expect_error(p, c.fragment);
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
  expect_errors({
      {[](Parts& p) { p.F = MatrixX::Identity(2, 3); }, "F must be square"},
      {[](Parts& p) { p.B = MatrixX::Ones(3, 1); }, "B must have 2 rows"},
      {[](Parts& p) { p.H = MatrixX::Ones(1, 3); }, "H must be"},
      {[](Parts& p) { p.R = MatrixX::Identity(2, 2); }, "R must be 1x1"},
      {[](Parts& p) { p.Phi = {}; }, "at least one parameter"},
  });
}

TEST(LtiModel, RejectsNonFiniteAndNonPsd) {
  expect_errors({
      {[](Parts& p) { p.F(0, 1) = std::numeric_limits<double>::quiet_NaN(); },
       "F has a non-finite"},
      {[](Parts& p) { p.R(0, 0) = 0.0; }, "R must be positive definite"},
      {[](Parts& p) { p.R(0, 0) = -1.0; }, "R must be positive definite"},
      {[](Parts& p) { p.Q0 << 1, 2, 0, 1; }, "Q0 is not symmetric"},
      {[](Parts& p) { p.Phi[0] << 1, 2, 2, 1; },  // eigenvalues 3, -1
       "Phi_0 must be positive semidefinite"},
      {[](Parts& p) { p.Q0(1, 1) = std::numeric_limits<double>::infinity(); },
       "Q0 has a non-finite"},
  });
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
