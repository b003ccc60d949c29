#pragma once
/// @file simulator.hpp
/// Truth simulator of the seed scenario: an accelerometer on a table revolving about its centre
/// (no angular velocity of the sensor), exponentially correlated bias, velocity random walk on
/// the delta-v output, white position/velocity fix noise.
///
/// Per axis, step k -> k+1 (sample time T), with the acceleration a_k of the profile at t_k held
/// over the step (paper eq. (6)):
///     r_{k+1} = r_k + T v_k + T^2/2 a_k,  v_{k+1} = v_k + T a_k,  b_{k+1} = phi b_k + w_k,
///     u_k = T a_k + T b_k + nu_k  (delta-v over [t_k, t_k + T), paper eq. (12)),
///     z_k = [r_k; v_k] + eta_k,
/// w_k ~ N(0, (1 - phi^2) sigma_ss^2), nu_k ~ N(0, S_v T), eta_k ~ N(0, diag(R_r, R_v)),
/// b_0 ~ N(0, sigma_ss^2) (stationary). Profile: r(0) = (radius, 0), v(0) = (0, radius w),
/// a(t) = -radius w^2 (cos wt, sin wt), w = 2 pi / period.
///
/// Randomness: axis a draws from stream (seed, run, a), in the order b_0, eta_0 (r, v), then per
/// step nu_k, w_k, eta_{k+1} (r, v). Each axis is reproducible on its own. A Student-t VRW
/// sample uses five normals (t = g / sqrt(chi2_4 / 4), scaled by 1/sqrt(2) to unit variance).
/// The normals are RandomStream::normal()'s, drawn in batches (NormalStream, the same bits).
#include <array>
#include <cstdint>
#include <vector>

#include "cmkf/normal_stream.hpp"
#include "cmkf/random.hpp"
#include "cmkf/types.hpp"

namespace cmkf::seed {

struct TableProfile {
  double radius = 0.5;   ///< m (the reference recording's value)
  double period = 20.0;  ///< s per revolution
};

/// Shape of the velocity-random-walk samples (always with variance S_v T).
enum class NoiseShape {
  Gaussian,   ///< the model's assumption
  StudentT4,  ///< heavy-tailed: Student-t with 4 dof scaled to the same variance (a fault)
};

struct TruthParameters {
  double dt = 0.1;
  std::array<double, 2> S_v{1e-6, 1e-6};       ///< VRW PSD, m^2/s^3
  std::array<double, 2> sigma_ss{1e-3, 1e-3};  ///< m/s^2
  std::array<double, 2> tau{3600.0, 3600.0};   ///< s
  std::array<double, 4> R_diag{1e-8, 1e-6, 1e-8, 1e-6};
  TableProfile profile;
  NoiseShape vrw_shape = NoiseShape::Gaussian;
  /// Fault injection: the fix reported at t_k is the one of t_{k - fix_delay} (held at z_0
  /// while k < fix_delay). 0 = no delay.
  int fix_delay = 0;
};

/// @pre as for FilterParameters, plus S_v >= 0, radius >= 0, period > 0. @throws cmkf::Error.
void validate(const TruthParameters& p);

class TruthSimulator {
 public:
  TruthSimulator(const TruthParameters& p, std::uint64_t seed, std::uint64_t run);

  std::int64_t step() const { return k_; }
  double time() const { return static_cast<double>(k_) * p_.dt; }
  /// True state x_k = [r_x v_x b_x r_y v_y b_y].
  const Vector<6>& state() const { return x_; }
  /// Fix z_k = [r_x v_x r_y v_y] + noise.
  const Vector<4>& fix() const { return z_; }
  /// True acceleration a_k of the profile at t_k.
  Vector<2> acceleration() const;
  /// Draws u_k, advances to k+1 (new state and fix), and returns u_k.
  Vector<2> advance();

 private:
  TruthParameters p_;
  std::array<NormalStream, 2> rng_;
  std::array<double, 2> phi_{};
  std::array<double, 2> sd_w_{}, sd_nu_{}, sd_r_{}, sd_v_{};
  double omega_ = 0.0;
  std::int64_t k_ = 0;
  Vector<6> x_;
  Vector<4> z_;
  std::vector<Vector<4>> delay_line_;  ///< last fix_delay + 1 fixes, ring buffer
  void draw_fix();
  double vrw_sample(std::size_t axis);
};

}  // namespace cmkf::seed
