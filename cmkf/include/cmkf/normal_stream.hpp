#pragma once
/// @file normal_stream.hpp
/// NormalStream: a batched, bit-exact replica of cmkf::RandomStream::normal() (random.hpp): the
/// same Philox4x64-10 words, the same Marsaglia polar pairs and the same deterministic log,
/// produced a few hundred at a time so that the work vectorises and pipelines instead of
/// running one dependent chain per draw. Any sequence of normal() calls returns exactly the
/// values that the same sequence of RandomStream::normal() calls returns (tested for millions
/// of draws); the simulators' speed depends on it (the one-at-a-time stream costs ~37 ns per
/// normal). For streams that only ever give normals (the truth simulators); a stream that
/// mixes uniform() and normal() stays a RandomStream.
#include <Random123/philox.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "cmkf/error.hpp"
#include "cmkf/random.hpp"

namespace cmkf {

namespace detail {

/// Bit casts (std::bit_cast is C++20 but kept explicit for older standard libraries).
inline double as_double(std::uint64_t b) {
  double d = 0.0;
  std::memcpy(&d, &b, sizeof d);
  return d;
}
inline std::uint64_t as_bits(double d) {
  std::uint64_t b = 0;
  std::memcpy(&b, &d, sizeof b);
  return b;
}

/// Exact conversion of an integer below 2^52 to double through the bits of 2^52 + x (what
/// static_cast<double> gives, but expressible in SSE2/AVX2 vector code).
inline double small_to_double(std::uint64_t x) {
  constexpr std::uint64_t kTwo52Bits = 0x4330000000000000ULL;
  return as_double(kTwo52Bits | x) - 4503599627370496.0;
}

/// static_cast<double>(w >> 11), exactly (the value is below 2^53, so both halves are exact and
/// so is their sum).
inline double top53_to_double(std::uint64_t w) {
  const std::uint64_t x = w >> 11;
  return small_to_double(x >> 32) * 4294967296.0 + small_to_double(x & 0xffffffffULL);
}

/// Exact replica of cmkf::det::log (det_math.cpp) for x in (0, 2): the same IEEE operations in
/// the same order, with frexp done on the bits so that a loop over it vectorises. Called with
/// the polar method's s, which is never subnormal (s >= 2^-106); for the rejected candidates
/// (s >= 1 or s == 0) the value is finite and unused.
inline double polar_log(double x) {
  std::uint64_t bits = as_bits(x);
  // frexp: x = m 2^e, m in [0.5, 1): m keeps the mantissa with the biased exponent 1022; e is
  // the biased exponent minus 1022 (held as a double, exactly).
  const double biased = small_to_double((bits >> 52) & 0x7ffULL);
  bits = (bits & 0x800fffffffffffffULL) | (std::uint64_t{1022} << 52);
  double m = as_double(bits);
  const bool small = m < 0.70710678118654752440;
  m = small ? m * 2.0 : m;
  const double dk = biased - (small ? 1023.0 : 1022.0);
  constexpr double kLn2Hi = 6.93147180369123816490e-01;
  constexpr double kLn2Lo = 1.90821492927058770002e-10;
  const double f = m - 1.0;
  const double s = f / (2.0 + f);
  const double s2 = s * s;
  double p = 2.0 / 23.0;
  p = p * s2 + 2.0 / 21.0;
  p = p * s2 + 2.0 / 19.0;
  p = p * s2 + 2.0 / 17.0;
  p = p * s2 + 2.0 / 15.0;
  p = p * s2 + 2.0 / 13.0;
  p = p * s2 + 2.0 / 11.0;
  p = p * s2 + 2.0 / 9.0;
  p = p * s2 + 2.0 / 7.0;
  p = p * s2 + 2.0 / 5.0;
  p = p * s2 + 2.0 / 3.0;
  const double hfsq = 0.5 * f * f;
  const double R = s2 * p;
  return dk * kLn2Hi - ((hfsq - (s * (hfsq + R) + dk * kLn2Lo)) - f);
}

/// The vector part of a refill: candidate pairs from 2 kPairs words, their polar factor
/// g = sqrt(-2 log(s) / s), the two normals (v1 g, v2 g) each would give and whether it is
/// accepted, so that what is left to do in order is a copy per candidate. Compiled for AVX2 as well
/// as the baseline where the compiler supports function multi-versioning: the same IEEE operations
/// either way (no FMA contraction, the library is built with -ffp-contract=off), hence the same
/// bits.
template <int kPairs>
struct PolarCandidates {
  std::array<double, kPairs> v1, v2, g;
  std::array<double, 2 * kPairs> normals;      ///< (v1 g, v2 g) of candidate c at 2c, 2c + 1
  std::array<std::uint64_t, kPairs> accepted;  ///< 1 where s is in (0, 1), else 0
};

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__)
#define CMKF_MULTIVERSION __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define CMKF_MULTIVERSION
#endif

}  // namespace detail

