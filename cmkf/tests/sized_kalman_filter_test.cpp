// SizedKalmanFilter against KalmanFilter<Dynamic, ...> for every size of its table and for a
// size outside it: same equations, so the same numbers to rounding (sized_kalman_filter.hpp).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <cmath>

#include "cmkf/error.hpp"
#include "cmkf/kalman_filter.hpp"
#include "cmkf/random.hpp"
#include "cmkf/sized_kalman_filter.hpp"
#include "test_helpers.hpp"

namespace {

using cmkf::MatrixX;
using cmkf::VectorX;
using DynamicFilter = cmkf::KalmanFilter<cmkf::Dynamic, cmkf::Dynamic, cmkf::Dynamic>;

MatrixX random_matrix(cmkf::RandomStream& rng, int rows, int cols) {
  MatrixX a(rows, cols);
  for (int j = 0; j < cols; ++j)
    for (int i = 0; i < rows; ++i) a(i, j) = rng.normal();
  return a;
}

// A random stable model with n states, m measurements and 2 inputs; Q0 and Phi_0 PSD, R PD.
cmkf::DynamicModel random_model(cmkf::RandomStream& rng, int n, int m) {
  MatrixX F = random_matrix(rng, n, n);
  F *= 0.9 / std::max(1.0, F.operatorNorm());
  const MatrixX G = random_matrix(rng, n, n);
  const MatrixX L = random_matrix(rng, m, m);
  return cmkf::DynamicModel(F, random_matrix(rng, n, 2), random_matrix(rng, m, n),
                            0.01 * G * G.transpose(), {MatrixX::Identity(n, n)},
                            L * L.transpose() + MatrixX::Identity(m, m));
}

void expect_same_filter(int n, int m, bool fixed) {
  cmkf::RandomStream rng({2026, static_cast<std::uint64_t>(n), static_cast<std::uint64_t>(m)});
  const cmkf::DynamicModel model = random_model(rng, n, m);
  const VectorX x0 = random_matrix(rng, n, 1);
  const MatrixX P0 = MatrixX::Identity(n, n);
  const MatrixX Q = model.Q(VectorX::Constant(1, 0.02));
  cmkf::SizedKalmanFilter sized(model, x0, P0);
  DynamicFilter reference(model, x0, P0);
  EXPECT_EQ(sized.fixed_size(), fixed) << n << "x" << m;
  for (int k = 0; k < 40; ++k) {
    const VectorX u = random_matrix(rng, 2, 1);
    const VectorX z = random_matrix(rng, m, 1);
    sized.predict(u, Q);
    reference.predict(u, Q);
    sized.update(z);
    reference.update(z);
    ASSERT_TRUE(cmkf::testing::MatrixNear(reference.x(), sized.x(), 1e-13, 1e-11))
        << n << "x" << m << " k " << k;
    ASSERT_TRUE(cmkf::testing::MatrixNear(reference.P(), sized.P(), 1e-13, 1e-11));
    ASSERT_TRUE(cmkf::testing::MatrixNear(reference.last_innovation().nu,
                                          sized.last_innovation().nu, 1e-13, 1e-11));
    ASSERT_TRUE(cmkf::testing::MatrixNear(reference.last_innovation().S,
                                          sized.last_innovation().S, 1e-13, 1e-11));
    ASSERT_NEAR(reference.last_innovation().nis, sized.last_innovation().nis,
                1e-10 * (1.0 + reference.last_innovation().nis));
  }
}

TEST(SizedKalmanFilter, EveryTableSizeMatchesTheDynamicFilter) {
  // The table is compiled in unless the build turns it off (CMKF_SIZED_KALMAN=OFF).
  ASSERT_EQ(cmkf::sized_kalman_sizes().empty(), CMKF_SIZED_KALMAN == 0);
  for (const auto& [n, m] : cmkf::sized_kalman_sizes()) expect_same_filter(n, m, true);
}

TEST(SizedKalmanFilter, SizesOutsideTheTableRunDynamic) {
  expect_same_filter(11, 3, false);
  expect_same_filter(3, 7, false);
}

TEST(SizedKalmanFilter, CopyContinuesBitForBitAndResetRestarts) {
  cmkf::RandomStream rng({7, 0, 0});
  const cmkf::DynamicModel model = random_model(rng, 6, 4);
  const VectorX x0 = VectorX::Zero(6);
  const MatrixX P0 = MatrixX::Identity(6, 6);
  const MatrixX Q = model.Q(VectorX::Constant(1, 0.02));
  cmkf::SizedKalmanFilter a(model, x0, P0);
  const VectorX u = VectorX::Ones(2), z = VectorX::Ones(4);
  a.predict(u, Q);
  a.update(z);
  cmkf::SizedKalmanFilter b(a);
  a.predict(u, Q);
  b.predict(u, Q);
  EXPECT_EQ(a.x(), b.x());
  EXPECT_EQ(a.P(), b.P());
  b.reset(x0, P0);
  EXPECT_EQ(b.x(), x0);
  EXPECT_EQ(b.P(), P0);
}

TEST(SizedKalmanFilter, WrongSizesAreRefused) {
  cmkf::RandomStream rng({8, 0, 0});
  const cmkf::DynamicModel model = random_model(rng, 4, 2);
  cmkf::SizedKalmanFilter f(model, VectorX::Zero(4), MatrixX::Identity(4, 4));
  const MatrixX Q = model.Q(VectorX::Constant(1, 0.02));
  EXPECT_THROW(f.update(VectorX::Zero(3)), cmkf::Error);
  EXPECT_THROW(f.predict(VectorX::Zero(1), Q), cmkf::Error);
  EXPECT_THROW(f.predict(VectorX::Zero(2), MatrixX::Identity(3, 3)), cmkf::Error);
  EXPECT_THROW(f.reset(VectorX::Zero(5), MatrixX::Identity(4, 4)), cmkf::Error);
  EXPECT_THROW(cmkf::SizedKalmanFilter(model, VectorX::Zero(4), -MatrixX::Identity(4, 4)),
               cmkf::Error);
}

TEST(SizedWhiten, MatchesTheCholeskySolveAtEverySizeAndRefusesNonDefinite) {
  cmkf::RandomStream rng({9, 0, 0});
  for (int n = 1; n <= cmkf::kSizedMaxWhiten + 2; ++n) {
    const MatrixX A = random_matrix(rng, n, n);
    const MatrixX P = A * A.transpose() + 0.1 * MatrixX::Identity(n, n);
    const VectorX e = random_matrix(rng, n, 1);
    VectorX y(n);
    ASSERT_TRUE(cmkf::sized_whiten(e, P, y)) << n;
    const Eigen::LLT<MatrixX> llt(P);
    EXPECT_TRUE(cmkf::testing::MatrixNear(VectorX(llt.matrixL().solve(e)), y, 1e-12, 1e-11))
        << n;
    EXPECT_NEAR(y.squaredNorm(), e.dot(llt.solve(e)), 1e-10 * (1.0 + y.squaredNorm())) << n;
    MatrixX bad = P;
    bad(n - 1, n - 1) = -1.0;
    EXPECT_FALSE(cmkf::sized_whiten(e, bad, y)) << n;
  }
  VectorX y(3);
  EXPECT_THROW(cmkf::sized_whiten(VectorX::Zero(3), MatrixX::Identity(2, 2), y), cmkf::Error);
}

}  // namespace
