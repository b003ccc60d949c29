// The standard error `cmkf estimate` reports along a record (estimate_uncertainty.hpp): the
// track's "cm" spread, from Omega(theta) as a quadratic fitted once, equals the direct
// evaluation far from the fit points, on the seed model and on its lifted multi-rate form; "ml"
// scales its own sd of log theta; an inadmissible estimate has none.
#include <gtest/gtest.h>

#include "cmkf/multirate_filter.hpp"
#include "cmkf/seed_model.hpp"
#include "estimate_uncertainty.hpp"

namespace {

using cmkf::DynamicModel;
using cmkf::NoiseEstimate;
using cmkf::VectorX;
using cmkf::mc::detail::estimate_uncertainty;
using cmkf::mc::detail::UncertaintyTrack;

DynamicModel seed_model(double dt) {
  cmkf::seed::FilterParameters p;
  p.dt = dt;
  return cmkf::to_dynamic(cmkf::seed::make_model(p));
}

void expect_track_is_exact(const DynamicModel& model) {
  const VectorX theta0 = Eigen::Vector2d(2e-6, 2e-6);
  const UncertaintyTrack track(model, "cm", theta0);
  for (const Eigen::Vector2d& theta :
       {Eigen::Vector2d(0.4e-6, 1.1e-6), Eigen::Vector2d(7e-6, 0.9e-6),
        Eigen::Vector2d(2e-6, 2e-6)}) {
    NoiseEstimate e;
    e.theta = theta;
    e.samples = 12345;
    const auto sd = track.sd(e);
    const auto direct = estimate_uncertainty(model, "cm", theta, 12345.0, 12345.0).sd;
    ASSERT_TRUE(sd.has_value());
    ASSERT_TRUE(direct.has_value());
    for (int i = 0; i < 2; ++i)
      EXPECT_NEAR((*sd)(i), (*direct)(i), 1e-9 * (*direct)(i)) << theta.transpose();
  }
}

TEST(UncertaintyTrack, SeedSpreadIsTheDirectOneAwayFromTheFitPoints) {
  expect_track_is_exact(seed_model(0.1));
}

TEST(UncertaintyTrack, SeedSpreadIsExactOnTheLiftedMultiRateModel) {
  const DynamicModel base = seed_model(0.01);
  const cmkf::MultirateAdaptiveFilter f(base, 10, "fixed", Eigen::Vector2d(1e-6, 1e-6),
                                        cmkf::MatrixX::Identity(6, 6));
  expect_track_is_exact(f.lifted_model());
}

TEST(UncertaintyTrack, MlScalesItsOwnSdOfLogTheta) {
  const UncertaintyTrack track(seed_model(0.1), "ml", Eigen::Vector2d(2e-6, 2e-6));
  NoiseEstimate e;
  e.theta = Eigen::Vector2d(1e-6, 3e-6);
  e.theta_sd = Eigen::Vector2d(0.02, 0.05);
  const auto sd = track.sd(e);
  ASSERT_TRUE(sd.has_value());
  EXPECT_DOUBLE_EQ((*sd)(0), 2e-8);
  EXPECT_DOUBLE_EQ((*sd)(1), 1.5e-7);
  e.theta(1) = -1e-7;  // inadmissible: no theory
  EXPECT_FALSE(track.sd(e).has_value());
  e.theta(1) = 3e-6;
  e.theta_sd.resize(0);  // before the estimator's first sample
  EXPECT_FALSE(track.sd(e).has_value());
  const UncertaintyTrack none(seed_model(0.1), "fixed", Eigen::Vector2d(2e-6, 2e-6));
  EXPECT_FALSE(none.sd(e).has_value());
}

}  // namespace
