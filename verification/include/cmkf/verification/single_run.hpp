#pragma once
/// @file single_run.hpp
/// Statistical tests on the innovations of one filter run with no truth (one flight
/// recording): whiteness (Ljung & Box 1978 portmanteau, and the per-lag autocorrelations with
/// their bound), normality (Jarque & Bera 1980), the time-averaged NIS over a window
/// (Bar-Shalom, Li, Kirubarajan 2001, sec. 5.4.2, single-run test) and the stability of an
/// estimate between two halves of the record.
///
/// The sequences w_1..w_n are one component's *normalised* innovations (nu divided by its
/// predicted standard deviation, or a component of S^{-1/2} nu): under the null hypothesis of a
/// consistent filter they are independent N(0, 1). Every p-value is the probability, under that
/// null, of a statistic at least as extreme as the one observed; none of these functions decides
/// at a level, so that a caller can pool the p-values of several tests (e.g. Holm's procedure,
/// statistics.hpp) before deciding.
///
/// Violated preconditions (the @pre of each function) throw cmkf::Error (cmkf/error.hpp).
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "cmkf/types.hpp"

namespace cmkf::verification {

// ---------------------------------------------------------------------------------------------
// Whiteness
// ---------------------------------------------------------------------------------------------

/// The normalised autocorrelation at one lag and its p-value.
struct LagAutocorrelation {
  int lag = 0;                                                ///< L >= 1
  double value = std::numeric_limits<double>::quiet_NaN();    ///< r_L
  double p_value = std::numeric_limits<double>::quiet_NaN();  ///< two-sided, r_L ~ N(0, 1/n)
};

struct AutocorrelationResult {
  std::int64_t count = 0;  ///< n, the length of the sequence
  /// Standard deviation of every r_L under the null, 1/sqrt(n).
  double null_sd = std::numeric_limits<double>::quiet_NaN();
  std::vector<LagAutocorrelation> lags;  ///< L = 1..h, in order
};

/// Per-lag normalised autocorrelation about zero of one component's normalised innovations:
///   r_L = sum_{t=1}^{n-L} w_t w_{t+L} / sum_{t=1}^{n} w_t^2,   L = 1..h,
/// the mean taken as 0 (not the sample mean): under the null the innovations have mean zero, and
/// a non-zero mean is itself a defect that then shows as correlation at every lag. Each r_L gets
/// the two-sided p-value 2 (1 - Phi(sqrt(n) |r_L|)), i.e. r_L ~ N(0, 1/n) (Bartlett's bound;
/// the exact variance of the numerator is (n - L), so 1/n is slightly conservative, by the
/// factor (n - L)/n, at the larger lags).
/// Validity: asymptotic, for n >> h; the h entries are separate tests, approximately
/// independent (combine them with Holm's procedure or use ljung_box_test).
/// @pre w finite, n > h >= 1, sum w_t^2 > 0.
[[nodiscard]] AutocorrelationResult innovation_autocorrelation(std::span<const double> w,
                                                               int max_lag);

struct LjungBoxResult {
  double statistic = std::numeric_limits<double>::quiet_NaN();  ///< Q
  int dof = 0;             ///< h, the number of lags (degrees of freedom of the chi-square)
  std::int64_t count = 0;  ///< n
  double p_value = std::numeric_limits<double>::quiet_NaN();  ///< upper tail P(chi2_h > Q)
};

/// Ljung-Box portmanteau test of whiteness (Ljung & Box 1978, Biometrika 65, 297-303) of one
/// component's normalised innovations, with r_L of innovation_autocorrelation (mean taken as 0):
///   Q = n (n + 2) sum_{L=1}^{h} r_L^2 / (n - L),   p = P(chi2_h > Q).
/// Under the null Q is asymptotically chi2_h. No degrees of freedom are subtracted: the
/// innovations are tested, not residuals of a model fitted to this sequence.
/// Validity: asymptotic, requires n >> h (h = 10..20 for n in the thousands is typical; a large
/// h dilutes the power against short-range correlation).
/// @pre w finite, n > h >= 1, sum w_t^2 > 0.
[[nodiscard]] LjungBoxResult ljung_box_test(std::span<const double> w, int max_lag);

// ---------------------------------------------------------------------------------------------
// Normality
// ---------------------------------------------------------------------------------------------

struct JarqueBeraResult {
  double statistic = std::numeric_limits<double>::quiet_NaN();  ///< JB
  double skewness = std::numeric_limits<double>::quiet_NaN();   ///< S
  double kurtosis = std::numeric_limits<double>::quiet_NaN();   ///< K (3 for a normal)
  int dof = 2;
  std::int64_t count = 0;                                     ///< n
  double p_value = std::numeric_limits<double>::quiet_NaN();  ///< upper tail P(chi2_2 > JB)
};

/// Jarque-Bera test of normality (Jarque & Bera 1980, Economics Letters 6, 255-259) of one
/// component: with the sample mean wbar and the central sample moments
/// m_k = (1/n) sum_t (w_t - wbar)^k,
///   S = m_3 / m_2^{3/2},  K = m_4 / m_2^2,  JB = n/6 (S^2 + (K - 3)^2 / 4),  p = P(chi2_2 > JB).
/// Why the moments are central and scaled by the sample variance, although under the null the
/// normalised innovations have mean 0 and variance 1: the weights n/6 and n/24 are the inverse
/// asymptotic variances of S and K with *estimated* mean and variance. About a mean fixed at 0,
/// sqrt(n) S has variance 15 instead of 6; scaled by the null's unit variance, sqrt(n)(K - 3)
/// has variance 96 instead of 24. Either would inflate the size far above alpha. So this tests
/// the shape only; the mean and the scale are tested by ljung_box_test (a mean shows as
/// correlation) and nis_window_test.
/// Validity: asymptotic (S and K are asymptotically independent normals under the null), and
/// the convergence is slow. Simulated rates of p < alpha for white N(0, 1) sequences (2e5
/// replications): at alpha = 0.05, 0.009 (n = 10), 0.024 (n = 20), 0.037 (n = 50), 0.043
/// (n = 100), 0.048 (n = 500), 0.049 (n = 1000); at alpha = 0.01 the test is instead too
/// liberal, 0.018-0.019 for n = 50..200 and 0.012 at n = 2000. Use it for records of at least
/// several hundred innovations, and below n ~ 1000 read p-values far below 0.01 as "not normal"
/// rather than as exact tail probabilities.
/// @pre w finite, n >= 8, w not constant.
[[nodiscard]] JarqueBeraResult jarque_bera_test(std::span<const double> w);

// ---------------------------------------------------------------------------------------------
// Consistency of the NIS
// ---------------------------------------------------------------------------------------------

struct NisWindowResult {
  double statistic = std::numeric_limits<double>::quiet_NaN();  ///< s = sum_t q_t
  double dof = std::numeric_limits<double>::quiet_NaN();        ///< m c
  std::int64_t count = 0;                                       ///< c, the NIS values summed
  double p_value = std::numeric_limits<double>::quiet_NaN();    ///< two-sided
};

/// Time-averaged NIS of one run over a window (Bar-Shalom et al. 2001, sec. 5.4.2, single-run
/// test): given the NIS values q_1..q_c of the window, each chi2_m under the null,
///   s = sum_t q_t ~ chi2_{m c}   if the innovations are also white (independent over time),
///   p = min(1, 2 min(P(X <= s), P(X >= s))),  X ~ chi2_{m c}.
/// Both tails come from Boost's chi-square distribution, the upper one through its complement,
/// so that p keeps its relative accuracy at small values and dof up to ~1e7.
/// Validity: exact for white Gaussian innovations; positively correlated innovations make the
/// spread of s larger than chi2_{m c}'s, hence test whiteness too (ljung_box_test).
/// @pre values finite and >= 0, c >= 1, m >= 1.
[[nodiscard]] NisWindowResult nis_window_test(std::span<const double> nis_values,
                                              int measurement_dim);
/// The same when update t measured dims[t] components (partial measurements): q_t ~ chi2_{dims[t]}
/// and s ~ chi2_{sum dims}. @pre dims.size() == nis_values.size(), every dims[t] >= 1.
[[nodiscard]] NisWindowResult nis_window_test(std::span<const double> nis_values,
                                              std::span<const int> dims);

// ---------------------------------------------------------------------------------------------
// Stability between two halves of a record
// ---------------------------------------------------------------------------------------------

struct StabilityResult {
  double difference = std::numeric_limits<double>::quiet_NaN();      ///< a - b
  double standard_error = std::numeric_limits<double>::quiet_NaN();  ///< sqrt(sa^2 + sb^2)
  double statistic = std::numeric_limits<double>::quiet_NaN();       ///< z
  double p_value = std::numeric_limits<double>::quiet_NaN();         ///< two-sided
};

/// Stability of an estimate between the two halves of a record: estimates a (first half) and b
/// (second half) with standard errors sa and sb,
///   z = (a - b) / sqrt(sa^2 + sb^2),   p = 2 (1 - Phi(|z|)).
/// Validity: the halves' estimates independent and each approximately normal with the stated
/// standard error (asymptotic for an estimator whose standard error comes from its asymptotic
/// theory); the halves must not overlap.
/// @pre a, b finite; sa, sb finite and > 0.
[[nodiscard]] StabilityResult stability_test(double first_half, double first_half_se,
                                             double second_half, double second_half_se);

/// stability_test per component of vector estimates (one result per component, in order). The
/// components are tested separately: their correlation is not used, so combine the p-values with
/// a procedure valid under dependence (Holm's).
/// @pre all four vectors of the same size >= 1, and each component as for stability_test.
[[nodiscard]] std::vector<StabilityResult> stability_test(const VectorX& first_half,
                                                          const VectorX& first_half_se,
                                                          const VectorX& second_half,
                                                          const VectorX& second_half_se);

}  // namespace cmkf::verification
