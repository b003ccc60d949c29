// Single-run innovation tests (single_run.hpp): the statistics against direct loops and closed
// forms on short fixed sequences, their size at alpha = 0.05 on white normal sequences, their
// power against an AR(1), a Student-t(5) and a mis-scaled NIS, and their preconditions.
#include "cmkf/verification/single_run.hpp"

#include <gtest/gtest.h>

#include <boost/math/distributions/chi_squared.hpp>

#include <algorithm>
#include <boost/math/distributions/binomial.hpp>
#include <boost/math/distributions/normal.hpp>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "cmkf/error.hpp"
#include "cmkf/normal_stream.hpp"
#include "cmkf/random.hpp"
#include "cmkf/types.hpp"

namespace cmkf::verification {
namespace {

using Sequence = std::vector<double>;
using NisValues = std::vector<double>;

constexpr double kAlpha = 0.05;
// Coverage of the binomial region that a rejection rate at the nominal alpha must fall in: a
// correct implementation fails a size check with probability <= 0.001 over seeds (the seeds
// are fixed, so the outcome is deterministic).
constexpr double kRateConfidence = 0.999;
constexpr int kNullReplications = 2000;
constexpr int kPowerReplications = 200;
constexpr int kLength = 2000;
constexpr int kLjungBoxLags = 10;
constexpr int kNisDim = 2;

// A fixed short sequence, neither symmetric nor periodic, for the exact values.
const Sequence kShort = {0.8, -1.3, 0.4, 2.1, -0.6, -1.7, 0.9, 0.2, -0.4, 1.5, -1.1, 0.3};

// ----- independent references -----

// r_L about zero, by the definition.
double reference_r(const Sequence& w, int lag) {
  double num = 0.0, den = 0.0;
  for (std::size_t t = 0; t < w.size(); ++t) {
    den += w[t] * w[t];
    if (t + static_cast<std::size_t>(lag) < w.size()) {
      num += w[t] * w[t + static_cast<std::size_t>(lag)];
    }
  }
  return num / den;
}

// P(chi2_k > x) for even k, in closed form: exp(-x/2) sum_{j < k/2} (x/2)^j / j!.
double even_chi2_upper(int k, double x) {
  double term = 1.0, sum = 0.0;
  for (int j = 0; j < k / 2; ++j) {
    sum += term;
    term *= (x / 2.0) / static_cast<double>(j + 1);
  }
  return std::exp(-x / 2.0) * sum;
}

double normal_two_sided(double z) { return std::erfc(std::abs(z) / std::numbers::sqrt2); }

// ----- sequences from the project's counter-based generator -----

cmkf::NormalStream stream(std::uint64_t seed, int replication, std::uint64_t component) {
  return cmkf::NormalStream(
      cmkf::StreamKey{seed, static_cast<std::uint64_t>(replication), component});
}

Sequence white(std::uint64_t seed, int replication, std::uint64_t component = 0) {
  cmkf::NormalStream normals = stream(seed, replication, component);
  Sequence w(kLength);
  for (double& x : w) {
    x = normals.normal();
  }
  return w;
}

// w_t = phi w_{t-1} + e_t, started in its stationary law and rescaled to unit variance.
Sequence ar1(std::uint64_t seed, int replication, double phi) {
  cmkf::NormalStream normals = stream(seed, replication, 0);
  const double unit = std::sqrt(1.0 - phi * phi);
  Sequence w(kLength);
  double state = normals.normal() / unit;
  for (double& x : w) {
    x = unit * state;
    state = phi * state + normals.normal();
  }
  return w;
}

// Student-t(dof) from normals, z / sqrt(chi2_dof / dof), scaled to unit variance.
Sequence student_t(std::uint64_t seed, int replication, int dof) {
  cmkf::NormalStream normals = stream(seed, replication, 0);
  const double nu = static_cast<double>(dof);
  const double unit = std::sqrt((nu - 2.0) / nu);
  Sequence w(kLength);
  for (double& x : w) {
    const double z = normals.normal();
    double chi2 = 0.0;
    for (int k = 0; k < dof; ++k) {
      const double g = normals.normal();
      chi2 += g * g;
    }
    x = unit * z / std::sqrt(chi2 / nu);
  }
  return w;
}

// NIS of a kNisDim-dimensional white normalised innovation: the sum of squares (chi2_m), times
// `scale` (a covariance mis-scaled by 1/scale).
NisValues nis(std::uint64_t seed, int replication, double scale) {
  NisValues q(kLength, 0.0);
  for (int c = 0; c < kNisDim; ++c) {
    const Sequence w = white(seed, replication, static_cast<std::uint64_t>(c));
    for (std::size_t t = 0; t < q.size(); ++t) {
      q[t] += scale * w[t] * w[t];
    }
  }
  return q;
}

// ----- rate checks -----

// The central kRateConfidence region of the number of rejections in `trials` independent tests
// at level alpha, when the test holds its level: binomial quantiles, rounded outwards.
struct CountRegion {
  double lower = 0.0, upper = 0.0;
};
CountRegion null_count_region(int trials, double alpha) {
  const boost::math::binomial_distribution<double> rejections(trials, alpha);
  const double tail = (1.0 - kRateConfidence) / 2.0;
  return {boost::math::quantile(rejections, tail),
          boost::math::quantile(boost::math::complement(rejections, tail))};
}

void report(const std::string& what, int rejections, int trials) {
  const double rate = static_cast<double>(rejections) / static_cast<double>(trials);
  ::testing::Test::RecordProperty(what, std::to_string(rate));
  std::cout << "[ rate     ] " << what << ": " << rejections << " / " << trials << " = " << rate
            << "\n";
}

void expect_size(const std::string& what, int rejections) {
  report(what, rejections, kNullReplications);
  const CountRegion region = null_count_region(kNullReplications, kAlpha);
  std::cout << "[ rate     ] " << what << ": 99.9% binomial region of the count at alpha " << kAlpha
            << ": [" << region.lower << ", " << region.upper << "]\n";
  EXPECT_GE(rejections, region.lower) << what << ": 99.9% region [" << region.lower << ", "
                                      << region.upper << "] of " << kNullReplications;
  EXPECT_LE(rejections, region.upper) << what << ": 99.9% region [" << region.lower << ", "
                                      << region.upper << "] of " << kNullReplications;
}

// ----- exact values -----

// How many of `replications` independent replications reject at kAlpha.
template <class PValue>
int count_rejections(int replications, PValue&& p_value) {
  int rejections = 0;
  for (int i = 0; i < replications; ++i) rejections += p_value(i) < kAlpha ? 1 : 0;
  return rejections;
}

// The test rejects at kAlpha in at least `min_rate` of kPowerReplications replications.
template <class PValue>
void expect_power(const std::string& what, double min_rate, PValue&& p_value) {
  const int rejections = count_rejections(kPowerReplications, p_value);
  report(what, rejections, kPowerReplications);
  EXPECT_GE(rejections, min_rate * kPowerReplications) << what;
}

TEST(SingleRun, AutocorrelationMatchesDefinition) {
  constexpr int kLags = 4;
  const AutocorrelationResult r = innovation_autocorrelation(kShort, kLags);
  const double n = static_cast<double>(kShort.size());
  ASSERT_EQ(r.lags.size(), static_cast<std::size_t>(kLags));
  EXPECT_EQ(r.count, static_cast<std::int64_t>(kShort.size()));
  EXPECT_DOUBLE_EQ(r.null_sd, 1.0 / std::sqrt(n));
  for (int lag = 1; lag <= kLags; ++lag) {
    const LagAutocorrelation& entry = r.lags[static_cast<std::size_t>(lag - 1)];
    const double expected = reference_r(kShort, lag);
    EXPECT_EQ(entry.lag, lag);
    EXPECT_NEAR(entry.value, expected, 1e-14) << "lag " << lag;
    EXPECT_NEAR(entry.p_value, normal_two_sided(expected * std::sqrt(n)), 1e-14) << "lag " << lag;
  }
}

TEST(SingleRun, AutocorrelationOfAlternatingSignsIsClosedForm) {
  // w_t = (-1)^t: sum_t w_t w_{t+L} = (-1)^L (n - L) and sum w^2 = n, about zero (the sample
  // mean is not subtracted: demeaning would change these values for odd n).
  constexpr int kCount = 9;
  constexpr int kLags = 3;
  Sequence w(kCount);
  for (int t = 0; t < kCount; ++t) {
    w[static_cast<std::size_t>(t)] = t % 2 == 0 ? 1.0 : -1.0;
  }
  const AutocorrelationResult r = innovation_autocorrelation(w, kLags);
  for (int lag = 1; lag <= kLags; ++lag) {
    const double sign = lag % 2 == 0 ? 1.0 : -1.0;
    EXPECT_NEAR(r.lags[static_cast<std::size_t>(lag - 1)].value,
                sign * static_cast<double>(kCount - lag) / kCount, 1e-15);
  }
}

TEST(SingleRun, LjungBoxMatchesDefinition) {
  constexpr int kLags = 4;  // even, so that the chi-square tail has a closed form
  const double n = static_cast<double>(kShort.size());
  double sum = 0.0;
  for (int lag = 1; lag <= kLags; ++lag) {
    const double r = reference_r(kShort, lag);
    sum += r * r / (n - lag);
  }
  const double expected_q = n * (n + 2.0) * sum;
  const LjungBoxResult lb = ljung_box_test(kShort, kLags);
  EXPECT_NEAR(lb.statistic, expected_q, 1e-13 * expected_q);
  EXPECT_EQ(lb.dof, kLags);
  EXPECT_EQ(lb.count, static_cast<std::int64_t>(kShort.size()));
  EXPECT_NEAR(lb.p_value, even_chi2_upper(kLags, expected_q), 1e-13);
}

TEST(SingleRun, JarqueBeraMatchesDefinition) {
  const double n = static_cast<double>(kShort.size());
  double mean = 0.0;
  for (const double x : kShort) {
    mean += x / n;
  }
  double m2 = 0.0, m3 = 0.0, m4 = 0.0;
  for (const double x : kShort) {
    m2 += std::pow(x - mean, 2) / n;
    m3 += std::pow(x - mean, 3) / n;
    m4 += std::pow(x - mean, 4) / n;
  }
  const double s = m3 / std::pow(m2, 1.5);
  const double k = m4 / (m2 * m2);
  const double jb = n / 6.0 * (s * s + (k - 3.0) * (k - 3.0) / 4.0);
  const JarqueBeraResult r = jarque_bera_test(kShort);
  EXPECT_NEAR(r.skewness, s, 1e-13);
  EXPECT_NEAR(r.kurtosis, k, 1e-13);
  EXPECT_NEAR(r.statistic, jb, 1e-13);
  EXPECT_EQ(r.dof, 2);
  EXPECT_EQ(r.count, static_cast<std::int64_t>(kShort.size()));
  EXPECT_NEAR(r.p_value, std::exp(-jb / 2.0), 1e-13);  // P(chi2_2 > x) = exp(-x/2)
}

TEST(SingleRun, JarqueBeraIgnoresLocationAndScale) {
  // The moments are central and standardised by the sample variance: a shift and a positive
  // scale leave S, K and JB unchanged (the shape alone is tested).
  Sequence moved = kShort;
  for (double& x : moved) {
    x = 3.0 * x + 5.0;
  }
  const JarqueBeraResult a = jarque_bera_test(kShort);
  const JarqueBeraResult b = jarque_bera_test(moved);
  EXPECT_NEAR(a.statistic, b.statistic, 1e-12);
  EXPECT_NEAR(a.skewness, b.skewness, 1e-12);
  EXPECT_NEAR(a.kurtosis, b.kurtosis, 1e-12);
}

TEST(SingleRun, NisWindowMatchesClosedForm) {
  // m = 2, c = 3: s ~ chi2_6, whose tail is closed-form; both sides of the median.
  for (const NisValues& q : {NisValues{0.5, 3.2, 1.1}, NisValues{4.0, 6.5, 2.9}}) {
    double s = 0.0;
    for (const double x : q) {
      s += x;
    }
    const double upper = even_chi2_upper(kNisDim * 3, s);
    const double expected_p = std::min(1.0, 2.0 * std::min(upper, 1.0 - upper));
    const NisWindowResult r = nis_window_test(q, kNisDim);
    EXPECT_DOUBLE_EQ(r.statistic, s);
    EXPECT_EQ(r.count, 3);
    EXPECT_DOUBLE_EQ(r.dof, 6.0);
    EXPECT_NEAR(r.p_value, expected_p, 1e-13) << "s = " << s;
  }
}

// Updates of different dimensions (partial measurements): the sum is chi2 of the summed dof,
// the constant-dimension form is the same test, and a value far above its own dof is rejected.
TEST(SingleRun, NisWindowWithPerUpdateDimensions) {
  const NisValues q{0.5, 3.0, 1.2, 2.5};
  const std::vector<int> same(q.size(), 2), mixed{1, 2, 1, 2};
  const NisWindowResult a = nis_window_test(q, same), b = nis_window_test(q, 2);
  EXPECT_EQ(a.dof, b.dof);
  EXPECT_EQ(a.p_value, b.p_value);
  const NisWindowResult c = nis_window_test(q, mixed);
  EXPECT_EQ(c.dof, 6.0);
  EXPECT_NEAR(c.p_value,
              std::min(1.0, 2.0 * std::min(boost::math::cdf(boost::math::chi_squared(6.0), 7.2),
                                           boost::math::cdf(boost::math::complement(
                                               boost::math::chi_squared(6.0), 7.2)))),
              1e-12);
  EXPECT_LT(nis_window_test(NisValues{40.0, 1.0}, std::vector<int>{1, 1}).p_value, 1e-6);
}

TEST(SingleRun, NisWindowKeepsSmallTailsAtLargeDof) {
  // dof = m c = 1e7: against the Wilson-Hilferty approximation (cube root of chi2_k / k normal
  // with mean 1 - 2/(9k) and variance 2/(9k)), whose error is O(1/k), at sums 3 and 10 of its
  // standard deviations away from the mean. The 10-sigma tail (~1e-23) is lost entirely if the
  // upper tail is taken as 1 - CDF.
  constexpr int kDim = 1000;
  constexpr int kCount = 10000;
  const double k = static_cast<double>(kDim) * kCount;
  const double wh_sd = std::sqrt(2.0 / (9.0 * k));
  const boost::math::normal_distribution<double> unit;
  for (const double z : {-3.0, 3.0, 10.0}) {
    const double s = k * std::pow(1.0 - 2.0 / (9.0 * k) + z * wh_sd, 3);
    const double expected_p = 2.0 * boost::math::cdf(boost::math::complement(unit, std::abs(z)));
    const NisValues q(kCount, s / kCount);
    const NisWindowResult r = nis_window_test(q, kDim);
    EXPECT_DOUBLE_EQ(r.dof, k);
    EXPECT_GT(r.p_value, 0.0);
    EXPECT_NEAR(r.p_value / expected_p, 1.0, 1e-3) << "z = " << z;
  }
}

TEST(SingleRun, StabilityMatchesDefinition) {
  // z = (1 - 0.5) / sqrt(0.3^2 + 0.4^2) = 1.
  const StabilityResult r = stability_test(1.0, 0.3, 0.5, 0.4);
  EXPECT_NEAR(r.difference, 0.5, 1e-15);
  EXPECT_NEAR(r.standard_error, 0.5, 1e-15);
  EXPECT_NEAR(r.statistic, 1.0, 1e-15);
  EXPECT_NEAR(r.p_value, normal_two_sided(1.0), 1e-15);

  const VectorX a{{1.0, -2.0}}, sa{{0.3, 0.2}}, b{{0.5, -1.0}}, sb{{0.4, 0.1}};
  const std::vector<StabilityResult> per = stability_test(a, sa, b, sb);
  ASSERT_EQ(per.size(), 2U);
  EXPECT_NEAR(per[0].statistic, 1.0, 1e-15);
  const double z1 = (-2.0 + 1.0) / std::sqrt(0.2 * 0.2 + 0.1 * 0.1);
  EXPECT_NEAR(per[1].statistic, z1, 1e-14);
  EXPECT_NEAR(per[1].p_value, normal_two_sided(z1), 1e-14);
}

// ----- size at alpha = 0.05 on white N(0, 1) sequences -----

TEST(SingleRun, LjungBoxHoldsItsLevel) {
  const int rejections = count_rejections(kNullReplications, [&](int i) {
    return ljung_box_test(white(101, i), kLjungBoxLags).p_value;
  });
  expect_size("ljung_box_size", rejections);
}

TEST(SingleRun, JarqueBeraHoldsItsLevel) {
  const int rejections = count_rejections(
      kNullReplications, [&](int i) { return jarque_bera_test(white(102, i)).p_value; });
  expect_size("jarque_bera_size", rejections);
}

TEST(SingleRun, NisWindowHoldsItsLevel) {
  const int rejections = count_rejections(
      kNullReplications, [&](int i) { return nis_window_test(nis(103, i, 1.0), kNisDim).p_value; });
  expect_size("nis_window_size", rejections);
}

// ----- power -----

TEST(SingleRun, LjungBoxDetectsAr1) {
  constexpr double kPhi = 0.2;
  expect_power("ljung_box_power_ar1_0.2", 0.99,
               [&](int i) { return ljung_box_test(ar1(201, i, kPhi), kLjungBoxLags).p_value; });
}

TEST(SingleRun, JarqueBeraDetectsStudentT5) {
  constexpr int kDof = 5;
  expect_power("jarque_bera_power_t5", 0.90,
               [&](int i) { return jarque_bera_test(student_t(202, i, kDof)).p_value; });
}

TEST(SingleRun, NisWindowDetectsScaleOf1_1) {
  constexpr double kScale = 1.1;
  expect_power("nis_window_power_scale_1.1", 0.90,
               [&](int i) { return nis_window_test(nis(203, i, kScale), kNisDim).p_value; });
}

// ----- preconditions -----

TEST(SingleRun, RejectsBadInputs) {
  constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const Sequence with_nan = {0.1, kNan, 0.3, -0.2, 0.5, -1.0, 0.7, 0.2, -0.4};
  const Sequence zeros(20, 0.0);
  const Sequence constant(20, 1.5);
  const Sequence seven = {0.1, -0.2, 0.3, -0.4, 0.5, -0.6, 0.7};

  // Autocorrelation and Ljung-Box: n > h >= 1, finite, not identically zero.
  EXPECT_THROW((void)innovation_autocorrelation(kShort, 0), cmkf::Error);
  EXPECT_THROW((void)ljung_box_test(kShort, 0), cmkf::Error);
  EXPECT_THROW((void)ljung_box_test(kShort, static_cast<int>(kShort.size())), cmkf::Error);
  EXPECT_NO_THROW((void)ljung_box_test(kShort, static_cast<int>(kShort.size()) - 1));
  EXPECT_THROW((void)ljung_box_test(with_nan, 2), cmkf::Error);
  EXPECT_THROW((void)innovation_autocorrelation(zeros, 2), cmkf::Error);

  // Jarque-Bera: n >= 8, finite, not constant.
  EXPECT_THROW((void)jarque_bera_test(seven), cmkf::Error);
  EXPECT_NO_THROW((void)jarque_bera_test(Sequence(kShort.begin(), kShort.begin() + 8)));
  EXPECT_THROW((void)jarque_bera_test(with_nan), cmkf::Error);
  EXPECT_THROW((void)jarque_bera_test(constant), cmkf::Error);

  // NIS window: c >= 1, m >= 1, finite and >= 0.
  EXPECT_THROW((void)nis_window_test(NisValues{}, 2), cmkf::Error);
  EXPECT_THROW((void)nis_window_test(NisValues{1.0, 2.0}, 0), cmkf::Error);
  EXPECT_THROW((void)nis_window_test(NisValues{1.0, -0.1}, 2), cmkf::Error);
  EXPECT_THROW((void)nis_window_test(NisValues{1.0, kInf}, 2), cmkf::Error);
  // Per-update dimensions (partial measurements): one per value, each >= 1.
  const std::vector<int> dims{1, 2};
  EXPECT_THROW((void)nis_window_test(NisValues{1.0}, dims), cmkf::Error);
  EXPECT_THROW((void)nis_window_test(NisValues{1.0, 2.0}, std::vector<int>{1, 0}), cmkf::Error);

  // Stability: finite estimates, finite positive standard errors, equal sizes.
  EXPECT_THROW((void)stability_test(1.0, 0.0, 0.5, 0.4), cmkf::Error);
  EXPECT_THROW((void)stability_test(1.0, 0.3, 0.5, -0.4), cmkf::Error);
  EXPECT_THROW((void)stability_test(kNan, 0.3, 0.5, 0.4), cmkf::Error);
  EXPECT_THROW((void)stability_test(1.0, kInf, 0.5, 0.4), cmkf::Error);
  const VectorX one{{1.0}}, two{{1.0, 2.0}};
  EXPECT_THROW((void)stability_test(two, two, two, one), cmkf::Error);
  EXPECT_THROW((void)stability_test(VectorX(), VectorX(), VectorX(), VectorX()), cmkf::Error);
}

}  // namespace
}  // namespace cmkf::verification
