#include "cmkf/det_math.hpp"

#include <cmath>
#include <limits>

namespace cmkf::det {
double log(double x) {
  if (!(x > 0.0) || !std::isfinite(x)) return std::numeric_limits<double>::quiet_NaN();
  int e = 0;
  double m = std::frexp(x, &e);  // exact: x = m 2^e, m in [0.5, 1)
  if (m < 0.70710678118654752440) {
    m *= 2.0;  // exact
    e -= 1;
  }
  // m in [sqrt(1/2), sqrt(2)); f = m - 1 is exact (Sterbenz).
  return detail::log_reduced(m - 1.0, static_cast<double>(e));
}

namespace {

// Taylor polynomial p with exp(r) = 1 + r + r^2 p(r) on |r| <= ln2/2, to r^17/17!
// (truncation below 1e-19 relative).
double exp_tail(double r) {
  double p = 1.0 / 355687428096000.0;  // 1/17!
  const double inv[] = {1.0 / 20922789888000.0,
                        1.0 / 1307674368000.0,
                        1.0 / 87178291200.0,
                        1.0 / 6227020800.0,
                        1.0 / 479001600.0,
                        1.0 / 39916800.0,
                        1.0 / 3628800.0,
                        1.0 / 362880.0,
                        1.0 / 40320.0,
                        1.0 / 5040.0,
                        1.0 / 720.0,
                        1.0 / 120.0,
                        1.0 / 24.0,
                        1.0 / 6.0,
                        0.5};
  for (double c : inv) p = p * r + c;
  return p;
}

}  // namespace

double expm1(double x) {
  if (std::abs(x) <= 0.34657359027997264) return x + x * x * exp_tail(x);
  return exp(x) - 1.0;
}

double exp(double x) {
  if (std::isnan(x)) return x;
  // x = k ln2 + r, |r| <= ln2/2; exp(x) = 2^k exp(r).
  const double kd = std::nearbyint(x * 1.44269504088896338700);
  const double hi = x - kd * detail::kLn2Hi;
  const double lo = kd * detail::kLn2Lo;
  const double r = hi - lo;
  const double p = exp_tail(r);
  // exp(r) = 1 + r + r^2 * p(r); add the small terms first.
  const double er = 1.0 + (r + r * r * p);
  return std::ldexp(er, static_cast<int>(kd));
}

namespace {

/// (a + b) = s + e exactly, s = fl(a + b) (Knuth's TwoSum: six operations, no condition on
/// the magnitudes; needs round-to-nearest and no reassociation, which -ffp-contract=off and the
/// absence of -ffast-math guarantee).
inline void two_sum(double a, double b, double& s, double& e) {
  s = a + b;
  const double bv = s - a;
  e = (a - (s - bv)) + (b - bv);
}

}  // namespace

void sincos(double x, double& s, double& c) {
  // Cody-Waite reduction x = k pi/2 + r, |r| <= pi/4 (+ rounding of k), with pi/2 split in four
  // parts (fdlibm's pio2_1, pio2_2, pio2_3 of 33 bits each and the 53-bit tail pio2_3t):
  // k * pio2_i is exact for |k| < 2^20 (33 + 20 bits), x - k pio2_1 is exact (Sterbenz for
  // k != 0), and the four parts give pi/2 to ~2^-152 relative. r is kept as an unevaluated sum
  // r_hi + r_lo (|r_lo| <= ulp(r_hi) / 2): dropping r_lo, as the earlier three-part version did,
  // adds up to 0.5 ulp(r) to the result and took the error to 2.4 ulp for |x| > 1e4.
  constexpr double kTwoOverPi = 6.36619772367581382433e-01;
  constexpr double kPio2_1 = 1.57079632673412561417e+00;   // first 33 bits of pi/2
  constexpr double kPio2_2 = 6.07710050630396597660e-11;   // next 33 bits
  constexpr double kPio2_3 = 2.02226624871116645580e-21;   // next 33 bits
  constexpr double kPio2_3t = 8.47842766036889956997e-32;  // pi/2 - (pio2_1 + pio2_2 + pio2_3)
  const double kd = std::nearbyint(x * kTwoOverPi);
  const double t = x - kd * kPio2_1;  // exact
  // r = t - k pio2_2 - k pio2_3 - k pio2_3t: the first two subtractions with their exact
  // errors; the rounding of k pio2_3t (|.| <= 2^-54 * 5.4e-26) and of the sum of the small
  // terms stay far below ulp(r) even where r is tiny (x next to a multiple of pi/2, where the
  // subtractions cancel exactly by Sterbenz and the errors are zero).
  double s1 = 0.0, e1 = 0.0, s2 = 0.0, e2 = 0.0;
  two_sum(t, -(kd * kPio2_2), s1, e1);
  two_sum(s1, -(kd * kPio2_3), s2, e2);
  const double tail = (e1 + e2) - kd * kPio2_3t;
  const double r = s2 + tail;           // r_hi
  const double r_lo = tail - (r - s2);  // exact (Fast2Sum, |s2| >= |tail|)
  const double r2 = r * r;
  // Taylor series on |r| <= pi/4, to r^21 (sin) and r^20 (cos): truncation below 1e-18.
  double ps = -1.0 / 51090942171709440000.0;  // -1/21!
  const double sin_c[] = {1.0 / 121645100408832000.0,
                          -1.0 / 355687428096000.0,
                          1.0 / 1307674368000.0,
                          -1.0 / 6227020800.0,
                          1.0 / 39916800.0,
                          -1.0 / 362880.0,
                          1.0 / 5040.0,
                          -1.0 / 120.0,
                          1.0 / 6.0};
  // sin r = r - r^3/6 + ...: accumulate p(r2) with alternating signs handled in coefficients.
  for (double k : sin_c) ps = ps * r2 + k;
  // ps now holds 1/6 - r2/120 + ... with the sign convention sin r = r - r^3 * ps.
  // sin(r_hi + r_lo) = sin r_hi + r_lo cos r_hi + O(r_lo^2), cos r_hi ~ 1 - r_hi^2/2 (the
  // neglected r_lo r^4/24 is below 0.01 ulp); the large term r is added last.
  const double sr = r - (r * r2 * ps - r_lo * (1.0 - 0.5 * r2));
  double pc = 1.0 / 2432902008176640000.0;  // 1/20!
  const double cos_c[] = {
      -1.0 / 6402373705728000.0, 1.0 / 20922789888000.0, -1.0 / 87178291200.0, 1.0 / 479001600.0,
      -1.0 / 3628800.0,          1.0 / 40320.0,          -1.0 / 720.0,         1.0 / 24.0};
  for (double k : cos_c) pc = pc * r2 + k;
  // cos(r_hi + r_lo) = 1 - r^2/2 + r^4 pc - r_lo sin r_hi, sin r_hi ~ r_hi (the neglected
  // r_lo r^3/6 is below 0.04 ulp). w = fl(1 - r^2/2) and its rounding error (1 - w) - r^2/2
  // (exact: fdlibm's __kernel_cos) go into the small terms, so that only the last addition
  // rounds at the scale of the result.
  const double hz = 0.5 * r2;
  const double w = 1.0 - hz;
  const double cr = w + (((1.0 - w) - hz) + (r2 * r2 * pc - r * r_lo));
  const long q = static_cast<long>(kd) & 3L;
  switch (q) {
    case 0:
      s = sr;
      c = cr;
      break;
    case 1:
      s = cr;
      c = -sr;
      break;
    case 2:
      s = -sr;
      c = -cr;
      break;
    default:
      s = -cr;
      c = sr;
      break;
  }
}

}  // namespace cmkf::det
