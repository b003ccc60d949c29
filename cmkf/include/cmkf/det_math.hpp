#pragma once
/// @file det_math.hpp
/// Transcendental functions built only from IEEE-754 basic operations (+ - * / and exact
/// scaling), so that their results are the same bits with any compiler, libm or machine.
/// The simulator and the seed model use them wherever a value reaches a random sample or a
/// model matrix, which keeps campaigns bit-identical across platforms (docs/architecture.md, "Exactness"). The
/// translation unit is compiled with -ffp-contract=off. Accuracy: within 2 ulp of the correctly
/// rounded result over the documented ranges (tested against std:: in det_math_test).

namespace cmkf::det {

/// Natural logarithm. @pre x > 0 and finite (returns NaN otherwise).
double log(double x);
/// Exponential. @pre |x| <= 700.
double exp(double x);
/// exp(x) - 1 without cancellation for small |x|: within 2 ulp for |x| <= ln2/2, 4 ulp beyond.
/// @pre |x| <= 700.
double expm1(double x);
/// Sine and cosine of x: Cody-Waite reduction x = k pi/2 + r with a four-part split of pi/2,
/// the reduced argument kept as a double-double r_hi + r_lo and carried into Taylor polynomials
/// on |r| <= pi/4. Within 2 ulp for |x| <= 1e6 (measured: at most 0.81 ulp, det_math_test and
/// property_tests/README.md). @pre |x| <= 1e6 (the reduction is exact for |x| < 2^20 pi/2; the
/// table profile's phase stays in [0, 2 pi)).
void sincos(double x, double& s, double& c);

namespace detail {

/// ln 2 split so that k * kLn2Hi is exact for |k| < 2^11.
inline constexpr double kLn2Hi = 6.93147180369123816490e-01;
inline constexpr double kLn2Lo = 1.90821492927058770002e-10;

/// log(2^k m) from f = m - 1 (m in [sqrt(1/2), sqrt(2)), so |s| < 0.1716 below) and dk = k:
/// log m = 2 atanh(s), s = f / (2 + f), by its series to s^23 (truncation below 1e-19
/// relative), in fdlibm's rearrangement 2 atanh(s) = 2s + s R, R = s2 p, 2s = f - s f, so
/// log(1 + f) = f - (hfsq - s (hfsq + R)), hfsq = f^2 / 2, the large term f added last.
/// The one kernel of log(), of its replica polar_log (normal_stream.hpp) and of that replica's
/// vector lanes (normal_stream.cpp), so that all three are the same IEEE operations in the
/// same order. T is double or a GCC/Clang vector of doubles (T{} is zero, and 0 + c is exact).
template <typename T>
inline T log_reduced(T f, T dk) {
  const T s = f / (2.0 + f);
  const T s2 = s * s;
  constexpr double kSeries[] = {2.0 / 21.0, 2.0 / 19.0, 2.0 / 17.0, 2.0 / 15.0, 2.0 / 13.0,
                                2.0 / 11.0, 2.0 / 9.0,  2.0 / 7.0,  2.0 / 5.0,  2.0 / 3.0};
  T p = T{} + 2.0 / 23.0;
  for (const double c : kSeries) p = p * s2 + c;
  const T hfsq = 0.5 * f * f;
  const T R = s2 * p;
  return dk * kLn2Hi - ((hfsq - (s * (hfsq + R) + dk * kLn2Lo)) - f);
}

}  // namespace detail

}  // namespace cmkf::det
