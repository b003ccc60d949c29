#pragma once
// What a correct adaptive filter's NEES, per-state normalised squared errors and NIS are
// expected to be: it runs on its own estimate theta_hat(t), not on the truth, and its reported
// covariance does not contain the error of that estimate (docs/math.md, "The adaptive filter's
// null"). To second order in theta_hat - theta, with E theta_hat = theta and
// Cov theta_hat(t) = Sigma(t) the estimator's predicted covariance,
//
//     E q(theta_hat) = q(theta) + 1/2 tr(d2 q / d theta2  Sigma(t)),
//
// q the filter's steady-state mean of the statistic when it runs with theta' on the truth
// (steady_state_means, mismatch.hpp). The Hessians are central differences of q.
#include <optional>
#include <string>
#include <vector>

#include "cmkf/format/campaign_format.hpp"
#include "cmkf/types.hpp"
#include "predictions.hpp"

namespace cmkf::verification {

/// The second derivatives in theta of the steady means at the truth, for an estimator with a
/// theory of its spread; `missing` says why there are none (then the null is the dof's).
struct AdaptiveNull {
  std::string missing;
  MatrixX nees;                     ///< p x p
  std::vector<MatrixX> components;  ///< n of p x p
  MatrixX nis;                      ///< p x p
  bool available() const { return missing.empty(); }
};

/// Relative step of the central differences: h_i = kHessianStep |theta_i|.
inline constexpr double kHessianStep = 0.05;

/// The null of campaign `c`'s filter. Not available for a filter that does not adapt, an
/// estimator without a predicted covariance, a true parameter of 0 (no relative step), a
/// filter whose F differs from the truth's, or a model without a steady state.
AdaptiveNull adaptive_null(const io::CampaignInfo& c, const Prediction& p);

/// The predicted inflation 1/2 tr(H Sigma_bar) of the NEES, of each component and of the NIS
/// over the base steps t_k in (start, end] (the NIS: the measured ones), Sigma_bar the mean of
/// Sigma(t_k) over them; for start == end the one step at t = end.
struct Inflation {
  double nees = 0.0;
  VectorX components;
  double nis = 0.0;
};
/// Empty where the null is not available.
std::optional<Inflation> inflation(const AdaptiveNull& null, const Prediction& p, double start,
                                   double end);

}  // namespace cmkf::verification
