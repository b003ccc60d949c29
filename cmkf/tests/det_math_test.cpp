#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "cmkf/det_math.hpp"

namespace {

// Distance in units in the last place between two finite doubles of the same sign.
double ulps(double a, double b) {
  if (a == b) return 0.0;
  return std::abs(a - b) / std::abs(std::nextafter(b, 2.0 * b) - b);
}

TEST(DetMath, LogMatchesLibmWithinTwoUlp) {
  std::mt19937_64 gen(12345);
  std::uniform_real_distribution<double> expo(-300.0, 300.0);
  double worst = 0.0;
  for (int i = 0; i < 200000; ++i) {
    const double x = std::pow(10.0, expo(gen));
    worst = std::max(worst, ulps(cmkf::det::log(x), std::log(x)));
  }
  // Near x = 1 the result is tiny and relative error is what matters.
  for (double x = 0.5; x < 2.0; x += 1.0 / 4096.0)
    if (x != 1.0) worst = std::max(worst, ulps(cmkf::det::log(x), std::log(x)));
  EXPECT_LE(worst, 2.0);
  EXPECT_EQ(cmkf::det::log(1.0), 0.0);
  EXPECT_TRUE(std::isnan(cmkf::det::log(-1.0)));
  EXPECT_TRUE(std::isnan(cmkf::det::log(0.0)));
}

TEST(DetMath, ExpMatchesLibmWithinTwoUlp) {
  std::mt19937_64 gen(777);
  std::uniform_real_distribution<double> x(-700.0, 700.0);
  double worst = 0.0;
  for (int i = 0; i < 200000; ++i) {
    const double v = x(gen);
    worst = std::max(worst, ulps(cmkf::det::exp(v), std::exp(v)));
  }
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
  std::mt19937_64 gen(99);
  std::uniform_real_distribution<double> x(-100.0, 100.0);
  double worst = 0.0;
  for (int i = 0; i < 200000; ++i) {
    const double v = x(gen);
    double s = 0.0, c = 0.0;
    cmkf::det::sincos(v, s, c);
    // Absolute error relative to 1 (values near zero crossings have no meaningful ulp scale).
    worst = std::max({worst, std::abs(s - std::sin(v)), std::abs(c - std::cos(v))});
  }
  EXPECT_LE(worst, 4.0 * 2.220446049250313e-16);
}

}  // namespace
