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
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "cmkf/det_math.hpp"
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
  return det::detail::log_reduced(m - 1.0, dk);
}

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

  explicit NormalStream(const StreamKey& key)
      : key_{key.seed, key.run}, ctr_{key.stream, 0, 0, 0} {}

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
  /// Keeps what is left of the buffer and appends the normals of the next kBlocks blocks
  /// (normal_stream.cpp: the vector work is compiled once, for each instruction set).
  void refill();

  std::array<std::uint64_t, 2> key_{};  ///< Philox4x64 key {seed, run}
  std::array<std::uint64_t, 4> ctr_{};  ///< Philox4x64 counter {stream, block, 0, 0}
  std::array<double, kCapacity> buf_{};
  int pos_ = 0;
  int len_ = 0;
};

}  // namespace cmkf
