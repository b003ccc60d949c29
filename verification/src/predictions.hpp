#pragma once
// What the theory predicts for the spread of the noise-parameter estimates, from the matrices
// of campaign.json (docs/math.md, "Omega and the predicted spread", "Whittle Fisher information
// and the Cramer-Rao bound", "Multi-rate: the lifted system"):
// - "cm" (covariance matching): Cov(theta_k) ~ G Omega G^T / k, G the design pseudo-inverse of
//   the filter's lifted model, Omega the moment covariance under the truth's lifted noise;
// - "gls" (multi-lag covariance matching): the same sandwich with the GLS gain and the
//   covariance of all stacked lag moments (docs/baselines.md);
// - "ml" (asymptotically efficient): the Cramer-Rao bound (K I)^-1, I the Whittle information of
//   the truth's lifted model per measurement, K the measurements received;
// - any other estimator ("als", "sage_husa", a user's filter): no asymptotic prediction; the CRB
//   is still reported.
#include <optional>
#include <string>

#include "cmkf/fisher.hpp"
#include "cmkf/format/campaign_format.hpp"
#include "cmkf/types.hpp"

namespace cmkf::verification {

struct Prediction {
  std::string estimator;
  int parameters = 0;
  /// The estimator's theory: Cov theta_hat(t) = unit_covariance / samples(t) (null, empty:
  /// no asymptotic prediction, or one the truth makes undefined).
  using SamplesFunction = double (*)(const Prediction&, double t);
  SamplesFunction samples = nullptr;
  std::optional<MatrixX> unit_covariance;
  /// Whether the theory holds at every sample count, not only asymptotically: covariance
  /// matching's raw estimate is linear in the sample moments (unbiased at every step, its
  /// covariance the sandwich), so its checks need no asymptotic regime.
  bool exact = false;
  // Covariance matching ("cm", "gls"): the MA window l (first Z after l+1 fixes).
  int window = 0;
  int gls_lags = 0;  ///< "gls": the lags L of its moments (config.filter.gls.lags)
  // The Whittle information of the truth (empty where theta is unidentifiable in the truth).
  std::optional<FisherInformation> fisher;
  std::string missing;      ///< why the estimator's prediction is absent (when it is)
  std::string crb_missing;  ///< why the CRB is absent (when it is)
  double dt = 0.0;          ///< base step, s (sample counts)
  int measure_every = 1;    ///< a measurement every k-th base step
};

/// @throws io::InputError if campaign.json's matrices do not form a valid model.
Prediction predict(const io::CampaignInfo& c);

/// Cramer-Rao bound sd of parameter i after the measurements up to t; empty if unidentifiable.
std::optional<double> crb_sd(const Prediction& p, double t, int i);

/// The estimator's own asymptotic sd of parameter i at t ("cm": Omega; "ml": the CRB);
/// empty for an estimator without a prediction or where the truth makes it undefined.
std::optional<double> predicted_sd(const Prediction& p, double t, int i);

/// Whether the estimator has a theory of its spread (p.samples set), defined or not.
inline bool has_theory(const Prediction& p) { return p.samples != nullptr; }

/// The predicted covariance Sigma(t) of theta_hat; empty where predicted_sd is.
std::optional<MatrixX> predicted_covariance(const Prediction& p, double t);

}  // namespace cmkf::verification
