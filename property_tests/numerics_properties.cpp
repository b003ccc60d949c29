// Properties of the deterministic numerics the simulator relies on for bit-identical campaigns
// (docs/architecture.md, "Exactness"): cmkf::det transcendental functions against the
// x87 long-double libm as reference, and the counter-based RandomStream.
#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <Random123/philox.h>

#include <bit>
#include <boost/math/distributions/chi_squared.hpp>
#include <boost/math/distributions/normal.hpp>
#include <cmath>
#include <cstdint>
#include <vector>

#include "cmkf/det_math.hpp"
#include "cmkf/random.hpp"
#include "generators.hpp"
#include "support.hpp"

namespace cmkf::property {
namespace {

// ---------------------------------------------------------------------------------------------
// det:: functions
// ---------------------------------------------------------------------------------------------

/// Error of `got` in units in the last place of the exact value, estimated by a long-double
/// reference (64-bit significand: its own error is below 2^-10 double ulp, which the bounds
/// below add as slack). ulp(y) = 2^(floor(log2 |y|) - 52) for normal y.
double ulp_error(double got, long double ref) {
  if (ref == 0.0L) return got == 0.0 ? 0.0 : kInf;
  int e = 0;
  std::frexp(static_cast<double>(ref), &e);  // |ref| in [2^(e-1), 2^e)
  const long double ulp = std::ldexp(1.0L, std::max(e - 53, -1074));
  return static_cast<double>(std::fabs(static_cast<long double>(got) - ref) / ulp);
}

constexpr double kReferenceSlack = 1.0 / 1024.0;

/// Checks f against ref on every x of the batch; the failure names the worst input.
template <typename F, typename Ref>
void require_ulps(const char* name, const UlpBatch& b, double bound, F&& f, Ref&& ref) {
  double worst = 0.0, worst_x = 0.0;
  for (double x : b.x) {
    const double err = ulp_error(f(x), ref(static_cast<long double>(x)));
    if (!(err <= worst)) {
      worst = err;
      worst_x = x;
    }
  }
  report_margin(name, worst / bound);
  if (!(worst <= bound + kReferenceSlack))
    RC_FAIL(std::string(name) + "(" + format_double(worst_x) + ") = " + format_double(f(worst_x)) +
            " is " + format_double(worst) + " ulp from the reference " +
            format_double(static_cast<double>(ref(static_cast<long double>(worst_x)))) +
            " (bound " + format_double(bound) + " ulp)");
}

// det::log is within 2 ulp of the correctly rounded log over every positive finite double,
// and near 1 where log(1 + f) is small; log(1) = 0 exactly.
RC_GTEST_PROP(DetMathProperty, LogWithinTwoUlp, ()) {
  const auto b =
      *rc::gen::oneOf(positive_doubles(), rc::gen::map(small_doubles(0.25), [](UlpBatch s) {
                        for (double& x : s.x) x = 1.0 + x;
                        return s;
                      }));
  require_ulps(
      "det::log", b, 2.0, [](double x) { return det::log(x); },
      [](long double x) { return std::log(x); });
  RC_ASSERT(det::log(1.0) == 0.0);
}

// det::exp is within 2 ulp over its documented range |x| <= 700, including tiny |x|.
RC_GTEST_PROP(DetMathProperty, ExpWithinTwoUlp, ()) {
  const auto b = *rc::gen::oneOf(uniform_doubles(700.0), small_doubles(1.0));
  require_ulps(
      "det::exp", b, 2.0, [](double x) { return det::exp(x); },
      [](long double x) { return std::exp(x); });
}

// det::expm1 is within 2 ulp for |x| <= ln2/2 and within 4 ulp up to |x| <= 700 (its header).
RC_GTEST_PROP(DetMathProperty, Expm1WithinDocumentedUlp, ()) {
  const auto near = *small_doubles(0.34657359027997264);
  require_ulps(
      "det::expm1 (|x| <= ln2/2)", near, 2.0, [](double x) { return det::expm1(x); },
      [](long double x) { return std::expm1(x); });
  const auto far = *uniform_doubles(700.0);
  require_ulps(
      "det::expm1 (|x| <= 700)", far, 4.0, [](double x) { return det::expm1(x); },
      [](long double x) { return std::expm1(x); });
}

// det::sincos is within 2 ulp for |x| <= 1e6 (its documented range): uniform inputs, tiny
// inputs, and the doubles nearest to multiples k pi/2, where the reduced argument is tiny and
// an inexact reduction shows at once.
RC_GTEST_PROP(DetMathProperty, SinCosWithinTwoUlp, ()) {
  const auto b =
      *rc::gen::oneOf(uniform_doubles(1e6), small_doubles(1.0), near_multiples_of_half_pi(636619));
  // One output of det::sincos: its sine, or its cosine.
  auto part = [](bool sine) {
    return [sine](double x) {
      double s = 0.0, c = 0.0;
      det::sincos(x, s, c);
      return sine ? s : c;
    };
  };
  require_ulps("det::sincos (sin)", b, 2.0, part(true), [](long double x) { return std::sin(x); });
  require_ulps("det::sincos (cos)", b, 2.0, part(false), [](long double x) { return std::cos(x); });
}

// ---------------------------------------------------------------------------------------------
// RandomStream
// ---------------------------------------------------------------------------------------------

// Two streams with the same key give bit-identical results for any interleaving of
// next_u64 / uniform / normal calls, and consume the same number of words.
RC_GTEST_PROP(RandomStreamProperty, SameKeySameBitsForAnyCallSequence, ()) {
  const auto key = *stream_key();
  const auto ops = *rc::gen::container<std::vector<int>>(rc::gen::inRange(0, 3));
  RandomStream a(key), b(key);
  for (int op : ops) {
    if (op == 0) {
      RC_ASSERT(a.next_u64() == b.next_u64());
    } else if (op == 1) {
      RC_ASSERT(std::bit_cast<std::uint64_t>(a.uniform()) ==
                std::bit_cast<std::uint64_t>(b.uniform()));
    } else {
      RC_ASSERT(std::bit_cast<std::uint64_t>(a.normal()) ==
                std::bit_cast<std::uint64_t>(b.normal()));
    }
    RC_ASSERT(a.words_used() == b.words_used());
  }
}

// Random access: word j of stream (seed, run, s) is word j mod 4 of
// Philox4x64-10(ctr = {s, floor(j / 4), 0, 0}, key = {seed, run}), so any run or block can be
// regenerated alone.
RC_GTEST_PROP(RandomStreamProperty, WordIsPhiloxOfCounter, ()) {
  const auto key = *stream_key();
  const int words = *uniform_int(1, 64);
  RandomStream s(key);
  r123::Philox4x64 philox;
  const r123::Philox4x64::key_type k = {{key.seed, key.run}};
  for (int j = 0; j < words; ++j) {
    const r123::Philox4x64::ctr_type ctr = {{key.stream, static_cast<std::uint64_t>(j / 4), 0, 0}};
    const auto block = philox(ctr, k);
    RC_ASSERT(s.next_u64() == block[static_cast<std::size_t>(j % 4)]);
  }
  RC_ASSERT(s.words_used() == static_cast<std::uint64_t>(words));
}

// uniform() is ((w >> 11) + 0.5) 2^-53 of the next word, strictly inside (0, 1).
RC_GTEST_PROP(RandomStreamProperty, UniformIsDocumentedMapOfNextWord, ()) {
  const auto key = *stream_key();
  RandomStream a(key), b(key);
  for (int j = 0; j < 64; ++j) {
    const double u = a.uniform();
    const double expected =
        (static_cast<double>(b.next_u64() >> 11) + 0.5) * (1.0 / 9007199254740992.0);
    RC_ASSERT(u == expected);
    RC_ASSERT(u > 0.0);
    RC_ASSERT(u < 1.0);
  }
}

// Changing any one component of the key (seed, run or stream id) changes the stream: the
// first four words differ in at least one place (a false alarm has probability 2^-256).
RC_GTEST_PROP(RandomStreamProperty, DistinctKeysDistinctStreams, ()) {
  const auto key = *stream_key();
  const int field = *uniform_int(0, 2);
  const auto delta = *rc::gen::resize(kFullSize, rc::gen::inRange<std::uint64_t>(1, ~0ULL));
  StreamKey other = key;
  (field == 0 ? other.seed : field == 1 ? other.run : other.stream) += delta;
  RandomStream a(key), b(other);
  bool differ = false;
  for (int j = 0; j < 4; ++j) differ = (a.next_u64() != b.next_u64()) || differ;
  RC_ASSERT(differ);
}

// normal() is Marsaglia's polar method on the stream's uniforms with cmkf::det::log, first
// v1 f then the cached v2 f: recomputed here from a twin stream, bit for bit.
RC_GTEST_PROP(RandomStreamProperty, NormalIsPolarMethodBitForBit, ()) {
  const auto key = *stream_key();
  RandomStream s(key), twin(key);
  for (int pair = 0; pair < 32; ++pair) {
    double v1 = 0.0, v2 = 0.0, r = 0.0;
    do {
      v1 = 2.0 * twin.uniform() - 1.0;
      v2 = 2.0 * twin.uniform() - 1.0;
      r = v1 * v1 + v2 * v2;
    } while (r >= 1.0 || r == 0.0);
    const double f = std::sqrt(-2.0 * det::log(r) / r);
    RC_ASSERT(std::bit_cast<std::uint64_t>(s.normal()) == std::bit_cast<std::uint64_t>(v1 * f));
    RC_ASSERT(std::bit_cast<std::uint64_t>(s.normal()) == std::bit_cast<std::uint64_t>(v2 * f));
  }
  RC_ASSERT(s.words_used() == twin.words_used());
}

// 4096 normals of any stream have mean and variance consistent with N(0, 1): z-test of the
// mean, chi-square test of sum x^2 (chi2(4096) under the hypothesis), each two-sided at
// false-alarm rate 1e-6.
RC_GTEST_PROP(RandomStreamProperty, NormalsHaveUnitMoments, ()) {
  const auto key = *stream_key();
  constexpr int kCount = 4096;
  constexpr double alpha = 1e-6;
  RandomStream s(key);
  double sum = 0.0, sq = 0.0;
  for (int i = 0; i < kCount; ++i) {
    const double x = s.normal();
    sum += x;
    sq += x * x;
  }
  const double z = sum / std::sqrt(static_cast<double>(kCount));
  const double zc = boost::math::quantile(boost::math::normal(), 1 - alpha / 2);
  RC_LOG() << "z = " << z << ", sum x^2 = " << sq << "\n";
  RC_ASSERT(std::abs(z) <= zc);
  const boost::math::chi_squared chi2(kCount);
  RC_ASSERT(sq >= boost::math::quantile(chi2, alpha / 2));
  RC_ASSERT(sq <= boost::math::quantile(chi2, 1 - alpha / 2));
}

}  // namespace
}  // namespace cmkf::property
