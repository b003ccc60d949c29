#pragma once
// Reusable test helpers: matrix comparisons that print expected, actual and difference.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <sstream>
#include <string>

namespace cmkf::testing {

/// Passes when max |expected - actual| <= abs_tol + rel_tol * max|expected|.
template <typename A, typename B>
::testing::AssertionResult MatrixNear(const Eigen::MatrixBase<A>& expected,
                                      const Eigen::MatrixBase<B>& actual, double abs_tol,
                                      double rel_tol = 0.0) {
  if (expected.rows() != actual.rows() || expected.cols() != actual.cols()) {
    return ::testing::AssertionFailure()
           << "shape mismatch: expected " << expected.rows() << "x" << expected.cols()
           << ", actual " << actual.rows() << "x" << actual.cols();
  }
  const Eigen::MatrixXd e = expected.template cast<double>();
  const Eigen::MatrixXd a = actual.template cast<double>();
  const double scale = e.size() ? e.cwiseAbs().maxCoeff() : 0.0;
  const double err = e.size() ? (e - a).cwiseAbs().maxCoeff() : 0.0;
  const double tol = abs_tol + rel_tol * scale;
  if (err <= tol && a.allFinite()) return ::testing::AssertionSuccess();
  std::ostringstream os;
  const Eigen::IOFormat fmt(Eigen::StreamPrecision, 0, ", ", "\n", "  [", "]");
  os << "max |difference| = " << err << " > tolerance " << tol << "\nexpected:\n"
     << e.format(fmt) << "\nactual:\n"
     << a.format(fmt) << "\ndifference:\n"
     << (a - e).format(fmt);
  return ::testing::AssertionFailure() << os.str();
}

}  // namespace cmkf::testing

#define EXPECT_MATRIX_NEAR(expected, actual, abs_tol) \
  EXPECT_TRUE(::cmkf::testing::MatrixNear((expected), (actual), (abs_tol)))
#define EXPECT_MATRIX_REL_NEAR(expected, actual, rel_tol) \
  EXPECT_TRUE(::cmkf::testing::MatrixNear((expected), (actual), 0.0, (rel_tol)))
