#include "cmkf/simulator.hpp"

#include <cmath>
#include <numbers>

#include "cmkf/det_math.hpp"
#include "cmkf/seed_model.hpp"

namespace cmkf::seed {

void validate(const TruthParameters& p) {
  // The parameters the truth shares with the filter have the filter's preconditions.
  validate(FilterParameters{.dt = p.dt, .tau = p.tau, .sigma_ss = p.sigma_ss, .R_diag = p.R_diag});
  for (std::size_t i = 0; i < 2; ++i)
    CMKF_ENSURE(std::isfinite(p.S_v[i]) && p.S_v[i] >= 0.0, "S_v[{}] must be >= 0, got {}", i,
                p.S_v[i]);
  CMKF_ENSURE(std::isfinite(p.profile.radius) && p.profile.radius >= 0.0,
              "profile radius must be >= 0, got {}", p.profile.radius);
  CMKF_ENSURE(std::isfinite(p.profile.period) && p.profile.period > 0.0,
              "profile period must be positive, got {}", p.profile.period);
  CMKF_ENSURE(p.fix_delay >= 0 && p.fix_delay <= 1000,
              "fix delay must be in [0, 1000] steps, got {}", p.fix_delay);
}

TruthSimulator::TruthSimulator(const TruthParameters& p, std::uint64_t seed, std::uint64_t run)
    : p_(p), rng_{NormalStream({seed, run, 0}), NormalStream({seed, run, 1})} {
  validate(p);
  omega_ = 2.0 * std::numbers::pi / p.profile.period;
  for (std::size_t a = 0; a < 2; ++a) {
    phi_[a] = det::exp(-p.dt / p.tau[a]);
    sd_w_[a] = std::sqrt(bias_noise_variance(p.dt, p.tau[a], p.sigma_ss[a]));
    sd_nu_[a] = std::sqrt(p.S_v[a] * p.dt);
    sd_r_[a] = std::sqrt(p.R_diag[2 * a]);
    sd_v_[a] = std::sqrt(p.R_diag[2 * a + 1]);
  }
  const double R = p.profile.radius;
  x_ << R, 0.0, 0.0, 0.0, R * omega_, 0.0;
  for (std::size_t a = 0; a < 2; ++a)
    x_(3 * static_cast<int>(a) + 2) = p.sigma_ss[a] * rng_[a].normal();
  draw_fix();
}

void TruthSimulator::draw_fix() {
  Vector<4> z;
  for (std::size_t a = 0; a < 2; ++a) {
    const int s = 3 * static_cast<int>(a), m = 2 * static_cast<int>(a);
    z(m) = x_(s) + sd_r_[a] * rng_[a].normal();
    z(m + 1) = x_(s + 1) + sd_v_[a] * rng_[a].normal();
  }
  if (p_.fix_delay == 0) {
    z_ = z;
    return;
  }
  // Delay line: the reported fix is the one drawn fix_delay steps ago (z_0 until then).
  const auto len = static_cast<std::size_t>(p_.fix_delay) + 1;
  if (delay_line_.empty()) delay_line_.assign(len, z);
  delay_line_[static_cast<std::size_t>(k_) % len] = z;
  const std::int64_t src = std::max<std::int64_t>(0, k_ - p_.fix_delay);
  z_ = delay_line_[static_cast<std::size_t>(src) % len];
}

double TruthSimulator::vrw_sample(std::size_t axis) {
  NormalStream& r = rng_[axis];
  if (p_.vrw_shape == NoiseShape::Gaussian) return r.normal();
  // Student-t, 4 dof: g / sqrt(V / 4) with V ~ chi2(4); variance 4 / (4 - 2) = 2.
  const double g = r.normal();
  double v = 0.0;
  for (int i = 0; i < 4; ++i) {
    const double n = r.normal();
    v += n * n;
  }
  return g / std::sqrt(v / 4.0) / std::sqrt(2.0);
}

Vector<2> TruthSimulator::acceleration() const {
  // Phase from the step count, reduced to one revolution before the trigonometry so that it
  // stays accurate for arbitrarily long runs.
  const double turns = time() / p_.profile.period;
  const double phase = 2.0 * std::numbers::pi * (turns - std::floor(turns));
  double s = 0.0, c = 0.0;
  det::sincos(phase, s, c);
  const double a = -p_.profile.radius * omega_ * omega_;
  return Vector<2>(a * c, a * s);
}

Vector<2> TruthSimulator::advance() {
  const Vector<2> acc = acceleration();
  const double T = p_.dt;
  Vector<2> u;
  for (std::size_t a = 0; a < 2; ++a) {
    const int s = 3 * static_cast<int>(a);
    const auto ai = static_cast<int>(a);
    const double nu = sd_nu_[a] * vrw_sample(a);
    const double w = sd_w_[a] * rng_[a].normal();
    u(ai) = T * acc(ai) + T * x_(s + 2) + nu;
    x_(s) += T * x_(s + 1) + 0.5 * T * T * acc(ai);
    x_(s + 1) += T * acc(ai);
    x_(s + 2) = phi_[a] * x_(s + 2) + w;
  }
  ++k_;
  draw_fix();
  return u;
}

}  // namespace cmkf::seed
