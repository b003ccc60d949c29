#include "adaptive_null.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "cmkf/error.hpp"
#include "cmkf/lti_model.hpp"
#include "cmkf/verification/mismatch.hpp"

namespace cmkf::verification {

namespace {

// The filter of campaign `c` and its truth, as mismatch.hpp describes them; Q_filter is set per
// theta' (the statistics' steady state uses neither the initial covariances nor the step count).
MismatchedFilter mismatched(const io::CampaignInfo& c, const DynamicModel& truth) {
  MismatchedFilter m;
  m.F = c.filter.F;
  m.H = c.filter.H;
  m.R_filter = c.filter.R;
  m.Q_truth = truth.Q(c.truth.theta);
  m.R_truth = truth.R();
  m.measure_every = c.measure_every;
  m.dt = c.dt;
  return m;
}

}  // namespace

AdaptiveNull adaptive_null(const io::CampaignInfo& c, const Prediction& p) {
  AdaptiveNull null;
  const int np = c.layout.p();
  if (!c.adaptive || np == 0) {
    null.missing = "the filter does not estimate theta";
    return null;
  }
  if (!has_theory(p)) {
    null.missing = fmt::format("no predicted covariance of theta for estimator {}", c.estimator);
    return null;
  }
  if (!p.unit_covariance) {
    null.missing = fmt::format("no predicted covariance of theta ({})", p.missing);
    return null;
  }
  if (!(c.filter.F.rows() == c.truth.F.rows() && c.filter.F == c.truth.F)) {
    null.missing = "the filter's F differs from the truth's";
    return null;
  }
  const VectorX& theta = c.truth.theta;
  VectorX h(np);
  for (int i = 0; i < np; ++i) {
    if (theta(i) == 0.0) {
      null.missing = fmt::format("the true {} is 0 (no relative step for its derivatives)",
                                 c.layout.parameters[static_cast<std::size_t>(i)]);
      return null;
    }
    h(i) = kHessianStep * std::abs(theta(i));
  }
  const auto n = c.truth.F.rows();
  // The models once (their constructors validate the matrices); Q_filter per evaluation, and
  // the statistics as one vector: [nees, components..., nis].
  const DynamicModel filter(c.filter.F, c.filter.B, c.filter.H, c.filter.Q0, c.filter.Phi,
                            c.filter.R);
  const DynamicModel truth(c.truth.F, c.truth.B, c.truth.H, c.truth.Q0, c.truth.Phi, c.truth.R);
  MismatchedFilter m = mismatched(c, truth);
  const auto stats = [&](const VectorX& theta_filter) {
    m.Q_filter = filter.Q(theta_filter);
    const SteadyStateMeans s = steady_state_means(m);
    VectorX v(n + 2);
    v << s.nees, s.components, s.nis;
    return v;
  };
  std::vector<MatrixX> hess(static_cast<std::size_t>(n + 2), MatrixX::Zero(np, np));
  try {
    const VectorX f0 = stats(theta);
    const auto at = [&](int i, double si, int j, double sj) {
      VectorX t = theta;
      t(i) += si * h(i);
      if (j >= 0) t(j) += sj * h(j);
      return stats(t);
    };
    // Central differences: (f(+h) - 2 f + f(-h)) / h^2 and
    // (f(++) - f(+-) - f(-+) + f(--)) / (4 h_i h_j), error O(h^2).
    for (int i = 0; i < np; ++i) {
      const VectorX d = (at(i, 1, -1, 0) - 2.0 * f0 + at(i, -1, -1, 0)) / (h(i) * h(i));
      for (Eigen::Index s = 0; s < n + 2; ++s) hess[static_cast<std::size_t>(s)](i, i) = d(s);
      for (int j = 0; j < i; ++j) {
        const VectorX o = (at(i, 1, j, 1) - at(i, 1, j, -1) - at(i, -1, j, 1) + at(i, -1, j, -1)) /
                          (4.0 * h(i) * h(j));
        for (Eigen::Index s = 0; s < n + 2; ++s) {
          hess[static_cast<std::size_t>(s)](i, j) = o(s);
          hess[static_cast<std::size_t>(s)](j, i) = o(s);
        }
      }
    }
  } catch (const cmkf::Error& e) {
    null.missing = fmt::format("no steady state of the filter near the true theta: {}", e.what());
    return null;
  }
  null.nees = hess.front();
  null.components.assign(hess.begin() + 1, hess.end() - 1);
  null.nis = hess.back();
  return null;
}

std::optional<Inflation> inflation(const AdaptiveNull& null, const Prediction& p, double start,
                                   double end) {
  if (!null.available()) return std::nullopt;
  // Sigma(t) = Sigma_1 / samples(t): its mean over the steps is Sigma_1 times the mean of
  // 1 / samples (over every base step for the NEES, the measured ones for the NIS).
  const double dt = p.dt;
  const auto k1 = static_cast<std::int64_t>(std::floor(start / dt + 0.5));
  const auto k2 = static_cast<std::int64_t>(std::floor(end / dt + 0.5));
  double all = 0.0, measured = 0.0;
  std::int64_t n_all = 0, n_measured = 0;
  for (std::int64_t k = start == end ? k2 : k1 + 1; k <= k2; ++k) {
    const double w = 1.0 / p.samples(p, static_cast<double>(k) * dt);
    all += w;
    ++n_all;
    if (k % p.measure_every == 0) {
      measured += w;
      ++n_measured;
    }
  }
  if (n_all == 0) return std::nullopt;
  const MatrixX sigma_all = *p.unit_covariance * (all / static_cast<double>(n_all));
  const MatrixX sigma_measured =
      n_measured ? MatrixX(*p.unit_covariance * (measured / static_cast<double>(n_measured)))
                 : sigma_all;
  const auto half_trace = [](const MatrixX& hess, const MatrixX& sigma) {
    return 0.5 * (hess * sigma).trace();
  };
  Inflation out;
  out.nees = half_trace(null.nees, sigma_all);
  out.components.resize(static_cast<Eigen::Index>(null.components.size()));
  for (std::size_t s = 0; s < null.components.size(); ++s)
    out.components(static_cast<Eigen::Index>(s)) = half_trace(null.components[s], sigma_all);
  out.nis = half_trace(null.nis, sigma_measured);
  return out;
}

}  // namespace cmkf::verification
