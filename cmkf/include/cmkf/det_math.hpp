#pragma once
/// @file det_math.hpp
/// Transcendental functions built only from IEEE-754 basic operations (+ - * / and exact
/// scaling), so that their results are the same bits with any compiler, libm or machine.
/// The simulator and the seed model use them wherever a value reaches a random sample or a
/// model matrix, which keeps campaigns bit-identical across platforms (DEVELOPERS.md). The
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
/// Sine and cosine of x, with range reduction by 2*pi in double-double arithmetic.
/// @pre |x| <= 1e6 (the table profile's phase stays far below this).
void sincos(double x, double& s, double& c);

}  // namespace cmkf::det
