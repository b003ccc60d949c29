#include "predictions.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <nlohmann/json.hpp>
#include <string_view>

#include "campaign_data.hpp"
#include "cmkf/covariance_matching.hpp"
#include "cmkf/error.hpp"
#include "cmkf/estimator_registry.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/gls_estimator.hpp"
#include "cmkf/lifting.hpp"
#include "cmkf/lti_model.hpp"
#include "cmkf/moving_average.hpp"

namespace cmkf::verification {

namespace {

DynamicModel model_of(const io::ModelMatrices& m, const std::string& side,
                      const std::string& file) {
  try {
    return DynamicModel(m.F, m.B, m.H, m.Q0, m.Phi, m.R);
  } catch (const cmkf::Error& e) {
    throw io::InputError(file, 0,
                         fmt::format("'model.{}' is not a valid model: {}", side, e.what()));
  }
}

// Covariance matching on the filter's lifted model; the truth's lifted noise gives Omega
// (docs/math.md, "Omega and the predicted spread"). theta0 only has to be admissible: G and
// Omega do not depend on it. Per sample, Cov theta = G Omega G^T.
void predict_covariance_matching(Prediction& p, const DynamicModel& filter,
                                 const DynamicModel& truth, const Eigen::VectorXd& theta_true) {
  try {
    const CovarianceMatchingEstimator<Dynamic, Dynamic, Dynamic> est(
        filter, VectorX::Constant(filter.parameters(), 1.0));
    p.unit_covariance = asymptotic_theta_covariance(
        est.design_pseudo_inverse(),
        moment_covariance(est.moving_average(), truth.Q(theta_true), truth.R()), 1.0);
    p.window = est.moving_average().window;
    p.exact = true;
  } catch (const cmkf::Error& e) {
    p.missing = fmt::format("covariance matching: {}", e.what());
  }
}

// The first Z needs the fixes z_0 .. z_l: after K measurements there are K - l + 1 samples.
double covariance_matching_samples(const Prediction& p, double t) {
  return std::max(1.0, measurements_until(t, p.dt, p.measure_every) - p.window + 1.0);
}

// Multi-lag GLS on the filter's lifted model (docs/baselines.md, "gls: its predicted spread"):
// the sandwich gain Omega_full gain^T / samples, the gain (M3) with the weights at the true
// theta (where they settle when the filter's model is right), Omega_full the covariance of
// every stacked moment under the truth's lifted noise. Same sample count as "cm".
void predict_gls(Prediction& p, const DynamicModel& filter, const DynamicModel& truth,
                 const Eigen::VectorXd& theta_true) {
  try {
    GlsOptions options;
    options.lags = p.gls_lags;
    const MovingAverageForm ma = moving_average_form(filter, options.observability);
    const LagMomentModel mm = lag_moment_model(ma, filter, options.lags);
    const GlsWeights w = gls_weights(ma, mm, filter.Q(theta_true), filter.R(), options);
    std::vector<MatrixX> gamma;
    for (int h = 0; h <= ma.order(); ++h)
      gamma.push_back(autocovariance(ma, truth.Q(theta_true), truth.R(), h));
    p.unit_covariance = asymptotic_theta_covariance(
        w.gain, lag_moment_covariance(gamma, lag_moment_list(ma.states, options.lags, false)), 1.0);
    p.window = ma.window;
  } catch (const cmkf::Error& e) {
    p.missing = fmt::format("multi-lag covariance matching: {}", e.what());
  }
}

// An efficient estimator: its spread is the Cramer-Rao bound (K I)^-1 (predict() sets the unit
// covariance I^-1 once the Whittle information is known).
void no_preparation(Prediction&, const DynamicModel&, const DynamicModel&, const Eigen::VectorXd&) {
}
double measurements_received(const Prediction& p, double t) {
  return std::max(1.0, measurements_until(t, p.dt, p.measure_every));  // z_1 .. z_K
}

// The asymptotic theories (the registry's kinds, cmkf/estimator_registry.hpp): what they need
// from the models, and their sample count.
struct EstimatorTheory {
  AsymptoticTheory theory;
  void (*prepare)(Prediction&, const DynamicModel& filter, const DynamicModel& truth,
                  const Eigen::VectorXd& theta_true);
  Prediction::SamplesFunction samples;
};
constexpr std::array<EstimatorTheory, 3> kTheories{{
    {AsymptoticTheory::covariance_matching, &predict_covariance_matching,
     &covariance_matching_samples},
    // the same sandwich, other gain and moments
    {AsymptoticTheory::gls_sandwich, &predict_gls, &covariance_matching_samples},
    {AsymptoticTheory::cramer_rao, &no_preparation, &measurements_received},
}};

}  // namespace

// filter.gls.lags as the configuration records it (the library's default where it does not).
int recorded_gls_lags(const io::CampaignInfo& c) {
  int lags = GlsOptions{}.lags;
  const nlohmann::json* f = c.config && c.config->is_object() && c.config->contains("filter")
                                ? &c.config->at("filter")
                                : nullptr;
  if (!f || !f->is_object() || !f->contains("gls")) return lags;
  const nlohmann::json& g = f->at("gls");
  if (!g.is_object() || !g.contains("lags") || !g.at("lags").is_number_integer() ||
      g.at("lags").get<std::int64_t>() < 0 || g.at("lags").get<std::int64_t>() > kMaxGlsLags)
    throw io::InputError(
        c.file, 0,
        fmt::format("'config.filter.gls.lags' must be an integer in [0, {}]", kMaxGlsLags));
  lags = g.at("lags").get<int>();
  return lags;
}

Prediction predict(const io::CampaignInfo& c) {
  Prediction p;
  p.estimator = c.estimator;
  const AsymptoticTheory kind = theory_of(c.estimator);
  if (kind == AsymptoticTheory::gls_sandwich) p.gls_lags = recorded_gls_lags(c);
  p.parameters = c.layout.p();
  p.dt = c.dt;
  p.measure_every = c.measure_every;
  if (p.parameters == 0) {
    p.missing = p.crb_missing = "the model has no noise parameters";
    return p;
  }
  const DynamicModel truth = lift_model(model_of(c.truth, "truth", c.file), c.measure_every);
  const DynamicModel filter = lift_model(model_of(c.filter, "filter", c.file), c.measure_every);
  const auto* theory = std::find_if(kTheories.begin(), kTheories.end(),
                                    [&](const EstimatorTheory& t) { return t.theory == kind; });
  if (theory != kTheories.end()) {
    p.samples = theory->samples;
    theory->prepare(p, filter, truth, c.truth.theta);
  } else {
    p.missing = fmt::format("no asymptotic prediction for estimator {}", c.estimator);
  }
  try {
    p.fisher = whittle_fisher_information(truth, c.truth.theta);
    if (!p.fisher->identifiable) {
      p.crb_missing = fmt::format("theta is unidentifiable in the truth ({})", p.fisher->message);
      p.fisher.reset();
    }
  } catch (const cmkf::Error& e) {
    p.crb_missing = fmt::format("no Cramer-Rao bound: {}", e.what());
    p.fisher.reset();  // reported as null: no bound where the information is singular
  }
  if (kind == AsymptoticTheory::cramer_rao) {
    if (p.fisher)
      p.unit_covariance = cramer_rao_bound(*p.fisher, 1.0).covariance;
    else
      p.missing = p.crb_missing;
  }
  return p;
}

std::optional<double> crb_sd(const Prediction& p, double t, int i) {
  if (!p.fisher) return std::nullopt;
  const double samples = std::max(1.0, measurements_until(t, p.dt, p.measure_every));  // z_1 .. z_K
  return cramer_rao_bound(*p.fisher, samples).std_dev(i);
}

std::optional<MatrixX> predicted_covariance(const Prediction& p, double t) {
  if (!p.samples || !p.unit_covariance) return std::nullopt;
  return MatrixX(*p.unit_covariance / p.samples(p, t));
}

std::optional<double> predicted_sd(const Prediction& p, double t, int i) {
  if (!p.samples || !p.unit_covariance) return std::nullopt;
  return std::sqrt(std::max(0.0, (*p.unit_covariance)(i, i)) / p.samples(p, t));
}

}  // namespace cmkf::verification
