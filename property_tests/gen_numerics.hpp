#pragma once
/// @file gen_numerics.hpp
/// Property-suite generators, part 3: the seed model's parameters over their whole range,
/// floating-point batches for the det:: accuracy checks and data sets cut into shards for
/// the streaming statistics.
#include "gen_systems.hpp"

namespace cmkf::property {

// =============================================================================================
// Seed-model parameters
// =============================================================================================

/// Sample time and bias time constant over the whole physically meaningful range: dt from
/// 0.1 ms to 100 s (log-uniform), tau from 0.1 s to 10^6 s, with tau raised to dt / 700 when
/// needed so that det::exp(-dt / tau) stays in its documented range |x| <= 700.
struct SeedTiming {
  double dt = 0.1;
  double tau = 3600.0;
};

inline void showValue(const SeedTiming& t, std::ostream& os) {
  os << std::setprecision(17) << "SeedTiming{dt = " << t.dt << ", tau = " << t.tau << "}";
}

inline rc::Gen<SeedTiming> seed_timing() {
  return rc::gen::exec([] {
    SeedTiming t;
    t.dt = *log_uniform(1e-4, 100.0);
    t.tau = std::max(*log_uniform(0.1, 1e6), t.dt / 700.0);
    return t;
  });
}

/// Filter parameters of the seed model, every one drawn over a wide range.
struct SeedCase {
  seed::FilterParameters p;
  VectorX theta;  ///< (S_vx, S_vy)
};

inline void showValue(const SeedCase& c, std::ostream& os) {
  os << std::setprecision(17) << "SeedCase{dt = " << c.p.dt << ", tau = (" << c.p.tau[0] << ", "
     << c.p.tau[1] << "), sigma_ss = (" << c.p.sigma_ss[0] << ", " << c.p.sigma_ss[1]
     << "), R_diag = (" << c.p.R_diag[0] << ", " << c.p.R_diag[1] << ", " << c.p.R_diag[2] << ", "
     << c.p.R_diag[3] << "), qa_form = " << (c.p.qa_form == seed::QaForm::Note ? "Note" : "Paper")
     << ", theta = " << format_matrix(c.theta) << "}";
}

inline rc::Gen<SeedCase> seed_case() {
  return rc::gen::exec([] {
    SeedCase c;
    const SeedTiming t0 = *seed_timing();
    c.p.dt = t0.dt;
    c.p.tau[0] = t0.tau;
    c.p.tau[1] = std::max(*log_uniform(0.1, 1e6), t0.dt / 700.0);
    for (auto& s : c.p.sigma_ss) s = *log_uniform(1e-5, 1e-1);
    for (auto& r : c.p.R_diag) r = *log_uniform(1e-10, 1e-2);
    c.p.qa_form = *rc::gen::element(seed::QaForm::Note, seed::QaForm::Paper);
    c.theta = VectorX(2);
    c.theta << *log_uniform(1e-9, 1e-3), *log_uniform(1e-9, 1e-3);
    return c;
  });
}

// =============================================================================================
// Floating-point inputs (det:: accuracy) and data sets (streaming statistics)
// =============================================================================================

struct UlpBatch {
  std::vector<double> x;
};

inline void showValue(const UlpBatch& b, std::ostream& os) {
  os << "UlpBatch{" << std::setprecision(17);
  for (double v : b.x)
    os << " " << v << " (0x" << std::hex << std::bit_cast<std::uint64_t>(v) << std::dec << ")";
  os << " }";
}

/// A batch of 1 to 1000 inputs (RapidCheck's container length scales with the size, here fixed
/// at 1000; the element generators fix their own). A case costs ~0.1 ms, and violations that
/// occur once in 10^4 or 10^5 inputs (a reduction error adding to the polynomial's) are then
/// found within the CI's case count. The container shrinks, so a counterexample is one input.
inline constexpr int kBatchSize = 1000;

template <typename T>
inline rc::Gen<std::vector<T>> batch_of(rc::Gen<T> g) {
  return rc::gen::suchThat(rc::gen::resize(kBatchSize, rc::gen::container<std::vector<T>>(g)),
                           [](const std::vector<T>& v) { return !v.empty(); });
}

/// Every positive finite double equally likely by bit pattern (all binades, subnormals
/// included).
inline rc::Gen<UlpBatch> positive_doubles() {
  return rc::gen::map(batch_of(rc::gen::resize(
                          kFullSize, rc::gen::inRange<std::uint64_t>(1, 0x7FF0000000000000ULL))),
                      [](const std::vector<std::uint64_t>& bits) {
                        UlpBatch b;
                        for (auto w : bits) b.x.push_back(std::bit_cast<double>(w));
                        return b;
                      });
}

/// x = s 2^-k u with k in [0, 60], u in [0.5, 1]: magnitudes over 18 decades below
/// `scale`, both signs.
inline rc::Gen<UlpBatch> small_doubles(double scale) {
  return rc::gen::map(
      batch_of(rc::gen::pair(uniform_int(0, 60), signed_unit())),
      [scale](const std::vector<std::pair<int, double>>& v) {
        UlpBatch b;
        for (const auto& [k, u] : v)
          b.x.push_back(scale * std::ldexp(0.5 + 0.5 * std::abs(u), -k) * (u < 0 ? -1.0 : 1.0));
        return b;
      });
}

/// Uniform on [-a, a].
inline rc::Gen<UlpBatch> uniform_doubles(double a) {
  return rc::gen::map(batch_of(signed_unit()), [a](const std::vector<double>& v) {
    UlpBatch b;
    for (double u : v) b.x.push_back(a * u);
    return b;
  });
}

/// The doubles nearest to k pi/2 for integers |k| <= kmax, where a reduced argument x - k pi/2
/// is tiny and an inexact range reduction shows at once.
inline rc::Gen<UlpBatch> near_multiples_of_half_pi(int kmax) {
  return rc::gen::map(batch_of(uniform_int(-kmax, kmax)), [](const std::vector<int>& ks) {
    const long double half_pi = 1.5707963267948966192313216916397514L;
    UlpBatch b;
    for (int k : ks) b.x.push_back(static_cast<double>(static_cast<long double>(k) * half_pi));
    return b;
  });
}

/// A data set x_i = offset + spread u_i, u_i in [-1, 1], cut into consecutive shards (some
/// possibly empty). The offset is up to 1e6 spreads away from zero: the regime where a naive
/// sum of squares cancels catastrophically and Welford must not.
struct ShardedData {
  std::vector<double> x;
  std::vector<std::size_t> cuts;  ///< shard boundaries, 0 = cuts.front() <= ... <= x.size()
};

inline void showValue(const ShardedData& d, std::ostream& os) {
  os << "ShardedData{n = " << d.x.size() << ", cuts = (";
  for (std::size_t i = 0; i < d.cuts.size(); ++i) os << (i ? ", " : "") << d.cuts[i];
  os << "), x = [" << std::setprecision(17);
  for (std::size_t i = 0; i < d.x.size(); ++i) os << (i ? ", " : "") << d.x[i];
  os << "]}";
}

inline rc::Gen<ShardedData> sharded_data() {
  return rc::gen::exec([] {
    ShardedData d;
    const int n = *uniform_int(1, 300);
    const double spread = *log_uniform(1e-6, 1e6);
    const double offset = spread * *signed_unit() * *log_uniform(1.0, 1e6);
    for (int i = 0; i < n; ++i) d.x.push_back(offset + spread * *signed_unit());
    const int shards = *uniform_int(1, 8);
    d.cuts.push_back(0);
    for (int s = 1; s < shards; ++s) d.cuts.push_back(static_cast<std::size_t>(*uniform_int(0, n)));
    d.cuts.push_back(static_cast<std::size_t>(n));
    std::sort(d.cuts.begin(), d.cuts.end());
    return d;
  });
}

}  // namespace cmkf::property
