// NormalStream's refill (normal_stream.hpp): Philox words, then the polar method's candidates
// computed four lanes at a time. Kept out of the header so that the multi-versioned vector code
// is compiled once, not in every unit that draws normals.
#include "cmkf/normal_stream.hpp"

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>

namespace cmkf {

namespace {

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

// The lambdas below return 32-byte GCC vectors; compiled for the baseline, GCC notes that
// such a return passes differently under AVX (-Wpsabi, off in the project's targets: see
// cmake/CmkfTargets.cmake). They are local and inlined, never an interface.
CMKF_MULTIVERSION void polar_candidates(const std::uint64_t* words,
                                        PolarCandidates<2 * NormalStream::kBlocks>& out) {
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
  for (int c = 0; c < 2 * NormalStream::kBlocks; c += 4) {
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
    const v4d lg = det::detail::log_reduced(m - 1.0, dk);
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

}  // namespace

void NormalStream::refill() {
  // Keep what is left, then append the normals of the next kBlocks blocks.
  const int left = len_ - pos_;
  for (int i = 0; i < left; ++i)
    buf_[static_cast<std::size_t>(i)] = buf_[static_cast<std::size_t>(pos_ + i)];
  pos_ = 0;
  len_ = left;
  std::array<std::uint64_t, 4 * kBlocks> words;
  detail::philox_blocks(ctr_, key_, words.data(), kBlocks);
  // Candidate pairs (v1, v2) from consecutive words, as RandomStream::uniform() makes them,
  // then the accepted ones (s in (0, 1)) in order: every candidate's pair is copied, and
  // only an accepted one advances the end (no branch to mispredict).
  PolarCandidates<2 * NormalStream::kBlocks> cand;
  polar_candidates(words.data(), cand);
  int n = 0;
  for (int c = 0; c < 2 * kBlocks; ++c) {
    const auto i = static_cast<std::size_t>(c);
    std::memcpy(buf_.data() + len_ + 2 * n, cand.normals.data() + 2 * i, 2 * sizeof(double));
    n += static_cast<int>(cand.accepted[i]);
  }
  len_ += 2 * n;
}

}  // namespace cmkf
