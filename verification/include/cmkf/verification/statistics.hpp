#pragma once
/// @file statistics.hpp
/// Statistical tests of the verification suite: chi-square consistency tests of NEES/NIS
/// (Bar-Shalom, Li, Kirubarajan 2001, ch. 5; docs/math.md, "Verification statistics"), tests that
/// stay valid over correlated time windows, exact binomial intervals, family-wise error control
/// and the log-log convergence-rate fit.
///
/// Conventions shared by every function here:
/// - `alpha` is the false-alarm probability of one test, two-sided unless stated; `confidence`
///   is the coverage of an interval. Both must lie strictly inside (0, 1).
/// - A `TestResult::statistic` is always in the user's units (an average NEES, a sample mean,
///   a slope...), and `[lower, upper]` is the acceptance region *for that statistic*, so that
///   plots can draw it directly; `p_value` comes from the underlying pivotal distribution, which
///   `note` names. `passed` is `lower <= statistic <= upper`, which is the same decision as
///   `p_value >= alpha` up to rounding at the boundary. (exceedance_probability is the one
///   exception: there `[lower, upper]` is a confidence interval; see its comment.)
/// - Violated preconditions throw cmkf::Error (cmkf/error.hpp) with a message naming the function,
///   the argument and the offending value.
#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "cmkf/random.hpp"
#include "cmkf/verification/alpha.hpp"  // the range of every family-wise alpha

