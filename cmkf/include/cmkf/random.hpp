#pragma once
/// @file random.hpp
/// Counter-based random numbers (Random123 Philox4x64-10) keyed by (seed, run index), and the
/// project's own normal sampler. A stream is a pure function of (seed, run, stream id): results
/// are bit-identical across threads, shards, machines and compilers, and any run can be
/// regenerated alone. No global or time-seeded state exists anywhere in the library.
#include <array>
#include <cstdint>

namespace cmkf {

/// Identifies one independent random stream: (campaign seed, run index, sub-stream).
struct StreamKey {
  std::uint64_t seed = 0;
  std::uint64_t run = 0;
  std::uint64_t stream = 0;  ///< e.g. one per axis or per noise source
};

/// Sequential view of a Philox4x64-10 stream: block b of stream s is philox(key={seed,run},
/// ctr={s, b, 0, 0}); each block yields four 64-bit words, consumed in order.
class RandomStream {
 public:
  explicit RandomStream(const StreamKey& key);

  /// Next raw 64-bit word.
  std::uint64_t next_u64();
  /// Uniform on the open interval (0, 1), 53-bit resolution: ((w >> 11) + 0.5) 2^-53.
  double uniform();
  /// Standard normal by Marsaglia's polar method with the project's deterministic log
  /// (cmkf::det::log): pairs are generated and the second value cached.
  double normal();

  /// Number of 64-bit words consumed so far (diagnostic; deterministic).
  std::uint64_t words_used() const { return words_; }

 private:
  void refill();

  // Philox4x64's key, counter and current block, held as plain words so that this header does
  // not need Random123's (random.cpp converts).
  std::array<std::uint64_t, 2> key_{};
  std::array<std::uint64_t, 4> ctr_{};
  std::array<std::uint64_t, 4> block_{};
  int next_index_ = 4;
  std::uint64_t words_ = 0;
  double cached_normal_ = 0.0;
  bool has_cached_ = false;
};

namespace detail {
/// Philox4x64-10 of (ctr, key) for `blocks` consecutive counters: block b is
/// philox(ctr + b e_1, key), written to out[4 b .. 4 b + 3]; ctr[1] advances by `blocks`.
void philox_blocks(std::array<std::uint64_t, 4>& ctr, const std::array<std::uint64_t, 2>& key,
                   std::uint64_t* out, int blocks);
}  // namespace detail

}  // namespace cmkf
