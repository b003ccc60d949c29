// Detection probabilities of the tests across runs (statistics.hpp, "Detection"): what
// `cmkf plan` predicts a campaign's checks to catch (docs/math.md, "Planning a campaign").
#include <Eigen/Cholesky>
#include <boost/math/distributions/non_central_t.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string_view>
#include <utility>
#include <vector>

#include "cmkf/verification/statistics.hpp"
#include "distributions.hpp"
#include "validate.hpp"

namespace cmkf::verification {

namespace {

// Beyond this many degrees of freedom the t statistic is normal to within 1e-6 in its
// quantiles, and Boost's non-central t is slow: the normal form is used.
constexpr double kNormalDof = 1e6;
// Up to this many degrees of freedom the non-central t is evaluated exactly.
constexpr double kExactDof = 1000.0;
// Past this distance between the non-centrality and the critical value the rejection
// probability is 1 to double precision (Phi(-40) ~ 4e-350).
constexpr double kCertain = 40.0;

void check_runs(std::string_view fn, std::int64_t runs, double alpha) {
  if (runs < 2) detail::fail(fn, "runs must be >= 2, got {}", runs);
  detail::require_probability(fn, "alpha", alpha);
}

}  // namespace

RejectionTails t_test_tails(double standardized_shift, std::int64_t runs, double alpha) {
  constexpr std::string_view fn = "t_test_tails";
  check_runs(fn, runs, alpha);
  detail::require_finite(fn, "standardized_shift", standardized_shift);
  const double n = static_cast<double>(runs), df = n - 1.0;
  // Computed for |ncp| (the upper tail carries it), then mirrored.
  const double ncp = std::abs(standardized_shift) * std::sqrt(n);
  RejectionTails r;
  const double tc = df > kNormalDof ? detail::z_critical(alpha) : detail::t_critical(df, alpha);
  // The normal approximation of the non-central t (Johnson, Kotz and Balakrishnan 1995, ch. 31):
  // T ~ N(ncp, 1 + t^2 / (2 df)) at t (1 - 1/(4 df)); used for many runs, where Boost's series
  // is slow or does not converge, and if it fails.
  const auto approximate = [&] {
    const detail::Normal z(0.0, 1.0);
    const double c = tc * (1.0 - 1.0 / (4.0 * df)), s = std::sqrt(1.0 + tc * tc / (2.0 * df));
    r.above = boost::math::cdf(boost::math::complement(z, (c - ncp) / s));
    r.below = boost::math::cdf(z, (-c - ncp) / s);
  };
  if (ncp - tc > kCertain) {
    r.above = 1.0;
  } else if (df > kExactDof) {
    approximate();
  } else {
    try {
      using NonCentralT = boost::math::non_central_t_distribution<double, detail::Policy>;
      const NonCentralT t(df, ncp);
      r.above = boost::math::cdf(boost::math::complement(t, tc));
      r.below = boost::math::cdf(t, -tc);
    } catch (const std::exception&) {
      approximate();
    }
  }
  if (standardized_shift < 0.0) std::swap(r.above, r.below);
  return r;
}

double t_test_detection(double standardized_shift, std::int64_t runs, double alpha) {
  const RejectionTails r = t_test_tails(standardized_shift, runs, alpha);
  return std::min(1.0, r.below + r.above);
}

double normal_rectangle_probability(const Eigen::MatrixXd& correlation,
                                    const Eigen::VectorXd& lower, const Eigen::VectorXd& upper,
                                    int points) {
  constexpr std::string_view fn = "normal_rectangle_probability";
  const Eigen::Index d = correlation.rows();
  if (correlation.cols() != d || lower.size() != d || upper.size() != d || d < 1)
    detail::fail(fn, "correlation must be d x d and the bounds of size d >= 1");
  if (points < 1) detail::fail(fn, "points must be >= 1, got {}", points);
  for (Eigen::Index i = 0; i < d; ++i) {
    if (!(std::abs(correlation(i, i) - 1.0) <= 1e-9))
      detail::fail(fn, "correlation({0}, {0}) must be 1, got {1}", i, correlation(i, i));
    if (!(lower(i) <= upper(i)))
      detail::fail(fn, "lower({0}) = {1} must be <= upper({0}) = {2}", i, lower(i), upper(i));
  }
  // A semidefinite correlation (two statistics that always move together) keeps its
  // Cholesky factor with a tiny ridge.
  const Eigen::MatrixXd ridge = correlation + 1e-10 * Eigen::MatrixXd::Identity(d, d);
  const Eigen::LLT<Eigen::MatrixXd> llt(ridge);
  if (llt.info() != Eigen::Success) detail::fail(fn, "correlation must be positive semidefinite");
  const Eigen::MatrixXd L = llt.matrixL();
  const detail::Normal z(0.0, 1.0);
  const auto Phi = [&](double x) {
    return x == -std::numeric_limits<double>::infinity()  ? 0.0
           : x == std::numeric_limits<double>::infinity() ? 1.0
                                                          : boost::math::cdf(z, x);
  };
  // Richtmyer's lattice: the square roots of the first primes.
  std::vector<double> alpha_lattice;
  for (int p = 2; static_cast<Eigen::Index>(alpha_lattice.size()) < d; ++p) {
    bool prime = true;
    for (int q = 2; q * q <= p; ++q) prime = prime && p % q != 0;
    if (prime) alpha_lattice.push_back(std::sqrt(static_cast<double>(p)));
  }
  double sum = 0.0;
  Eigen::VectorXd y(d);
  for (int k = 1; k <= points; ++k) {
    double f = 1.0;
    for (Eigen::Index i = 0; i < d && f > 0.0; ++i) {
      const double s = L.row(i).head(i).dot(y.head(i));
      const double a = Phi((lower(i) - s) / L(i, i)), b = Phi((upper(i) - s) / L(i, i));
      const double e = b - a;
      f *= e;
      if (i + 1 < d) {
        double w =
            std::fmod(static_cast<double>(k) * alpha_lattice[static_cast<std::size_t>(i)], 1.0);
        w = 1.0 - std::abs(2.0 * w - 1.0);  // baker's transform
        const double u = std::clamp(a + w * e, 1e-300, 1.0 - 1e-16);
        y(i) = boost::math::quantile(z, u);
      }
    }
    sum += f;
  }
  return std::clamp(sum / static_cast<double>(points), 0.0, 1.0);
}

double chi2_average_detection(double mean, double sum_sq, std::int64_t runs, int dof,
                              double alpha) {
  constexpr std::string_view fn = "chi2_average_detection";
  check_runs(fn, runs, alpha);
  detail::require_positive(fn, "dof", dof);
  if (!(std::isfinite(mean) && mean > 0.0 && std::isfinite(sum_sq) && sum_sq > 0.0))
    detail::fail(fn, "mean and sum_sq must be finite and > 0, got {} and {}", mean, sum_sq);
  const double n = static_cast<double>(runs), total = n * static_cast<double>(dof);
  if (total > kNormalDof) {
    // Both sums are normal to a few 1e-4 here, and Boost's gamma series does not converge.
    const detail::Normal z(0.0, 1.0);
    const double zc = detail::z_critical(alpha), half = zc * std::sqrt(2.0 * total);
    const double mu = n * mean, sd = std::sqrt(2.0 * n * sum_sq);
    return std::min(1.0,
                    boost::math::cdf(z, (total - half - mu) / sd) +
                        boost::math::cdf(boost::math::complement(z, (total + half - mu) / sd)));
  }
  const double lower = detail::chi2_lower_quantile(total, alpha);
  const double upper = detail::chi2_upper_quantile(total, alpha);
  // N runs' sum is sum_i lambda_i chi2_N: Satterthwaite's g chi2_h with the same two moments.
  const double g = sum_sq / mean, h = n * mean * mean / sum_sq;
  const detail::ChiSquared x(h);
  return std::min(1.0, boost::math::cdf(x, lower / g) +
                           boost::math::cdf(boost::math::complement(x, upper / g)));
}

}  // namespace cmkf::verification
