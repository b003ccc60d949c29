#pragma once
// The standard error of an on-line noise-parameter estimate on a recording, from the
// estimator's asymptotic theory evaluated at the estimate itself (no truth is known): covariance
// matching ("cm") G Omega(theta_hat) G^T / k (docs/math.md, "Omega and the predicted spread"),
// maximum likelihood ("ml") the Cramer-Rao bound (K I(theta_hat))^-1, which it attains
// asymptotically ("Whittle Fisher information and the Cramer-Rao bound"); the bound itself for
// every estimator.
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "cmkf/lti_model.hpp"
#include "cmkf/noise_estimator.hpp"
#include "cmkf/types.hpp"

namespace cmkf::mc::detail {

struct EstimateUncertainty {
  std::optional<VectorX> sd;      ///< the estimator's asymptotic sd (none without a theory)
  std::optional<VectorX> crb_sd;  ///< the Cramer-Rao bound's sd at this record length
  std::string note;               ///< why one is missing, if one is
};

/// The same theory per unit of data at theta: the variances after one covariance-matching
/// sample ("cm": diag G Omega G^T) or one measurement ("ml": the Cramer-Rao bound's
/// diag I^-1), and the bound's per measurement; the uncertainty after k samples and K
/// measurements divides them by k and K.
struct UnitUncertainty {
  std::optional<VectorX> estimator_variance;
  bool per_measurement = false;         ///< estimator_variance per measurement (else per sample)
  std::optional<VectorX> crb_variance;  ///< per measurement
  std::string note;                     ///< why one is missing, if one is
};
UnitUncertainty unit_uncertainty(const DynamicModel& model, std::string_view estimator,
                                 const VectorX& theta);
/// @param samples the covariance-matching samples k (moments used); @param measurements K.
EstimateUncertainty scaled_uncertainty(const UnitUncertainty& unit, double samples,
                                       double measurements);
/// scaled_uncertainty(unit_uncertainty(model, estimator, theta), samples, measurements).
EstimateUncertainty estimate_uncertainty(const DynamicModel& model, std::string_view estimator,
                                         const VectorX& theta, double samples, double measurements);

/// The estimator's sd along a record (history.csv), cheap enough for every fix: "ml" from its
/// own accumulated information (NoiseEstimate::theta_sd, the sd of log theta), "cm" from
/// G Omega(theta) G^T / k with Omega(theta) exact from a quadratic in theta (the moments' lagged
/// covariances are linear in Q(theta) = Q0 + sum theta_i Phi_i, and Omega is quadratic in them),
/// fitted once through Omega at 1 + p + p(p+1)/2 points around theta0. None for the others.
class UncertaintyTrack {
 public:
  /// @param theta0 the initial estimate (positive): the centre and scale of the fit points.
  UncertaintyTrack(const DynamicModel& model, std::string_view estimator, const VectorX& theta0);
  /// The sd after `samples`; none without a theory or at an inadmissible estimate.
  std::optional<VectorX> sd(const NoiseEstimate& estimate) const;

 private:
  bool cramer_rao_ = false;  // the efficient estimator: its own theta_sd (estimator_registry.hpp)
  VectorX centre_, scale_;
  MatrixX G_;                   // the covariance-matching design's pseudo-inverse
  std::vector<MatrixX> omega_;  // Omega = sum_c omega_c m_c(t), t = (theta - centre) / scale
};

}  // namespace cmkf::mc::detail