class NormalStream {
 public:
  /// Blocks of four words generated per refill: 64 blocks give 128 candidate pairs, about 100
  /// accepted, about 200 normals.
  static constexpr int kBlocks = 64;
  /// Room for what take(16) can leave (15) and a refill in which every candidate is accepted
  /// (4 kBlocks normals; the copy of the last pair then ends at 15 + 4 kBlocks).
  static constexpr int kMaxTake = 16;
  static constexpr int kCapacity = 4 * kBlocks + kMaxTake;

  explicit NormalStream(const StreamKey& key) {
    key_[0] = key.seed;
    key_[1] = key.run;
    ctr_[0] = key.stream;
    ctr_[1] = 0;
    ctr_[2] = 0;
    ctr_[3] = 0;
  }

  /// The next normal: what RandomStream::normal() gives at the same position of the stream.
  double normal() {
    if (pos_ == len_) refill();
    return buf_[static_cast<std::size_t>(pos_++)];
  }

  /// Pointer to the next four normals (consumed).
  const double* take4() { return take(4); }
  /// Pointer to the next n normals (consumed). Precondition: 0 <= n <= kMaxTake.
  const double* take(int n) {
    CMKF_ENSURE(n >= 0 && n <= kMaxTake, "NormalStream::take({}): at most {} normals at a time", n,
                kMaxTake);
    if (len_ - pos_ < n) refill();
    const double* p = buf_.data() + pos_;
    pos_ += n;
    return p;
  }

 private:
  void refill() {
    // Keep what is left, then append the normals of the next kBlocks blocks.
    const int left = len_ - pos_;
    for (int i = 0; i < left; ++i)
      buf_[static_cast<std::size_t>(i)] = buf_[static_cast<std::size_t>(pos_ + i)];
    pos_ = 0;
    len_ = left;
    using Philox = r123::Philox4x64;
    Philox philox;
    std::array<std::uint64_t, 4 * kBlocks> words;
    for (int b = 0; b < kBlocks; ++b) {
      const Philox::ctr_type out = philox(ctr_, key_);
      ctr_[1] += 1;
      for (int i = 0; i < 4; ++i) words[static_cast<std::size_t>(4 * b + i)] = out[i];
    }
    // Candidate pairs (v1, v2) from consecutive words, as RandomStream::uniform() makes them,
    // then the accepted ones (s in (0, 1)) in order: every candidate's pair is copied, and
    // only an accepted one advances the end (no branch to mispredict).
    polar_candidates(words.data(), cand_);
    int n = 0;
    for (int c = 0; c < 2 * kBlocks; ++c) {
      const auto i = static_cast<std::size_t>(c);
      std::memcpy(buf_.data() + len_ + 2 * n, cand_.normals.data() + 2 * i, 2 * sizeof(double));
      n += static_cast<int>(cand_.accepted[i]);
    }
    len_ += 2 * n;
  }

