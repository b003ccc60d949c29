#include "estimate_uncertainty.hpp"

#include <fmt/format.h>

#include "cmkf/covariance_matching.hpp"
#include "cmkf/error.hpp"
#include "cmkf/fisher.hpp"
#include "cmkf/moving_average.hpp"

namespace cmkf::mc::detail {

EstimateUncertainty estimate_uncertainty(const DynamicModel& model, std::string_view estimator,
                                         const VectorX& theta, double samples,
                                         double measurements) {
  EstimateUncertainty u;
  if (!(theta.allFinite() && (theta.array() > 0.0).all())) {
    u.note = "the estimate is not admissible (a parameter <= 0): no asymptotic theory applies";
    return u;
  }
  try {
    const FisherInformation fisher = whittle_fisher_information(model, theta);
    if (fisher.identifiable && measurements > 0.0)
      u.crb_sd = cramer_rao_bound(fisher, measurements).std_dev;
    else
      u.note = fmt::format("no Cramer-Rao bound: {}", fisher.message);
  } catch (const cmkf::Error& e) {
    u.note = fmt::format("no Cramer-Rao bound: {}", e.what());
  }
  if (estimator == "ml") {
    u.sd = u.crb_sd;
  } else if (estimator == "seed") {
    try {
      const CovarianceMatchingEstimator<Dynamic, Dynamic, Dynamic> est(
          model, VectorX::Constant(model.parameters(), 1.0));
      const MatrixX omega = moment_covariance(est.moving_average(), model.Q(theta), model.R());
      const MatrixX cov =
          asymptotic_theta_covariance(est.design_pseudo_inverse(), omega, std::max(1.0, samples));
      u.sd = cov.diagonal().cwiseMax(0.0).cwiseSqrt();
    } catch (const cmkf::Error& e) {
      u.note = fmt::format("no covariance-matching spread: {}", e.what());
    }
  } else if (u.note.empty()) {
    u.note = fmt::format("the estimator \"{}\" has no asymptotic theory here", estimator);
  }
  return u;
}

}  // namespace cmkf::mc::detail
