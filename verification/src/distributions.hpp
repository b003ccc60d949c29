#pragma once
// Private wrappers around the Boost.Math distributions used by the tests. A policy without
// promotion of double to long double is used so that results do not depend on the platform's
// long double format (80-bit x87, 128-bit, or plain double): reports stay reproducible across
// machines, and the quantiles are still accurate to a few ulp.
#include <boost/math/distributions/beta.hpp>
#include <boost/math/distributions/binomial.hpp>
#include <boost/math/distributions/chi_squared.hpp>
#include <boost/math/distributions/normal.hpp>
#include <boost/math/distributions/students_t.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace cmkf::verification::detail {

using Policy = boost::math::policies::policy<boost::math::policies::promote_double<false>,
                                             boost::math::policies::promote_float<false>>;
using ChiSquared = boost::math::chi_squared_distribution<double, Policy>;
using StudentT = boost::math::students_t_distribution<double, Policy>;
using Normal = boost::math::normal_distribution<double, Policy>;
using Beta = boost::math::beta_distribution<double, Policy>;
using Binomial = boost::math::binomial_distribution<double, Policy>;

/// Two-sided p-value 2 min(F, 1 - F) from the lower and upper tail probabilities, each computed
/// directly (not as 1 - F) so that small upper tails keep their relative accuracy.
inline double two_sided(double lower_tail, double upper_tail) {
  return std::min(1.0, 2.0 * std::min(lower_tail, upper_tail));
}

inline double chi2_two_sided_p(double dof, double x) {
  const ChiSquared d(dof);
  return two_sided(boost::math::cdf(d, x), boost::math::cdf(boost::math::complement(d, x)));
}

/// Lower and upper alpha/2 quantiles of chi2(dof).
inline double chi2_lower_quantile(double dof, double alpha) {
  return boost::math::quantile(ChiSquared(dof), alpha / 2.0);
}
inline double chi2_upper_quantile(double dof, double alpha) {
  return boost::math::quantile(boost::math::complement(ChiSquared(dof), alpha / 2.0));
}

/// t_{1 - alpha/2, df}.
inline double t_critical(double df, double alpha) {
  return boost::math::quantile(boost::math::complement(StudentT(df), alpha / 2.0));
}
inline double t_two_sided_p(double df, double t) {
  return std::min(1.0, 2.0 * boost::math::cdf(boost::math::complement(StudentT(df), std::abs(t))));
}

/// z_{1 - alpha/2}.
inline double z_critical(double alpha) {
  return boost::math::quantile(boost::math::complement(Normal(0.0, 1.0), alpha / 2.0));
}
inline double normal_two_sided_p(double z) {
  return std::min(1.0, std::erfc(std::abs(z) / std::numbers::sqrt2));
}

}  // namespace cmkf::verification::detail
