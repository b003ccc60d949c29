#include "estimate_uncertainty.hpp"

#include <fmt/format.h>

#include <Eigen/LU>

#include "cmkf/covariance_matching.hpp"
#include "cmkf/error.hpp"
#include "cmkf/estimator_registry.hpp"
#include "cmkf/fisher.hpp"
#include "cmkf/moving_average.hpp"

namespace cmkf::mc::detail {

UnitUncertainty unit_uncertainty(const DynamicModel& model, std::string_view estimator,
                                 const VectorX& theta) {
  UnitUncertainty u;
  if (!(theta.allFinite() && (theta.array() > 0.0).all())) {
    u.note = "the estimate is not admissible (a parameter <= 0): no asymptotic theory applies";
    return u;
  }
  try {
    const FisherInformation fisher = whittle_fisher_information(model, theta);
    if (fisher.identifiable)
      u.crb_variance = cramer_rao_bound(fisher, 1.0).covariance.diagonal();
    else
      u.note = fmt::format("no Cramer-Rao bound: {}", fisher.message);
  } catch (const cmkf::Error& e) {
    u.note = fmt::format("no Cramer-Rao bound: {}", e.what());
  }
  const AsymptoticTheory theory = theory_of(estimator);
  if (theory == AsymptoticTheory::cramer_rao) {
    u.estimator_variance = u.crb_variance;
    u.per_measurement = true;
  } else if (theory == AsymptoticTheory::covariance_matching) {
    try {
      const CovarianceMatchingEstimator<Dynamic, Dynamic, Dynamic> est(
          model, VectorX::Constant(model.parameters(), 1.0));
      const MatrixX omega = moment_covariance(est.moving_average(), model.Q(theta), model.R());
      u.estimator_variance =
          asymptotic_theta_covariance(est.design_pseudo_inverse(), omega, 1.0).diagonal();
    } catch (const cmkf::Error& e) {
      u.note = fmt::format("no covariance-matching spread: {}", e.what());
    }
  } else if (u.note.empty()) {
    u.note = fmt::format("the estimator \"{}\" has no asymptotic theory here", estimator);
  }
  return u;
}

EstimateUncertainty scaled_uncertainty(const UnitUncertainty& unit, double samples,
                                       double measurements) {
  EstimateUncertainty u;
  u.note = unit.note;
  const auto sd = [](const VectorX& variance, double n) -> VectorX {
    return (variance.cwiseMax(0.0) / n).cwiseSqrt();
  };
  if (unit.crb_variance && measurements > 0.0) u.crb_sd = sd(*unit.crb_variance, measurements);
  if (unit.estimator_variance) {
    if (!unit.per_measurement)
      u.sd = sd(*unit.estimator_variance, std::max(1.0, samples));
    else if (measurements > 0.0)
      u.sd = sd(*unit.estimator_variance, measurements);
  }
  return u;
}

EstimateUncertainty estimate_uncertainty(const DynamicModel& model, std::string_view estimator,
                                         const VectorX& theta, double samples,
                                         double measurements) {
  return scaled_uncertainty(unit_uncertainty(model, estimator, theta), samples, measurements);
}

namespace {

// The monomials of a quadratic in t (p variables): 1, t_i, then t_i t_j (i <= j).
VectorX monomials(const VectorX& t) {
  const Eigen::Index p = t.size();
  VectorX m(1 + p + p * (p + 1) / 2);
  Eigen::Index c = 0;
  m(c++) = 1.0;
  for (Eigen::Index i = 0; i < p; ++i) m(c++) = t(i);
  for (Eigen::Index i = 0; i < p; ++i)
    for (Eigen::Index j = i; j < p; ++j) m(c++) = t(i) * t(j);
  return m;
}

}  // namespace

UncertaintyTrack::UncertaintyTrack(const DynamicModel& model, std::string_view estimator,
                                   const VectorX& theta0)
    : cramer_rao_(theory_of(estimator) == AsymptoticTheory::cramer_rao),
      centre_(theta0),
      scale_(theta0.cwiseAbs()) {
  if (theory_of(estimator) != AsymptoticTheory::covariance_matching ||
      !(theta0.allFinite() && (theta0.array() > 0.0).all()))
    return;
  try {
    const CovarianceMatchingEstimator<Dynamic, Dynamic, Dynamic> est(
        model, VectorX::Constant(model.parameters(), 1.0));
    G_ = est.design_pseudo_inverse();
    // Fit points t = 0, e_i, 2 e_i, e_i + e_j (i < j): the quadratic through them is unique.
    const Eigen::Index p = theta0.size();
    std::vector<VectorX> points{VectorX::Zero(p)};
    for (Eigen::Index i = 0; i < p; ++i) {
      points.push_back(VectorX::Unit(p, i));
      points.push_back(2.0 * VectorX::Unit(p, i));
    }
    for (Eigen::Index i = 0; i < p; ++i)
      for (Eigen::Index j = i + 1; j < p; ++j)
        points.push_back(VectorX::Unit(p, i) + VectorX::Unit(p, j));
    const auto n = static_cast<Eigen::Index>(points.size());
    MatrixX V(n, n);
    std::vector<MatrixX> values;
    for (Eigen::Index r = 0; r < n; ++r) {
      const VectorX& t = points[static_cast<std::size_t>(r)];
      V.row(r) = monomials(t).transpose();
      const VectorX theta = centre_ + scale_.cwiseProduct(t);
      values.push_back(moment_covariance(est.moving_average(), model.Q(theta), model.R()));
    }
    const Eigen::PartialPivLU<MatrixX> lu(V);
    const MatrixX W = lu.inverse();  // n <= 10 coefficients: a tiny, well-conditioned system
    omega_.assign(static_cast<std::size_t>(n), MatrixX::Zero(values[0].rows(), values[0].cols()));
    for (Eigen::Index c = 0; c < n; ++c)
      for (Eigen::Index r = 0; r < n; ++r)
        omega_[static_cast<std::size_t>(c)] += W(c, r) * values[static_cast<std::size_t>(r)];
  } catch (const cmkf::Error&) {
    omega_.clear();  // no theory: the column stays empty, as S_v_sd would
  }
}

std::optional<VectorX> UncertaintyTrack::sd(const NoiseEstimate& e) const {
  const VectorX& theta = e.theta;
  if (!(theta.allFinite() && (theta.array() > 0.0).all())) return std::nullopt;
  if (cramer_rao_) {
    if (e.theta_sd.size() != theta.size() || !e.theta_sd.allFinite()) return std::nullopt;
    return theta.cwiseProduct(e.theta_sd);  // sd(theta) = theta sd(log theta), to first order
  }
  if (omega_.empty()) return std::nullopt;
  const VectorX m = monomials((theta - centre_).cwiseQuotient(scale_));
  MatrixX omega = m(0) * omega_[0];
  for (Eigen::Index c = 1; c < m.size(); ++c) omega += m(c) * omega_[static_cast<std::size_t>(c)];
  const MatrixX cov =
      asymptotic_theta_covariance(G_, omega, std::max(1.0, static_cast<double>(e.samples)));
  return cov.diagonal().cwiseMax(0.0).cwiseSqrt();
}

}  // namespace cmkf::mc::detail
