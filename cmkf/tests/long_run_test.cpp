// Long runs (nightly profile, ctest label `long`): the seed filter with each of its estimators
// over 1e7 steps (11.6 days at 10 Hz) keeps the covariance symmetric positive definite and
// every estimate finite. The measured worst relative asymmetry, the smallest eigenvalue of P
// (relative to its largest) and the run's mean NEES are printed for the nightly log.
// CMKF_LONG_STEPS overrides the step count (e.g. for a quick local check).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <string>

#include "cmkf/adaptive_filter.hpp"
#include "cmkf/covariance_matching.hpp"
#include "cmkf/ml_estimator.hpp"
#include "cmkf/seed_ml_estimator.hpp"
#include "cmkf/seed_model.hpp"
#include "cmkf/simulator.hpp"

namespace {

using cmkf::VectorX;

std::int64_t long_steps() {
  if (const char* s = std::getenv("CMKF_LONG_STEPS"))
    return std::max<std::int64_t>(1000, std::atoll(s));
  return 10'000'000;
}

std::unique_ptr<cmkf::NoiseEstimator<6, 4, 2>> make(const std::string& name,
                                                    const cmkf::seed::FilterParameters& fp,
                                                    const cmkf::seed::Model& model) {
  const VectorX theta0 = VectorX::Constant(2, 2e-6);
  if (name == "ml") return std::make_unique<cmkf::seed::SeedMlEstimator>(fp, theta0);
  if (name == "fixed")
    return std::make_unique<cmkf::FixedEstimator<6, 4, 2>>(VectorX::Constant(2, 1e-6));
  return std::make_unique<cmkf::CovarianceMatchingEstimator<6, 4, 2>>(model, theta0);
}

class LongRun : public ::testing::TestWithParam<std::string> {};

TEST_P(LongRun, CovarianceStaysSymmetricPositiveDefiniteAndEstimatesFinite) {
  const std::int64_t K = long_steps();
  const cmkf::seed::FilterParameters fp;
  const cmkf::seed::Model model = cmkf::seed::make_model(fp);
  cmkf::seed::TruthSimulator sim({}, 20261217, 0);
  const auto init = cmkf::seed::initial_state_from_fix(fp, sim.fix());
  cmkf::AdaptiveKalmanFilter<6, 4, 2> akf(model, make(GetParam(), fp, model), init.x, init.P,
                                          sim.fix());
  double worst_asymmetry = 0.0, smallest_ratio = 1.0, nees_sum = 0.0;
  std::int64_t nonfinite = 0;
  for (std::int64_t k = 1; k <= K; ++k) {
    const auto u = sim.advance();
    akf.step(u, sim.fix());
    const auto& f = akf.filter();
    const auto& e = akf.estimator().estimate();
    if (!f.x().allFinite() || !e.theta.allFinite()) ++nonfinite;
    const cmkf::Vector<6> err = f.x() - sim.state();
    nees_sum += cmkf::normalized_error_squared<6>(err, f.P());
    // The spectrum every 1000 steps (a 6x6 eigen-decomposition costs more than a step).
    if (k % 1000 == 0 || k == K) {
      const auto& P = f.P();
      const double scale = P.cwiseAbs().maxCoeff();
      worst_asymmetry =
          std::max(worst_asymmetry, (P - P.transpose()).cwiseAbs().maxCoeff() / scale);
      const Eigen::SelfAdjointEigenSolver<cmkf::Covariance<6>> eig(P, Eigen::EigenvaluesOnly);
      smallest_ratio =
          std::min(smallest_ratio, eig.eigenvalues().minCoeff() / eig.eigenvalues().maxCoeff());
    }
  }
  const double mean_nees = nees_sum / static_cast<double>(K);
  std::cout << "  " << GetParam() << ": " << K
            << " steps, worst |P - P^T| / max|P| = " << worst_asymmetry
            << ", smallest lambda_min(P) / lambda_max(P) = " << smallest_ratio
            << ", mean NEES = " << mean_nees << " (6 expected), theta = ["
            << akf.estimator().estimate().theta.transpose() << "]\n";
  EXPECT_EQ(nonfinite, 0);
  EXPECT_EQ(worst_asymmetry, 0.0);  // symmetrised exactly after every predict and update
  EXPECT_GT(smallest_ratio, 0.0);
  // A consistent filter: the run's mean NEES is near 6 (1e7 correlated steps: a wide band
  // that still catches a diverged or overconfident covariance by orders of magnitude).
  EXPECT_GT(mean_nees, 3.0);
  EXPECT_LT(mean_nees, 12.0);
}

INSTANTIATE_TEST_SUITE_P(Estimators, LongRun, ::testing::Values("cm", "ml", "fixed"),
                         [](const ::testing::TestParamInfo<std::string>& p) { return p.param; });

}  // namespace
