#pragma once
// The standard error of an on-line noise-parameter estimate on a recording, from the
// estimator's asymptotic theory evaluated at the estimate itself (no truth is known): covariance
// matching ("seed") G Omega(theta_hat) G^T / k (docs/math.md, "Omega and the predicted spread"),
// maximum likelihood ("ml") the Cramer-Rao bound (K I(theta_hat))^-1, which it attains
// asymptotically ("Whittle Fisher information and the Cramer-Rao bound"); the bound itself for
// every estimator.
#include <optional>
#include <string>
#include <string_view>

#include "cmkf/lti_model.hpp"
#include "cmkf/types.hpp"

namespace cmkf::mc::detail {

struct EstimateUncertainty {
  std::optional<VectorX> sd;      ///< the estimator's asymptotic sd (none without a theory)
  std::optional<VectorX> crb_sd;  ///< the Cramer-Rao bound's sd at this record length
  std::string note;               ///< why one is missing, if one is
};

/// @param samples the covariance-matching samples k (moments used); @param measurements K.
EstimateUncertainty estimate_uncertainty(const DynamicModel& model, std::string_view estimator,
                                         const VectorX& theta, double samples, double measurements);

}  // namespace cmkf::mc::detail