  // The lambdas below return 32-byte GCC vectors; compiled for the baseline, GCC notes that
  // such a return passes differently under AVX (-Wpsabi, off in the project's targets: see
  // cmake/CmkfTargets.cmake). They are local and inlined, never an interface.
  CMKF_MULTIVERSION static void polar_candidates(const std::uint64_t* words,
                                                 detail::PolarCandidates<2 * kBlocks>& out) {
    // The scalar steps of top53_to_double and polar_log, written with GCC/Clang vector types so
    // that they vectorise for certain (four lanes; two SSE2 operations each on the baseline).
    using v4d = double __attribute__((vector_size(32)));
    using v4u = std::uint64_t __attribute__((vector_size(32)));
    using v4i = std::int64_t __attribute__((vector_size(32)));
    const auto to_d = [](v4u u) {
      v4d d;
      std::memcpy(&d, &u, sizeof d);
      return d;
    };
    const auto to_u = [](v4d d) {
      v4u u;
      std::memcpy(&u, &d, sizeof u);
      return u;
    };
    const v4u two52 = {0x4330000000000000ULL, 0x4330000000000000ULL, 0x4330000000000000ULL,
                       0x4330000000000000ULL};
    const auto small_to_d = [&](v4u x) { return to_d(two52 | x) - 4503599627370496.0; };
    constexpr double kScale = 1.0 / 9007199254740992.0;  // 2^-53
    constexpr double kLn2Hi = 6.93147180369123816490e-01;
    constexpr double kLn2Lo = 1.90821492927058770002e-10;
    for (int c = 0; c < 2 * kBlocks; c += 4) {
      const auto i = static_cast<std::size_t>(c);
      v4u wa, wb;
      for (int l = 0; l < 4; ++l) {
        wa[l] = words[2 * (i + static_cast<std::size_t>(l))] >> 11;
        wb[l] = words[2 * (i + static_cast<std::size_t>(l)) + 1] >> 11;
      }
      const v4d da = small_to_d(wa >> 32) * 4294967296.0 + small_to_d(wa & 0xffffffffULL);
      const v4d db = small_to_d(wb >> 32) * 4294967296.0 + small_to_d(wb & 0xffffffffULL);
      const v4d a = 2.0 * ((da + 0.5) * kScale) - 1.0;
      const v4d b = 2.0 * ((db + 0.5) * kScale) - 1.0;
      const v4d ss = a * a + b * b;
      // polar_log(ss), lane-wise.
      v4u bits = to_u(ss);
      const v4d biased = small_to_d((bits >> 52) & 0x7ffULL);
      bits = (bits & 0x800fffffffffffffULL) | (std::uint64_t{1022} << 52);
      v4d m = to_d(bits);
      const v4i small = m < 0.70710678118654752440;
      m = small ? m * 2.0 : m;
      const v4d one = {1.0, 1.0, 1.0, 1.0};
      const v4d zero = {0.0, 0.0, 0.0, 0.0};
      const v4d dk = biased - (1022.0 + (small ? one : zero));
      const v4d f = m - 1.0;
      const v4d sv = f / (2.0 + f);
      const v4d s2 = sv * sv;
      v4d p = zero + 2.0 / 23.0;
      p = p * s2 + 2.0 / 21.0;
      p = p * s2 + 2.0 / 19.0;
      p = p * s2 + 2.0 / 17.0;
      p = p * s2 + 2.0 / 15.0;
      p = p * s2 + 2.0 / 13.0;
      p = p * s2 + 2.0 / 11.0;
      p = p * s2 + 2.0 / 9.0;
      p = p * s2 + 2.0 / 7.0;
      p = p * s2 + 2.0 / 5.0;
      p = p * s2 + 2.0 / 3.0;
      const v4d hfsq = 0.5 * f * f;
      const v4d R = s2 * p;
      const v4d lg = dk * kLn2Hi - ((hfsq - (sv * (hfsq + R) + dk * kLn2Lo)) - f);
      const v4d g = -2.0 * lg / ss;
      std::memcpy(out.v1.data() + i, &a, sizeof a);
      std::memcpy(out.v2.data() + i, &b, sizeof b);
      const v4u accepted = static_cast<v4u>((ss < 1.0) & (ss != 0.0)) & 1;
      std::memcpy(out.accepted.data() + i, &accepted, sizeof accepted);
      std::memcpy(out.g.data() + i, &g, sizeof g);
    }
    // Correctly rounded in vector and scalar form alike (vectorises with -fno-math-errno).
    for (auto& g : out.g) g = std::sqrt(g);
    for (std::size_t c = 0; c < out.g.size(); ++c) {
      out.normals[2 * c] = out.v1[c] * out.g[c];
      out.normals[2 * c + 1] = out.v2[c] * out.g[c];
    }
  }

  detail::PolarCandidates<2 * kBlocks> cand_{};
  r123::Philox4x64::key_type key_{};
  r123::Philox4x64::ctr_type ctr_{};
  std::array<double, kCapacity> buf_{};
  int pos_ = 0;
  int len_ = 0;
};

}  // namespace cmkf