namespace cmkf::verification {

/// Outcome of one hypothesis test (see the file comment for the meaning of the fields).
struct TestResult {
  std::string name;
  double statistic = std::numeric_limits<double>::quiet_NaN();
  /// Degrees of freedom of the reference distribution; NaN when it has none (normal, binomial).
  double dof = std::numeric_limits<double>::quiet_NaN();
  double lower = std::numeric_limits<double>::quiet_NaN();
  double upper = std::numeric_limits<double>::quiet_NaN();
  double p_value = std::numeric_limits<double>::quiet_NaN();
  bool passed = false;
  /// Human-readable account: the distribution used, the pivotal value and the inputs.
  std::string note;
};

/// Two-sided acceptance region of an N-run average of chi2(dof) variables.
struct ChiSquareRegion {
  int runs = 0;
  int dof = 0;
  double alpha = std::numeric_limits<double>::quiet_NaN();
  /// Degrees of freedom of N * average, i.e. runs * dof.
  double total_dof = std::numeric_limits<double>::quiet_NaN();
  double lower = std::numeric_limits<double>::quiet_NaN();
  double upper = std::numeric_limits<double>::quiet_NaN();
  [[nodiscard]] bool contains(double average) const noexcept {
    return average >= lower && average <= upper;
  }
};

/// A confidence interval for a probability (or any scalar) with its point estimate.
struct Interval {
  double estimate = std::numeric_limits<double>::quiet_NaN();
  double lower = std::numeric_limits<double>::quiet_NaN();
  double upper = std::numeric_limits<double>::quiet_NaN();
  double confidence = std::numeric_limits<double>::quiet_NaN();
  [[nodiscard]] bool contains(double value) const noexcept {
    return value >= lower && value <= upper;
  }
};

// ---------------------------------------------------------------------------------------------
// Chi-square consistency tests of NEES / NIS
// ---------------------------------------------------------------------------------------------

/// Two-sided 1-alpha region of the N-run average of chi2(dof) variables:
/// `[chi2inv(alpha/2, N dof) / N, chi2inv(1 - alpha/2, N dof) / N]`, because N * average is
/// chi2(N dof) when the runs are independent.
/// @note Bar-Shalom et al. (2001), sec. 5.4.2 (Monte Carlo NEES/NIS tests); docs/math.md,
/// "Verification statistics".
///       For N = 50, dof = 2, alpha = 0.05 this is [1.484, 2.591] (their worked example).
/// @throws cmkf::Error if runs <= 0, dof <= 0 or alpha is not in (0, 1).
[[nodiscard]] ChiSquareRegion chi2_average_region(int runs, int dof, double alpha);

/// Per-step Monte Carlo average NEES (dof = n) or NIS (dof = m) test at one time step:
/// N * average ~ chi2(N dof). Two-sided p-value 2 min(F, 1 - F), F the chi2(N dof) CDF at
/// N * average. The runs must be independent; steps are not combined here (see
/// window_average_test / decimated_chi2_test for that).
/// @note Bar-Shalom et al. (2001), sec. 5.4.2; docs/math.md, "Verification statistics".
/// @throws cmkf::Error on runs <= 0, dof <= 0, alpha outside (0, 1), or an average
///         that is negative or not finite.
[[nodiscard]] TestResult mc_average_chi2_test(double average, int runs, int dof, double alpha);

/// Single-run time-average NIS (or NEES) test over K steps: K * average ~ chi2(K dof). Valid only
/// if the summands are independent over time, which holds for the NIS of a consistent filter
/// (white innovations) but NOT for NEES, whose consecutive values are strongly correlated.
/// @note Bar-Shalom et al. (2001), sec. 5.4.2 (single-run tests); docs/math.md, "Verification
/// statistics".
/// @throws cmkf::Error as mc_average_chi2_test, with steps in place of runs.
[[nodiscard]] TestResult time_average_chi2_test(double average, int steps, int dof, double alpha);

/// Window test that stays valid although consecutive steps are correlated: each run contributes
/// its own average of the NEES/NIS over the window; these N window averages are independent and
/// identically distributed across runs with mean `dof` under consistency, whatever the time
/// correlation inside a run. Their mean is compared with `dof` by a two-sided Student-t test,
/// df = N - 1 (the window average is a mean of many terms, hence close to normal).
/// `statistic` is the mean of the window averages; `[lower, upper]` is
/// `dof -/+ t_{1-alpha/2, N-1} s / sqrt(N)`.
/// @note docs/math.md, "Window averages across runs" (tests are based on quantities that are
///       independent across runs). A binomial count of per-step exceedances is not a valid
///       substitute.
/// @throws cmkf::Error if fewer than 2 averages, any not finite or negative, dof <= 0
///         or alpha outside (0, 1).
[[nodiscard]] TestResult window_average_test(std::span<const double> per_run_window_averages,
                                             int dof, double alpha);

/// Chi-square test of NEES/NIS values taken at decimated steps across runs: if the M = N K
/// values (N runs, K decimated steps each) are independent chi2(dof), their sum is
/// chi2(M dof). Valid only if the decimation stride makes consecutive retained values
/// negligibly correlated: check it with lag_autocorrelation on a long pilot run.
/// `statistic` is the average of the values; the region is chi2_average_region(M, dof, alpha).
/// @note docs/math.md, "Monte Carlo chi-square at steps" (steps decimated until their
///       correlation is shown negligible).
/// @throws cmkf::Error on an empty span, values that are negative or not finite,
///         dof <= 0 or alpha outside (0, 1).
[[nodiscard]] TestResult decimated_chi2_test(std::span<const double> decimated_values, int dof,
                                             double alpha);

/// Sample autocorrelation of a series at a lag, about the sample mean:
/// `r(j) = sum_{t<K-j} (x_t - m)(x_{t+j} - m) / sum_t (x_t - m)^2` (Box-Jenkins estimator).
/// For an independent series r(j) is approximately N(0, 1/K), so a decimation stride s is
/// adequate when |r(s)| of the per-step series is within a few 1/sqrt(K) on a pilot run long
/// enough that 1/sqrt(K) is itself small.
/// @throws cmkf::Error if lag < 0, lag >= size, a value is not finite, or the series is
///         constant (zero variance).
[[nodiscard]] double lag_autocorrelation(std::span<const double> series, int lag);

// ---------------------------------------------------------------------------------------------
// Tests across runs of scalar samples
// ---------------------------------------------------------------------------------------------

/// Bias test across runs: two-sided one-sample Student t-test of mean(samples) = expected,
/// df = N - 1. `statistic` is the sample mean; the region is `expected -/+ t s / sqrt(N)`.
/// A zero sample spread gives p = 1 if the mean equals `expected` exactly, else p = 0.
/// @throws cmkf::Error on fewer than 2 samples, a non-finite value or expected,
///         or alpha outside (0, 1).
[[nodiscard]] TestResult mean_test(std::span<const double> samples, double expected, double alpha);

/// Mean test across runs when the null distribution's variance is known exactly: two-sided
/// z-test of mean(samples) = expected with sd sqrt(variance / N) (the samples independent).
/// Unlike mean_test it does not estimate the spread from the samples, so a few extreme values
/// (heavy tails under the alternative) raise the statistic instead of widening the region.
/// `statistic` is the sample mean; the region is `expected -/+ z_(1-alpha/2) sqrt(variance/N)`.
/// @throws cmkf::Error on fewer than 2 samples, a non-finite value or expected,
///         variance not finite and > 0, or alpha outside (0, 1).
[[nodiscard]] TestResult mean_known_variance_test(std::span<const double> samples, double expected,
                                                  double variance, double alpha);

/// Detection: the probability that a test above rejects at level alpha when the null is false
/// (docs/math.md, "Planning a campaign"). `standardized_shift` is (true mean - expected) / sd,
/// sd the true spread of one run's value.
/// t_test_detection: mean_test / window_average_test across `runs` runs, per-run values normal:
/// the non-central t(runs - 1, shift sqrt(runs)) outside +-t_(1-alpha/2).
/// @throws cmkf::Error if runs < 2, alpha outside (0, 1) or the shift not finite.
[[nodiscard]] double t_test_detection(double standardized_shift, std::int64_t runs, double alpha);
/// The two rejection tails of t_test_detection for a signed shift: P(T < -t_c), P(T > t_c).
struct RejectionTails {
  double below = 0.0, above = 0.0;
};
[[nodiscard]] RejectionTails t_test_tails(double standardized_shift, std::int64_t runs,
                                          double alpha);
/// P(lower_i < X_i < upper_i for all i), X ~ N(0, correlation) (bounds may be infinite), by
/// Genz's sequential conditioning (Genz 1992, J. Comput. Graph. Statist. 1, 141-149) averaged
/// over a fixed Richtmyer lattice of `points` points with the baker's transform: deterministic,
/// error ~1e-3 or better for a few dozen dimensions.
/// @throws cmkf::Error if the shapes disagree, correlation is not positive
///         semidefinite with unit diagonal, lower > upper, or points < 1.
[[nodiscard]] double normal_rectangle_probability(const Eigen::MatrixXd& correlation,
                                                  const Eigen::VectorXd& lower,
                                                  const Eigen::VectorXd& upper, int points = 8192);
/// chi2_average_detection: mc_average_chi2_test (runs x dof) when each run's value is
/// sum_i lambda_i chi2_1 with sum lambda = mean and sum lambda^2 = sum_sq (a quadratic form of
/// a Gaussian error); the runs' sum is approximated by Satterthwaite's g chi2_h with the same
/// first two moments. @throws cmkf::Error also if mean or sum_sq is not finite and > 0.
[[nodiscard]] double chi2_average_detection(double mean, double sum_sq, std::int64_t runs, int dof,
                                            double alpha);

/// Spread test across runs: is the sample variance s^2 consistent with the filter-predicted
/// variance sigma^2? Under normality (N - 1) s^2 / sigma^2 ~ chi2(N - 1); two-sided.
/// `statistic` is the ratio s^2 / sigma^2 and the region is
/// `[chi2inv(alpha/2, N-1), chi2inv(1-alpha/2, N-1)] / (N - 1)`.
/// @throws cmkf::Error on fewer than 2 samples, a non-finite value, predicted variance
///         that is not finite and > 0, or alpha outside (0, 1).
[[nodiscard]] TestResult variance_ratio_test(std::span<const double> samples,
                                             double predicted_variance, double alpha);

/// Empirical exceedance probability `P(|x - truth| > epsilon)` (the convergence-in-probability
/// check) with its exact Clopper-Pearson interval at `confidence`. `statistic` is the observed
/// fraction and `[lower, upper]` the interval. With `max_probability` p0 < 1 the test passes if
/// the interval's upper end is <= p0, i.e. the data demonstrate P < p0; `p_value` is then the
/// exact binomial P(X <= x | p0), and passing is equivalent to p_value <= (1 - confidence) / 2.
/// With p0 = 1 (default) the result is informational: passed = true, p_value = 1.
/// @throws cmkf::Error on an empty span, non-finite values, epsilon not finite or < 0,
///         confidence outside (0, 1), or max_probability outside (0, 1].
[[nodiscard]] TestResult exceedance_probability(std::span<const double> samples, double truth,
                                                double epsilon, double confidence,
                                                double max_probability = 1.0);

// ---------------------------------------------------------------------------------------------
// Binomial intervals and multiple testing
// ---------------------------------------------------------------------------------------------

/// Exact (Clopper-Pearson) two-sided interval for a binomial proportion:
/// lower = Beta^-1((1-c)/2; x, n-x+1) (0 when x = 0), upper = Beta^-1((1+c)/2; x+1, n-x)
/// (1 when x = n). Coverage is at least `confidence` for every true p.
/// @note Clopper & Pearson (1934). 0 of 10 at 95% gives [0, 0.3085]; 5 of 10, [0.1871, 0.8129].
/// @throws cmkf::Error if trials <= 0, successes outside [0, trials] or confidence
///         outside (0, 1).
[[nodiscard]] Interval clopper_pearson(std::int64_t successes, std::int64_t trials,
                                       double confidence);

/// Holm's step-down procedure: which hypotheses are rejected at family-wise error rate
/// `alpha_family` (original order). Valid under arbitrary dependence between the tests, which
/// matters here because tests at nearby steps are strongly correlated.
/// @note Holm (1979), Scand. J. Statist. 6, 65-70.
/// @throws cmkf::Error on an empty span, a p-value outside [0, 1] or NaN, or
///         alpha_family outside (0, 1).
[[nodiscard]] std::vector<bool> holm_reject(std::span<const double> p_values, double alpha_family);

/// Holm's procedure with the designed false-alarm figures of the family.
struct FamilyResult {
  std::vector<bool> rejected;      ///< per hypothesis, original order
  std::vector<double> adjusted_p;  ///< Holm-adjusted p-values (reject iff adjusted_p <= alpha)
  std::size_t tests = 0;
  std::size_t rejections = 0;
  double alpha_family = std::numeric_limits<double>::quiet_NaN();
  /// Designed bound on P(at least one false alarm) when every null hypothesis holds: Holm
  /// guarantees alpha_family under any dependence.
  double fwer_bound = std::numeric_limits<double>::quiet_NaN();
  /// What the family-wise rate could reach if each test were run unadjusted at alpha_family:
  /// the union bound min(1, m alpha) (any dependence) and 1 - (1 - alpha)^m (independent tests).
  /// Reported so that a report can show why the adjustment is needed.
  double unadjusted_fwer_union_bound = std::numeric_limits<double>::quiet_NaN();
  double unadjusted_fwer_independent = std::numeric_limits<double>::quiet_NaN();
  bool passed = false;  ///< no hypothesis rejected
  std::string message;
};

/// Holm's procedure on raw p-values. Same preconditions as holm_reject.
[[nodiscard]] FamilyResult holm_family(std::span<const double> p_values, double alpha_family);
/// Holm's procedure on the p-values of a set of test results (their own `passed` is ignored).
[[nodiscard]] FamilyResult holm_family(std::span<const TestResult> tests, double alpha_family);

// ---------------------------------------------------------------------------------------------
// Convergence-rate fit
// ---------------------------------------------------------------------------------------------

/// Ordinary least-squares fit `log y = intercept + slope log x` with a Student-t interval on the
/// slope (df = n - 2, residuals assumed independent and homoscedastic in log space).
struct SlopeResult {
  double slope = std::numeric_limits<double>::quiet_NaN();
  double intercept = std::numeric_limits<double>::quiet_NaN();
  double standard_error = std::numeric_limits<double>::quiet_NaN();
  double lower = std::numeric_limits<double>::quiet_NaN();
  double upper = std::numeric_limits<double>::quiet_NaN();
  double confidence = std::numeric_limits<double>::quiet_NaN();
  double dof = std::numeric_limits<double>::quiet_NaN();
  double residual_sd = std::numeric_limits<double>::quiet_NaN();  ///< in natural-log units
  double r_squared = std::numeric_limits<double>::quiet_NaN();
  std::size_t points = 0;
  std::string message;
  /// Whether the confidence interval contains a reference slope (e.g. -1/2 for 1/sqrt(k)).
  [[nodiscard]] bool contains(double value) const noexcept {
    return value >= lower && value <= upper;
  }
};

/// Log-log slope with its t interval (see SlopeResult).
/// @throws cmkf::Error if the spans differ in size or have fewer than 3 points, a value
///         is not finite and > 0, all x are equal, or confidence is outside (0, 1).
[[nodiscard]] SlopeResult loglog_slope(std::span<const double> x, std::span<const double> y,
                                       double confidence);

/// The same fit as a test of `slope == expected_slope` at level alpha (two-sided t, df n - 2):
/// `statistic` is the slope and `[lower, upper] = expected_slope -/+ t se`, so passed iff the
/// 1 - alpha interval of the slope contains expected_slope.
[[nodiscard]] TestResult loglog_slope_test(std::span<const double> x, std::span<const double> y,
                                           double expected_slope, double alpha);

/// Convergence-rate test valid for errors of the same runs at several times: the log-log slope
/// of the RMS error across runs against log t (errors[r][c]: run r at time t[c]), with its
/// standard deviation from `resamples` bootstrap resamples of whole runs (independent across
/// runs, correlated in time within a run: the OLS t-interval of loglog_slope_test is then too
/// narrow). Two-sided normal test of slope == expected_slope at level alpha; `[lower, upper] =
/// expected -/+ z sd`. Resampling draws from `key`'s stream, so the result is deterministic.
/// @throws cmkf::Error on fewer than 2 runs or 3 times, non-finite errors, ragged
///         rows, resamples < 100.
[[nodiscard]] TestResult loglog_slope_bootstrap_test(std::span<const double> t,
                                                     const std::vector<std::vector<double>>& errors,
                                                     double expected_slope, double alpha,
                                                     const StreamKey& key, int resamples = 2000);

}  // namespace cmkf::verification
