// Epochs that measure only some components (MeasurementRows; docs/math.md, "Partial
// measurements"): the Kalman update with H's rows and R's block, and the "ml" estimator's term of
// the log-likelihood. Exact checks against direct computations on the same noise.
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <vector>

#include "cmkf/kalman_filter.hpp"
#include "cmkf/ml_estimator.hpp"
#include "cmkf/multirate_filter.hpp"
#include "cmkf/sized_kalman_filter.hpp"
#include "lti_fixtures.hpp"
#include "test_helpers.hpp"

namespace {

using cmkf::MatrixX;
using cmkf::MeasurementRows;
using cmkf::VectorX;
using Ml = cmkf::MlEstimator<cmkf::Dynamic, cmkf::Dynamic, cmkf::Dynamic>;
using Kf = cmkf::KalmanFilter<cmkf::Dynamic, cmkf::Dynamic, cmkf::Dynamic>;

// The pattern of the tests: at k % 3 == 1 only component 0, at k % 7 == 2 only component 1,
// the other epochs complete (two components).
MeasurementRows rows_at(int k) {
  if (k % 3 == 1) return {0};
  if (k % 7 == 2) return {1};
  return {0, 1};
}

TEST(PartialMeasurements, AllRowsAreTheCompleteUpdate) {
  const auto model = cmkf::testing::system_with_index(2);
  const VectorX theta = VectorX::Constant(2, 0.01);
  const auto rec = cmkf::testing::simulate(model, model.Q(theta), 20, 3);
  const MatrixX P0 = MatrixX::Identity(3, 3);
  Kf full(model, VectorX::Zero(3), P0), rows(model, VectorX::Zero(3), P0);
  for (int k = 1; k <= 20; ++k) {
    full.predict(rec.u[static_cast<std::size_t>(k - 1)], model.Q(theta));
    rows.predict(rec.u[static_cast<std::size_t>(k - 1)], model.Q(theta));
    const auto& a = full.update(rec.z[static_cast<std::size_t>(k)]);
    const auto b = rows.update_rows(rec.z[static_cast<std::size_t>(k)], {0, 1});
    EXPECT_MATRIX_NEAR(a.nu, b.nu, 1e-12);
    EXPECT_MATRIX_NEAR(a.S, b.S, 1e-12);
    EXPECT_NEAR(a.nis, b.nis, 1e-10);
  }
  EXPECT_MATRIX_NEAR(full.x(), rows.x(), 1e-12);
  EXPECT_MATRIX_NEAR(full.P(), rows.P(), 1e-12);
}

// One row is the update of the model whose H and R are that row and that entry.
TEST(PartialMeasurements, OneRowIsTheReducedModelsUpdate) {
  const auto model = cmkf::testing::system_with_index(2);
  const VectorX theta = VectorX::Constant(2, 0.01);
  const auto rec = cmkf::testing::simulate(model, model.Q(theta), 30, 4);
  for (int row = 0; row < 2; ++row) {
    const cmkf::DynamicModel reduced(model.F(), model.B(), model.H().row(row), model.Q0(),
                                     model.Phi(), model.R().block(row, row, 1, 1));
    const MatrixX P0 = MatrixX::Identity(3, 3) * 2.0;
    Kf a(reduced, VectorX::Zero(3), P0);
    cmkf::SizedKalmanFilter b(model, VectorX::Zero(3), P0);
    for (int k = 1; k <= 30; ++k) {
      a.predict(rec.u[static_cast<std::size_t>(k - 1)], model.Q(theta));
      b.predict(rec.u[static_cast<std::size_t>(k - 1)], model.Q(theta));
      VectorX z1(1);
      z1(0) = rec.z[static_cast<std::size_t>(k)](row);
      const auto& ia = a.update(z1);
      const auto& ib = b.update_rows(rec.z[static_cast<std::size_t>(k)], {row});
      ASSERT_EQ(ib.nu.size(), 1);
      EXPECT_NEAR(ia.nu(0), ib.nu(0), 1e-12);
      EXPECT_NEAR(ia.nis, ib.nis, 1e-10);
    }
    EXPECT_MATRIX_NEAR(a.x(), b.x(), 1e-12);
    EXPECT_MATRIX_NEAR(a.P(), b.P(), 1e-12);
  }
}

TEST(PartialMeasurements, RowsOutsideTheMeasurementOrUnorderedAreRefused) {
  const auto model = cmkf::testing::system_with_index(2);
  Kf f(model, VectorX::Zero(3), MatrixX::Identity(3, 3));
  const VectorX z = VectorX::Zero(2);
  EXPECT_THROW(f.update_rows(z, {}), cmkf::Error);
  EXPECT_THROW(f.update_rows(z, {2}), cmkf::Error);
  EXPECT_THROW(f.update_rows(z, {1, 0}), cmkf::Error);
  EXPECT_THROW(f.update_rows(z, {0, 0}), cmkf::Error);
}

// "ml" on a partial record: its internal filter is the plain Joseph filter with each epoch's
// rows, its log-likelihood the sum of the partial innovations' terms, and its score the
// central differences of that log-likelihood.
TEST(PartialMeasurements, MlLikelihoodAndScoreAreThoseOfThePartialRecord) {
  const cmkf::testing::FrozenMl setup(78);
  const auto& model = setup.model;
  const VectorX& theta = setup.theta;
  const auto& rec = setup.rec;
  const MatrixX& G = setup.G;
  const MatrixX& P0 = setup.P0;
  const auto frozen = [&](const VectorX& t) { return setup.at(t); };
  const auto run = [&](Ml& e) {
    e.start(rec.z[0]);
    for (int k = 1; k < static_cast<int>(rec.z.size()); ++k) {
      const auto r = rows_at(k);
      VectorX z = rec.z[static_cast<std::size_t>(k)];
      // The absent component is not read: NaN there must not reach the estimate.
      if (r.size() == 1) z(1 - r[0]) = std::nan("");
      if (r.size() == 2) {
        e.update(rec.u[static_cast<std::size_t>(k - 1)], z);
      } else {
        e.update_rows(rec.u[static_cast<std::size_t>(k - 1)], z, r);
      }
    }
  };
  Ml base = frozen(theta);
  run(base);
  EXPECT_EQ(base.estimate().samples, static_cast<std::int64_t>(rec.z.size() - 1));
  Kf plain(model, G * rec.z[0], P0);
  double loglik = 0.0;
  for (int k = 1; k < static_cast<int>(rec.z.size()); ++k) {
    plain.predict(rec.u[static_cast<std::size_t>(k - 1)], model.Q(theta));
    const auto inn = plain.update_rows(rec.z[static_cast<std::size_t>(k)], rows_at(k));
    loglik += -0.5 * (std::log(inn.S.determinant()) + inn.nis);
  }
  EXPECT_MATRIX_NEAR(plain.x(), base.x(), 1e-9);
  EXPECT_MATRIX_NEAR(plain.P(), base.P(), 1e-9);
  EXPECT_NEAR(loglik, base.log_likelihood(), 1e-8 * std::abs(loglik));
  cmkf::testing::expect_score_is_likelihood_gradient(base.score(), theta, frozen, run);
}

// The multi-rate filter: "ml" and "fixed" take partial epochs; the others are refused with a
// message instead of being fed a measurement they would misread.
TEST(PartialMeasurements, MultirateFilterTakesPartialEpochsOnlyWithEstimatorsThatHandleThem) {
  const auto model = cmkf::testing::system_with_index(2);
  const VectorX theta = VectorX::Constant(2, 0.01);
  const MatrixX P0 = MatrixX::Identity(model.states(), model.states());
  const auto rec = cmkf::testing::simulate(model, model.Q(theta), 80, 6);
  const std::set<std::string> handles{"ml", "fixed"};
  for (const auto& name : cmkf::multirate_estimators()) {
    cmkf::MultirateAdaptiveFilter f(model, 2, name, theta, P0);
    cmkf::FilterContext c;
    c.measure_every = 2;
    c.x0 = VectorX::Constant(model.states(), 0.5);
    c.P0 = P0;
    c.theta0 = theta;
    f.start(c);
    EXPECT_THROW(f.update_rows(rec.z[0], {0}), cmkf::Error) << "the first must be complete";
    f.update(rec.z[0]);
    EXPECT_EQ(f.handles_partial_measurements(), handles.count(name) > 0) << name;
    for (int j = 1; j < 40; ++j) {
      f.predict(rec.u[static_cast<std::size_t>(2 * j - 2)]);
      f.predict(rec.u[static_cast<std::size_t>(2 * j - 1)]);
      const auto r = rows_at(j);
      if (r.size() == 2) {
        f.update(rec.z[static_cast<std::size_t>(2 * j)]);
      } else if (!f.handles_partial_measurements()) {
        EXPECT_THROW(f.update_rows(rec.z[static_cast<std::size_t>(2 * j)], r), cmkf::Error) << name;
        break;
      } else {
        f.update_rows(rec.z[static_cast<std::size_t>(2 * j)], r);
        EXPECT_EQ(f.innovation().size(), 1);
      }
      EXPECT_TRUE(f.state().allFinite() && f.parameters().allFinite()) << name;
    }
  }
}

}  // namespace
