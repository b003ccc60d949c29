#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>

#include "cmkf/det_math.hpp"

namespace {

// Distance in units in the last place between two finite doubles of the same sign.
double ulps(double a, double b) {
  if (a == b) return 0.0;
  return std::abs(a - b) / std::abs(std::nextafter(b, 2.0 * b) - b);
}

// The largest error(v) over 200000 draws v uniform on [lo, hi), from a fixed seed.
template <typename Error>
double worst_over_uniform(std::uint64_t seed, double lo, double hi, Error error) {
  std::mt19937_64 gen(seed);
  std::uniform_real_distribution<double> v(lo, hi);
  double worst = 0.0;
  for (int i = 0; i < 200000; ++i) worst = std::max(worst, error(v(gen)));
  return worst;
}

TEST(DetMath, LogMatchesLibmWithinTwoUlp) {
  double worst = worst_over_uniform(12345, -300.0, 300.0, [](double expo) {
    const double x = std::pow(10.0, expo);
    return ulps(cmkf::det::log(x), std::log(x));
  });
  // Near x = 1 the result is tiny and relative error is what matters.
  for (double x = 0.5; x < 2.0; x += 1.0 / 4096.0)
    if (x != 1.0) worst = std::max(worst, ulps(cmkf::det::log(x), std::log(x)));
  EXPECT_LE(worst, 2.0);
  EXPECT_EQ(cmkf::det::log(1.0), 0.0);
  EXPECT_TRUE(std::isnan(cmkf::det::log(-1.0)));
  EXPECT_TRUE(std::isnan(cmkf::det::log(0.0)));
}

TEST(DetMath, ExpMatchesLibmWithinTwoUlp) {
  double worst = worst_over_uniform(777, -700.0, 700.0,
                                    [](double v) { return ulps(cmkf::det::exp(v), std::exp(v)); });
  for (double v = -1e-3; v < 1e-3; v += 1e-6)
    worst = std::max(worst, ulps(cmkf::det::exp(v), std::exp(v)));
  EXPECT_LE(worst, 2.0);
  EXPECT_EQ(cmkf::det::exp(0.0), 1.0);
}

TEST(DetMath, Expm1MatchesLibmWithinTwoUlp) {
  // Outside |x| <= ln2/2 expm1 is exp(x) - 1, which may lose up to two more ulp.
  double wide = 0.0;
  for (double v = -1.0; v < 1.0; v += 1.0 / 8192.0)
    if (std::abs(v) > 0.35) wide = std::max(wide, ulps(cmkf::det::expm1(v), std::expm1(v)));
  EXPECT_LE(wide, 4.0);
  double worst = 0.0;
  for (double v = -0.34; v < 0.34; v += 1.0 / 8192.0)
    if (v != 0.0) worst = std::max(worst, ulps(cmkf::det::expm1(v), std::expm1(v)));
  for (double v = 1e-12; v < 1e-3; v *= 1.1) {
    worst = std::max(worst, ulps(cmkf::det::expm1(v), std::expm1(v)));
    worst = std::max(worst, ulps(cmkf::det::expm1(-v), std::expm1(-v)));
  }
  EXPECT_LE(worst, 2.0);
}

TEST(DetMath, SinCosMatchLibm) {
  const double worst = worst_over_uniform(99, -100.0, 100.0, [](double v) {
    double s = 0.0, c = 0.0;
    cmkf::det::sincos(v, s, c);
    // Absolute error relative to 1 (values near zero crossings have no meaningful ulp scale).
    return std::max(std::abs(s - std::sin(v)), std::abs(c - std::cos(v)));
  });
  EXPECT_LE(worst, 4.0 * 2.220446049250313e-16);
}

// Error of `got` in ulp of the exact value, estimated with the long-double libm (64-bit
// significand: its own error is below 2^-10 double ulp). ulp(y) = 2^(floor(log2 |y|) - 52).
double ulps_from(double got, long double ref) {
  int e = 0;
  std::frexp(static_cast<double>(ref), &e);
  const long double ulp = std::ldexp(1.0L, std::max(e - 53, -1074));
  return static_cast<double>(std::fabs(static_cast<long double>(got) - ref) / ulp);
}

// Regression (found by the property DetMathProperty.SinCosWithinTwoUlp): the three-part Cody-Waite
// reduction rounded r = x - k pi/2 to one double and dropped its tail, up to 0.5 ulp(r) more
// error, which took sincos beyond its documented 2 ulp for |x| > ~1e4. At these arguments the
// old code was 2.02 to 2.36 ulp off; the reduction with r = r_hi + r_lo carried into the
// polynomials is within 0.81 ulp (2 x 10^7 arguments per range), so 1 ulp here catches a lost
// tail.
TEST(DetMath, SinCosRegressionAtArgumentsTheDroppedTailPushedBeyondTwoUlp) {
  struct Case {
    double x;
    bool check_sin;  // the component that was beyond 2 ulp (old error in the comment)
  };
  const Case cases[] = {
      {-905238.40603418648, false},  // cos: 2.157 ulp
      {-129885.48935391009, true},   // sin: 2.022 ulp
      {496613.79211850208, true},    // sin: 2.356 ulp
      {9928.8784001209278, false},   // cos: 2.251 ulp
      {65613.985217206646, false},   // cos: 2.222 ulp
  };
  for (const auto& k : cases) {
    double s = 0.0, c = 0.0;
    cmkf::det::sincos(k.x, s, c);
    const long double xl = k.x;
    const double err = k.check_sin ? ulps_from(s, std::sin(xl)) : ulps_from(c, std::cos(xl));
    EXPECT_LE(err, 1.0) << (k.check_sin ? "sin(" : "cos(") << std::hexfloat << k.x << ")";
    // Both components within the documented bound.
    EXPECT_LE(ulps_from(s, std::sin(xl)), 2.0);
    EXPECT_LE(ulps_from(c, std::cos(xl)), 2.0);
  }
}

// The documented accuracy over the documented range |x| <= 1e6: uniform arguments at three
// scales and the doubles next to multiples k pi/2 (tiny reduced arguments, where an inexact
// reduction shows at once). Measured maximum of this scan: 0.76 ulp (0.5 next to k pi/2).
TEST(DetMath, SinCosWithinTwoUlpOverDocumentedRange) {
  std::mt19937_64 gen(2024);
  double worst = 0.0;
  auto check = [&](double v) {
    double s = 0.0, c = 0.0;
    cmkf::det::sincos(v, s, c);
    const long double vl = v;
    worst = std::max({worst, ulps_from(s, std::sin(vl)), ulps_from(c, std::cos(vl))});
  };
  for (double range : {2.0 * 3.14159265358979323846, 1e4, 1e6}) {
    std::uniform_real_distribution<double> x(-range, range);
    for (int i = 0; i < 100000; ++i) check(x(gen));
  }
  const long double half_pi = 1.5707963267948966192313216916397514L;
  std::uniform_int_distribution<int> k(-636619, 636619);
  for (int i = 0; i < 20000; ++i) {
    const double v = static_cast<double>(static_cast<long double>(k(gen)) * half_pi);
    check(v);
    check(std::nextafter(v, 0.0));
  }
  EXPECT_LE(worst, 2.0);
}

}  // namespace
