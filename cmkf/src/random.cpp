#include "cmkf/random.hpp"

#include <Random123/philox.h>

#include <cmath>

#include "cmkf/det_math.hpp"

namespace cmkf {

RandomStream::RandomStream(const StreamKey& key)
    : key_{key.seed, key.run}, ctr_{key.stream, 0, 0, 0} {}

namespace detail {

void philox_blocks(std::array<std::uint64_t, 4>& ctr, const std::array<std::uint64_t, 2>& key,
                   std::uint64_t* out, int blocks) {
  using Philox = r123::Philox4x64;
  Philox philox;
  const Philox::key_type k = {{key[0], key[1]}};
  Philox::ctr_type c = {{ctr[0], ctr[1], ctr[2], ctr[3]}};
  for (int b = 0; b < blocks; ++b) {
    const Philox::ctr_type w = philox(c, k);
    c[1] += 1;  // next block of this stream
    for (int i = 0; i < 4; ++i) out[4 * b + i] = w[static_cast<std::size_t>(i)];
  }
  ctr[1] = c[1];
}

}  // namespace detail

void RandomStream::refill() {
  detail::philox_blocks(ctr_, key_, block_.data(), 1);
  next_index_ = 0;
}

std::uint64_t RandomStream::next_u64() {
  if (next_index_ == 4) refill();
  ++words_;
  return block_[static_cast<std::size_t>(next_index_++)];
}

double RandomStream::uniform() {
  constexpr double kScale = 1.0 / 9007199254740992.0;  // 2^-53
  return (static_cast<double>(next_u64() >> 11) + 0.5) * kScale;
}

double RandomStream::normal() {
  if (has_cached_) {
    has_cached_ = false;
    return cached_normal_;
  }
  // Marsaglia polar method: (v1, v2) uniform on the unit disc; accepted with probability pi/4.
  double v1 = 0.0, v2 = 0.0, s = 0.0;
  do {
    v1 = 2.0 * uniform() - 1.0;
    v2 = 2.0 * uniform() - 1.0;
    s = v1 * v1 + v2 * v2;
  } while (s >= 1.0 || s == 0.0);
  // sqrt is correctly rounded by IEEE 754, det::log is platform-independent.
  const double f = std::sqrt(-2.0 * det::log(s) / s);
  cached_normal_ = v2 * f;
  has_cached_ = true;
  return v1 * f;
}

}  // namespace cmkf
