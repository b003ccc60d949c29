#include <gtest/gtest.h>

#include "cmkf/observability.hpp"
#include "cmkf/seed_model.hpp"
#include "test_helpers.hpp"

namespace {

using cmkf::MatrixX;

TEST(Observability, SeedModelHasIndexTwo) {
  const auto m = cmkf::seed::make_model({});
  const auto r = cmkf::analyze_observability(m.F(), m.H());
  EXPECT_TRUE(r.observable);
  EXPECT_EQ(r.index, 2);
  EXPECT_EQ(r.rank, 6);
  EXPECT_EQ(r.unobservable_directions, 0);
  EXPECT_GT(r.condition_number, 1.0);
  EXPECT_LT(r.condition_number, 1e4);
  ASSERT_EQ(r.O.rows(), 8);
  MatrixX expected(8, 6);
  expected << MatrixX(m.H()), MatrixX(m.H() * m.F());
  EXPECT_MATRIX_NEAR(expected, r.O, 0.0);
}

TEST(Observability, ChainOfIntegratorsHasIndexN) {
  // x = [p, v, a], only p measured: index 3.
  MatrixX F(3, 3);
  F << 1, 1, 0, 0, 1, 1, 0, 0, 1;
  MatrixX H(1, 3);
  H << 1, 0, 0;
  const auto r = cmkf::analyze_observability(F, H);
  EXPECT_TRUE(r.observable);
  EXPECT_EQ(r.index, 3);
}

TEST(Observability, CountsUnobservableDirections) {
  // Two decoupled blocks, the second unmeasured: 2 unobservable directions of 4.
  MatrixX F = MatrixX::Identity(4, 4);
  F(0, 1) = 1.0;
  F(2, 3) = 1.0;
  MatrixX H = MatrixX::Zero(1, 4);
  H(0, 0) = 1.0;
  const auto r = cmkf::analyze_observability(F, H);
  EXPECT_FALSE(r.observable);
  EXPECT_EQ(r.rank, 2);
  EXPECT_EQ(r.unobservable_directions, 2);
  EXPECT_NE(r.message.find("2 unobservable directions"), std::string::npos) << r.message;
  EXPECT_THROW(cmkf::ensure_observable(r), cmkf::Error);
}

TEST(Observability, SeedWithoutVelocityFixStillObservable) {
  // Position only per axis: [r v b] with r measured; index 3 (bias enters r through T^2/2).
  const auto axis =
      cmkf::seed::make_axis_model(0.1, 3600.0, 1e-3, 1e-8, 1e-6, cmkf::seed::QaForm::Note);
  const MatrixX H = MatrixX(axis.H()).topRows(1);
  const auto r = cmkf::analyze_observability(axis.F(), H);
  EXPECT_TRUE(r.observable);
  EXPECT_EQ(r.index, 3);
}

TEST(Observability, RejectsBadArguments) {
  EXPECT_THROW(cmkf::analyze_observability(MatrixX::Identity(2, 3), MatrixX::Identity(1, 2)),
               cmkf::Error);
  EXPECT_THROW(cmkf::analyze_observability(MatrixX::Identity(2, 2), MatrixX::Identity(1, 3)),
               cmkf::Error);
  cmkf::ObservabilityOptions o;
  o.rank_tolerance = 0.0;
  EXPECT_THROW(cmkf::analyze_observability(MatrixX::Identity(2, 2), MatrixX::Identity(2, 2), o),
               cmkf::Error);
}

}  // namespace
