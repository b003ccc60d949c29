// Epochs without a measurement (NoiseEstimator::skip, MultirateAdaptiveFilter::skip): what each
// estimator does with a missing or edited fix (docs/math.md, "Missing and edited measurements").
// Exact checks against direct computations on the same noise; no statistical bound.
#include <gtest/gtest.h>

#include <set>
#include <vector>

#include "cmkf/covariance_matching.hpp"
#include "cmkf/ml_estimator.hpp"
#include "cmkf/multirate_filter.hpp"
#include "lti_fixtures.hpp"
#include "test_helpers.hpp"

namespace {

using cmkf::MatrixX;
using cmkf::VectorX;
using Cm = cmkf::CovarianceMatchingEstimator<cmkf::Dynamic, cmkf::Dynamic, cmkf::Dynamic>;
using Ml = cmkf::MlEstimator<cmkf::Dynamic, cmkf::Dynamic, cmkf::Dynamic>;

// Epochs without a fix: isolated ones, a run of three, and two adjacent ones.
const std::set<int> kMissing{5, 17, 18, 19, 40, 77, 78, 150, 151, 152, 153, 240};

bool missing(int k) { return kMissing.count(k) > 0; }

// Covariance matching: a gap drops exactly the residuals Z_k whose window (fixes k-l .. k)
// touches it, and keeps every other one as it is without the gap: the gapped run's second
// moment is the mean of the kept Z Z^T of the complete run, and its sample count their number.
TEST(MissingMeasurements, CovarianceMatchingDropsOnlyTheResidualsAGapTouches) {
  for (int l = 1; l <= 3; ++l) {
    const auto model = cmkf::testing::system_with_index(l);
    const VectorX theta = VectorX::Constant(2, 0.01);
    const auto rec = cmkf::testing::simulate(model, model.Q(theta), 300, 31 + l);
    Cm full(model, theta), gapped(model, theta);
    ASSERT_EQ(full.moving_average().window, l);
    full.start(rec.z[0]);
    gapped.start(rec.z[0]);
    MatrixX sum = MatrixX::Zero(model.states(), model.states());
    std::int64_t kept = 0;
    for (int k = 1; k < static_cast<int>(rec.z.size()); ++k) {
      const auto before = full.estimate().samples;
      full.update(rec.u[k - 1], rec.z[k]);
      if (missing(k)) {
        gapped.skip(rec.u[k - 1]);
      } else {
        gapped.update(rec.u[k - 1], rec.z[k]);
      }
      if (full.estimate().samples == before) continue;
      bool touched = false;
      for (int j = k - l; j <= k; ++j) touched = touched || missing(j);
      if (touched) continue;
      const VectorX& Z = full.last_residual();
      sum += Z * Z.transpose();
      ++kept;
      EXPECT_MATRIX_NEAR(Z, gapped.last_residual(), 1e-12);
    }
    ASSERT_GT(kept, 200);
    EXPECT_EQ(gapped.estimate().samples, kept) << "l = " << l;
    EXPECT_LT(kept, full.estimate().samples);
    EXPECT_MATRIX_NEAR(MatrixX(sum / static_cast<double>(kept)), MatrixX(gapped.second_moment()),
                       1e-12);
  }
}

// "ml": a missing epoch adds nothing to the log-likelihood and the internal filter only
// predicts. Its state equals a plain Kalman filter's that skips the same updates, and the score
// still equals central differences of the log-likelihood of the gapped record.
TEST(MissingMeasurements, MlPredictsThroughAGapAndItsScoreIsTheGappedLikelihoodsGradient) {
  const cmkf::testing::FrozenMl setup(77);
  const auto& model = setup.model;
  const VectorX& theta = setup.theta;
  const auto& rec = setup.rec;
  const MatrixX& G = setup.G;
  const MatrixX& P0 = setup.P0;
  const auto frozen = [&](const VectorX& t) { return setup.at(t); };
  const auto run = [&](Ml& e) {
    e.start(rec.z[0]);
    for (int k = 1; k < static_cast<int>(rec.z.size()); ++k) {
      if (missing(k)) {
        e.skip(rec.u[k - 1]);
      } else {
        e.update(rec.u[k - 1], rec.z[k]);
      }
    }
  };
  Ml base = frozen(theta);
  run(base);
  EXPECT_EQ(base.estimate().samples, static_cast<std::int64_t>(rec.z.size() - 1 - kMissing.size()));
  // The plain filter, Joseph form, updates only where a fix is present.
  VectorX x = G * rec.z[0];
  MatrixX P = P0;
  const MatrixX Q = model.Q(theta);
  const auto& F = model.F();
  const auto& H = model.H();
  double loglik = 0.0;
  for (int k = 1; k < static_cast<int>(rec.z.size()); ++k) {
    x = F * x + model.B() * rec.u[k - 1];
    P = F * P * F.transpose() + Q;
    if (missing(k)) continue;
    const MatrixX S = H * P * H.transpose() + model.R();
    const Eigen::LLT<MatrixX> llt(S);
    const VectorX nu = rec.z[k] - H * x;
    loglik += -0.5 * (std::log(S.determinant()) + nu.dot(llt.solve(nu)));
    const MatrixX K = llt.solve(H * P).transpose();
    const MatrixX IKH = MatrixX::Identity(model.states(), model.states()) - K * H;
    x += K * nu;
    P = IKH * P * IKH.transpose() + K * model.R() * K.transpose();
  }
  EXPECT_MATRIX_NEAR(x, base.x(), 1e-9);
  EXPECT_MATRIX_NEAR(P, base.P(), 1e-9);
  EXPECT_NEAR(loglik, base.log_likelihood(), 1e-8 * std::abs(loglik));
  cmkf::testing::expect_score_is_likelihood_gradient(base.score(), theta, frozen, run);
}

// The multi-rate filter: which estimators can skip an epoch, and that the others are refused
// with a message instead of being fed a broken window.
TEST(MissingMeasurements, MultirateFilterSkipsOnlyWithEstimatorsThatHandleIt) {
  const auto model = cmkf::testing::system_with_index(2);
  const VectorX theta = VectorX::Constant(2, 0.01);
  const MatrixX P0 = MatrixX::Identity(model.states(), model.states());
  const auto rec = cmkf::testing::simulate(model, model.Q(theta), 60, 5);
  const std::set<std::string> handles{"cm", "ml", "fixed", "sage_husa", "vb"};
  for (const auto& name : cmkf::multirate_estimators()) {
    cmkf::MultirateAdaptiveFilter f(model, 2, name, theta, P0);
    cmkf::FilterContext c;
    c.measure_every = 2;
    c.x0 = VectorX::Zero(model.states());
    c.P0 = P0;
    c.theta0 = theta;
    f.start(c);
    f.update(rec.z[0]);
    EXPECT_EQ(f.handles_missing_measurements(), handles.count(name) > 0) << name;
    for (int j = 1; j < 30; ++j) {
      f.predict(rec.u[static_cast<std::size_t>(2 * j - 2)]);
      f.predict(rec.u[static_cast<std::size_t>(2 * j - 1)]);
      if (j % 5 == 0) {
        if (!f.handles_missing_measurements()) {
          EXPECT_THROW(f.skip(), cmkf::Error) << name;
          break;
        }
        const VectorX x = f.state();
        f.skip();
        EXPECT_MATRIX_NEAR(x, f.state(), 0.0);  // the filter keeps its prediction
      } else {
        f.update(rec.z[static_cast<std::size_t>(2 * j)]);
      }
      EXPECT_TRUE(f.state().allFinite() && f.parameters().allFinite()) << name;
    }
  }
}

}  // namespace
