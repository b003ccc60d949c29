#include "cmkf/simulator.hpp"

#include <cmath>
#include <numbers>

#include "cmkf/det_math.hpp"
#include "cmkf/seed_model.hpp"

namespace cmkf::seed {

void validate(const TruthParameters& p) {
  FilterParameters f;
  f.dt = p.dt;
  f.tau = p.tau;
  f.sigma_ss = p.sigma_ss;
  f.R_diag = p.R_diag;
  validate(f);
  for (std::size_t i = 0; i < 2; ++i)
    CMKF_ENSURE(std::isfinite(p.S_v[i]) && p.S_v[i] >= 0.0, "S_v[{}] must be >= 0, got {}", i,
                p.S_v[i]);
  CMKF_ENSURE(std::isfinite(p.profile.radius) && p.profile.radius >= 0.0,
              "profile radius must be >= 0, got {}", p.profile.radius);
  CMKF_ENSURE(std::isfinite(p.profile.period) && p.profile.period > 0.0,
              "profile period must be positive, got {}", p.profile.period);
}

TruthSimulator::TruthSimulator(const TruthParameters& p, std::uint64_t seed, std::uint64_t run)
    : p_(p), rng_{RandomStream({seed, run, 0}), RandomStream({seed, run, 1})} {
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
  for (std::size_t a = 0; a < 2; ++a) {
    const int s = 3 * static_cast<int>(a), m = 2 * static_cast<int>(a);
    z_(m) = x_(s) + sd_r_[a] * rng_[a].normal();
    z_(m + 1) = x_(s + 1) + sd_v_[a] * rng_[a].normal();
  }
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
    const double nu = sd_nu_[a] * rng_[a].normal();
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
