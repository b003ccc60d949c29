#pragma once
// The campaign's fast path for the seed scenario: truth, filter and estimator of both axes in
// the two lanes of one SIMD vector (lane 0 = x axis, lane 1 = y axis).
//
// Why it is exact: the two axes are decoupled (the note, section 1): every matrix of the 6-state
// model is block diagonal, the filter covariance stays block diagonal (exact zeros), and the
// lag-0 least-squares problem of the seed estimator separates into one 9-row problem per axis
// because the design columns of the two axes have disjoint supports. So each axis is a 3-state
// filter with its own 3-state covariance-matching estimator; only the seed's admissibility rule
// is joint (the pair of S_v in force changes only when both raw values are positive), and it is
// applied jointly here. seed_kernel_test checks NEES, NIS, estimates, covariances and S_v
// against cmkf::AdaptiveKalmanFilter<6, 4, 2> to rounding.
//
// The truth is cmkf::seed::TruthSimulator's, bit for bit (same streams, same operations in the
// same order; the normals come from NormalStream): `cmkf simulate --seed S --run r`
// reproduces run r of a campaign with seed S. The filter reads only the fixes and the IMU.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "cmkf/format/campaign_format.hpp"
#include "cmkf/montecarlo/scenario.hpp"
#include "cmkf/normal_stream.hpp"
#include "seed_estimators.hpp"

namespace cmkf::mc::detail {

/// Two doubles, lane 0 the x axis and lane 1 the y axis (GCC/Clang vector extension: each
/// operation is the IEEE operation per lane, exactly as scalar code would do it).
using d2 = double __attribute__((vector_size(16)));

inline d2 splat(double a) { return d2{a, a}; }
inline d2 lanes(double x, double y) { return d2{x, y}; }
inline d2 vsqrt(d2 a) {
#if defined(__SSE2__)
  return _mm_sqrt_pd(a);
#else
  return d2{std::sqrt(a[0]), std::sqrt(a[1])};
#endif
}

/// What one step of one run gives the accumulators. Values are after the measurement update
/// and the estimator update of step k.
struct StepView {
  std::int64_t k = 0;
  d2 x_r{}, x_v{}, x_b{};     ///< true state at t_k
  d2 xh_r{}, xh_v{}, xh_b{};  ///< filter estimate
  d2 e_r{}, e_v{}, e_b{};     ///< estimate minus truth
  d2 p_rr{}, p_vv{}, p_bb{};  ///< posterior variances (diagonal of P)
  d2 nc_r{}, nc_v{}, nc_b{};  ///< per-component NEES e_s^2 / P_ss
  d2 nees{};                  ///< per-axis NEES (3 dof each); the 6-state NEES is the sum
  d2 nis{};                   ///< per-axis NIS (2 dof each); k >= 1
  d2 w_r{}, w_v{};            ///< normalised innovation L^-1 nu (S = L L^T); k >= 1
  d2 theta{};                 ///< S_v in force after step k (used from t_k to t_{k+1})
  d2 raw{};                   ///< latest raw estimate (NaN before the first sample)
  d2 u{};                     ///< IMU delta-v u_{k-1} over [t_{k-1}, t_k); k >= 1
  d2 acc{};                   ///< true acceleration a_{k-1} held over that interval; k >= 1
  std::int64_t inadmissible_steps = 0;  ///< raw pairs refused by the joint rule so far
};

/// The seed scenario's campaign layout: states r_x v_x b_x r_y v_y b_y (StepView's lanes, axis
/// by axis), fixes r_x v_x r_y v_y, parameters S_v_x S_v_y, raw extras acc_err_x acc_err_y.
io::CampaignLayout seed_layout();

/// The seed scenario as campaign.json describes it (io::ModelMatrices at the base rate):
/// `filter` is seed::make_model(s.filter_parameters()) with theta = S_v0; `truth` is the same
/// form with the truth's tau, sigma_ss and R_diag and the physical Q_a (QaForm::Note), theta =
/// the true S_v (the model the verification's predictions use; the truth simulator's own
/// transition differs from the filter's by the bias feed-forward, seed eqs. (6) and (17)).
void seed_model_matrices(const Scenario& s, io::ModelMatrices& truth,
                         io::ModelMatrices& filter);

/// Which estimator of S_v drives the filter (filter.estimator).
enum class KernelEstimator {
  Fixed,  ///< "fixed": S_v0 held
  Seed,   ///< "seed": the seed's covariance matching, written out in the lanes below
  /// Every other name: the library's estimator (seed_estimators.hpp: "ml", "gls", "als",
  /// "sage_husa"), called per step with both axes' data.
  Library,
};

class SeedKernel {
 public:
  /// @throws cmkf::Error if the configuration makes no valid model (validated parameters that
  ///         are still unusable, e.g. an unidentifiable estimator).
  explicit SeedKernel(const Scenario& s);

  std::int64_t steps() const { return K_; }
  double dt() const { return T_; }
  bool adaptive() const { return estimator_ != KernelEstimator::Fixed; }

  /// Runs one campaign run; calls sink(view) for k = 0 .. steps(), in order.
  template <class Sink>
  void run(std::uint64_t seed, std::uint64_t run, Sink& sink) const {
    switch (estimator_) {
      case KernelEstimator::Fixed:
        run_impl<KernelEstimator::Fixed>(seed, run, sink);
        break;
      case KernelEstimator::Seed:
        run_impl<KernelEstimator::Seed>(seed, run, sink);
        break;
      case KernelEstimator::Library:
        run_impl<KernelEstimator::Library>(seed, run, sink);
        break;
    }
  }

 private:
  template <KernelEstimator kEstimator, class Sink>
  void run_impl(std::uint64_t seed, std::uint64_t run, Sink& sink) const;

  std::int64_t K_ = 0;
  double T_ = 0.0;
  KernelEstimator estimator_ = KernelEstimator::Seed;
  /// Library: the estimator as constructed (models and options validated, its setup computed
  /// once); each run starts a copy of it.
  std::optional<SeedEstimators> library_prototype_;
  // Truth (TruthSimulator's constants; T and (0.5 T) T shared by both axes).
  double hTT_ = 0.0;
  d2 t_phi_{}, t_sd_w_{}, t_sd_nu_{}, t_sd_r_{}, t_sd_v_{}, t_sigma_{}, t_r0_{}, t_v0_{};
  std::vector<d2> acc_;   ///< a_k of the table profile, k = 0 .. K-1 (the same for every run)
  bool student_ = false;  ///< Student-t (4 dof) VRW samples: five normals each (a fault)
  int fix_delay_ = 0;     ///< reported fix at t_k is the one drawn at t_{k - delay} (a fault)
  // Filter: F = [1 fT f02; 0 1 f12; 0 0 phi], B = [b0; b1; 0], Q = Q0 + theta Phi.
  d2 f_T_{}, f_02_{}, f_12_{}, f_phi_{}, f_b0_{}, f_b1_{};
  d2 q_00_{}, q_01_{}, q_11_{}, q_bb_{};  ///< Phi entries and Q0(2,2)
  d2 R_r_{}, R_v_{}, P0_bb_{};
  d2 theta0_{};
  // Estimator: xbar_{k-1} = Pa z_{k-1} + Pb z_k - W u_{k-1}; Z = xbar_{k-1} - F xbar_{k-2} -
  // B u_{k-2}; raw = (g . vech S) / n - offset.
  d2 pa_[3][2]{}, pb_[3][2]{}, wu_[3]{}, eF_[3][3]{}, eB_[3]{}, g_[6]{}, offset_{};
};

template <KernelEstimator kEstimator, class Sink>
void SeedKernel::run_impl(std::uint64_t seed, std::uint64_t run, Sink& sink) const {
  NormalStream nx({seed, run, 0}), ny({seed, run, 1});
  const d2 T = splat(T_);
  const d2 hTT = splat(hTT_);
  // Truth at k = 0 (TruthSimulator's constructor: b_0, then the fix noise r, v per axis).
  d2 b = t_sigma_ * lanes(nx.normal(), ny.normal());
  d2 r = t_r0_, v = t_v0_;
  d2 zr = r + t_sd_r_ * lanes(nx.normal(), ny.normal());
  d2 zv = v + t_sd_v_ * lanes(nx.normal(), ny.normal());
  // Fault injection, as TruthSimulator::draw_fix: a delay line of the drawn fixes.
  const auto delay_len = static_cast<std::size_t>(fix_delay_) + 1;
  std::vector<d2> line_r, line_v;
  if (fix_delay_ > 0) {
    line_r.assign(delay_len, zr);
    line_v.assign(delay_len, zv);
  }
  const int per_step = student_ ? 8 : 4;
  // Filter initialised from the first fix (seed::initial_state_from_fix).
  d2 xr = zr, xv = zv, xb = splat(0.0);
  d2 p00 = R_r_, p01 = splat(0.0), p02 = splat(0.0), p11 = R_v_, p12 = splat(0.0), p22 = P0_bb_;
  // Estimator.
  d2 theta = theta0_;
  // The covariance-matching estimate is undefined before its first sample; "fixed" has its
  // value; a library estimator says what it has after start().
  d2 raw = kEstimator == KernelEstimator::Seed ? splat(std::numeric_limits<double>::quiet_NaN())
                                               : theta0_;
  // Library: one estimator per run, started from the first fix like the filter.
  std::optional<SeedEstimators> library;
  SeedEstimator* est = nullptr;
  if constexpr (kEstimator == KernelEstimator::Library) {
    library.emplace(*library_prototype_);
    est = &as_seed_estimator(*library);
    est->start(Vector<4>(zr[0], zv[0], zr[1], zv[1]));
    const NoiseEstimate& e = est->estimate();
    theta = lanes(e.theta(0), e.theta(1));
    raw = lanes(e.theta_latest(0), e.theta_latest(1));
  }
  d2 zr_prev = zr, zv_prev = zv, u_prev = splat(0.0);
  d2 xbp0 = splat(0.0), xbp1 = splat(0.0), xbp2 = splat(0.0);
  d2 s00 = splat(0.0), s01 = splat(0.0), s02 = splat(0.0), s11 = splat(0.0), s12 = splat(0.0),
     s22 = splat(0.0);
  double samples = 0.0;
  std::int64_t inadmissible = 0;

  StepView view;
  const auto emit = [&](std::int64_t k) {
    view.k = k;
    view.x_r = r;
    view.x_v = v;
    view.x_b = b;
    view.xh_r = xr;
    view.xh_v = xv;
    view.xh_b = xb;
    view.e_r = xr - r;
    view.e_v = xv - v;
    view.e_b = xb - b;
    view.p_rr = p00;
    view.p_vv = p11;
    view.p_bb = p22;
    // NEES e^T P^-1 e through P = L D L^T (no square roots).
    const d2 id0 = 1.0 / p00;
    const d2 l10 = p01 * id0, l20 = p02 * id0;
    const d2 d1 = p11 - l10 * p01;
    const d2 t12 = p12 - l20 * p01;
    const d2 id1 = 1.0 / d1;
    const d2 l21 = t12 * id1;
    const d2 dd2 = p22 - l20 * p02 - l21 * t12;
    const d2 y0 = view.e_r;
    const d2 y1 = view.e_v - l10 * y0;
    const d2 y2 = view.e_b - l20 * y0 - l21 * y1;
    view.nees = y0 * y0 * id0 + y1 * y1 * id1 + y2 * y2 / dd2;
    // Reciprocals: multiplications are cheaper than divisions on this path (rounding only).
    view.nc_r = view.e_r * view.e_r * id0;
    view.nc_v = view.e_v * view.e_v * (1.0 / p11);
    view.nc_b = view.e_b * view.e_b * (1.0 / p22);
    view.theta = theta;
    view.raw = raw;
    view.inadmissible_steps = inadmissible;
    sink(view);
  };
  emit(0);

  for (std::int64_t k = 1; k <= K_; ++k) {
    // --- truth, t_{k-1} -> t_k (TruthSimulator::advance: nu, w, then the fix noise) -------
    const d2 acc = acc_[static_cast<std::size_t>(k - 1)];
    const double* nxp = nx.take(per_step);
    const double* nyp = ny.take(per_step);
    d2 vrw = lanes(nxp[0], nyp[0]);
    if (student_) {
      // TruthSimulator::vrw_sample: g / sqrt(V / 4) / sqrt(2), V the sum of four squares.
      d2 chi = splat(0.0);
      for (int i = 1; i <= 4; ++i) {
        const d2 n = lanes(nxp[i], nyp[i]);
        chi = chi + n * n;
      }
      vrw = vrw / vsqrt(chi / 4.0) / std::sqrt(2.0);
      nxp += 4;
      nyp += 4;
    }
    const d2 u = (T * acc + T * b) + t_sd_nu_ * vrw;
    r = r + (T * v + hTT * acc);
    v = v + T * acc;
    b = t_phi_ * b + t_sd_w_ * lanes(nxp[1], nyp[1]);
    zr = r + t_sd_r_ * lanes(nxp[2], nyp[2]);
    zv = v + t_sd_v_ * lanes(nxp[3], nyp[3]);
    if (fix_delay_ > 0) {
      line_r[static_cast<std::size_t>(k) % delay_len] = zr;
      line_v[static_cast<std::size_t>(k) % delay_len] = zv;
      const auto src = static_cast<std::size_t>(std::max<std::int64_t>(0, k - fix_delay_));
      zr = line_r[src % delay_len];
      zv = line_v[src % delay_len];
    }

    // --- filter prediction with the S_v in force (data up to z_{k-1}) -------------------
    xr = xr + f_T_ * xv + f_02_ * xb + f_b0_ * u;
    xv = xv + f_12_ * xb + f_b1_ * u;
    xb = f_phi_ * xb;
    {
      // P^- = F P F^T + Q0 + theta Phi, written out for F's pattern (upper triangle).
      const d2 a00 = p00 + f_T_ * p01 + f_02_ * p02;
      const d2 a01 = p01 + f_T_ * p11 + f_02_ * p12;
      const d2 a02 = p02 + f_T_ * p12 + f_02_ * p22;
      const d2 a11 = p11 + f_12_ * p12;
      const d2 a12 = p12 + f_12_ * p22;
      const d2 a22 = f_phi_ * p22;
      p00 = a00 + f_T_ * a01 + f_02_ * a02 + theta * q_00_;
      p01 = a01 + f_12_ * a02 + theta * q_01_;
      p02 = f_phi_ * a02;
      p11 = a11 + f_12_ * a12 + theta * q_11_;
      p12 = f_phi_ * a12;
      p22 = f_phi_ * a22 + q_bb_;
    }

    // --- measurement update with z_k (Joseph form, seed eq. 27) -------------------------
    const d2 S00 = p00 + R_r_, S01 = p01, S11 = p11 + R_v_;
    const d2 nu_r = zr - xr, nu_v = zv - xv;
    const d2 il00 = 1.0 / vsqrt(S00);
    const d2 l10 = S01 * il00;
    const d2 il11 = 1.0 / vsqrt(S11 - l10 * l10);
    const d2 w_r = nu_r * il00;
    const d2 w_v = (nu_v - l10 * w_r) * il11;
    const d2 idet = 1.0 / (S00 * S11 - S01 * S01);
    const d2 k00 = (p00 * S11 - p01 * S01) * idet, k01 = (p01 * S00 - p00 * S01) * idet;
    const d2 k10 = (p01 * S11 - p11 * S01) * idet, k11 = (p11 * S00 - p01 * S01) * idet;
    const d2 k20 = (p02 * S11 - p12 * S01) * idet, k21 = (p12 * S00 - p02 * S01) * idet;
    xr = xr + k00 * nu_r + k01 * nu_v;
    xv = xv + k10 * nu_r + k11 * nu_v;
    xb = xb + k20 * nu_r + k21 * nu_v;
    {
      // (I - KH) P (I - KH)^T + K R K^T with M = I - KH = [1-k00 -k01 0; -k10 1-k11 0;
      // -k20 -k21 1].
      const d2 m00 = 1.0 - k00, m01 = -k01, m10 = -k10, m11 = 1.0 - k11, m20 = -k20, m21 = -k21;
      const d2 b00 = m00 * p00 + m01 * p01, b01 = m00 * p01 + m01 * p11,
               b02 = m00 * p02 + m01 * p12;
      const d2 b10 = m10 * p00 + m11 * p01, b11 = m10 * p01 + m11 * p11,
               b12 = m10 * p02 + m11 * p12;
      const d2 b20 = m20 * p00 + m21 * p01 + p02, b21 = m20 * p01 + m21 * p11 + p12,
               b22 = m20 * p02 + m21 * p12 + p22;
      const d2 rk00 = R_r_ * k00, rk01 = R_v_ * k01, rk10 = R_r_ * k10, rk11 = R_v_ * k11;
      p00 = b00 * m00 + b01 * m01 + (rk00 * k00 + rk01 * k01);
      p01 = b00 * m10 + b01 * m11 + (rk00 * k10 + rk01 * k11);
      p02 = b00 * m20 + b01 * m21 + b02 + (rk00 * k20 + rk01 * k21);
      p11 = b10 * m10 + b11 * m11 + (rk10 * k10 + rk11 * k11);
      p12 = b10 * m20 + b11 * m21 + b12 + (rk10 * k20 + rk11 * k21);
      p22 = b20 * m20 + b21 * m21 + b22 + (R_r_ * k20 * k20 + R_v_ * k21 * k21);
    }
    view.nis = w_r * w_r + w_v * w_v;
    view.w_r = w_r;
    view.w_v = w_v;
    view.u = u;
    view.acc = acc;

    // --- estimator update with (u_{k-1}, z_k) ---------------------------------------------
    if constexpr (kEstimator == KernelEstimator::Library) {
      est->update(Vector<2>(u[0], u[1]), Vector<4>(zr[0], zv[0], zr[1], zv[1]));
      const NoiseEstimate& e = est->estimate();
      theta = lanes(e.theta(0), e.theta(1));
      raw = lanes(e.theta_latest(0), e.theta_latest(1));
      inadmissible = e.inadmissible_steps;
    }
    if constexpr (kEstimator == KernelEstimator::Seed) {
      const d2 xb0 =
          pa_[0][0] * zr_prev + pa_[0][1] * zv_prev + pb_[0][0] * zr + pb_[0][1] * zv - wu_[0] * u;
      const d2 xb1 =
          pa_[1][0] * zr_prev + pa_[1][1] * zv_prev + pb_[1][0] * zr + pb_[1][1] * zv - wu_[1] * u;
      const d2 xb2 =
          pa_[2][0] * zr_prev + pa_[2][1] * zv_prev + pb_[2][0] * zr + pb_[2][1] * zv - wu_[2] * u;
      if (k >= 2) {
        const d2 Z0 =
            xb0 - (eF_[0][0] * xbp0 + eF_[0][1] * xbp1 + eF_[0][2] * xbp2) - eB_[0] * u_prev;
        const d2 Z1 =
            xb1 - (eF_[1][0] * xbp0 + eF_[1][1] * xbp1 + eF_[1][2] * xbp2) - eB_[1] * u_prev;
        const d2 Z2 =
            xb2 - (eF_[2][0] * xbp0 + eF_[2][1] * xbp1 + eF_[2][2] * xbp2) - eB_[2] * u_prev;
        s00 = s00 + Z0 * Z0;
        s01 = s01 + Z0 * Z1;
        s02 = s02 + Z0 * Z2;
        s11 = s11 + Z1 * Z1;
        s12 = s12 + Z1 * Z2;
        s22 = s22 + Z2 * Z2;
        samples += 1.0;
        const d2 inv_n = splat(1.0 / samples);
        raw = (g_[0] * s00 + g_[1] * s01 + g_[2] * s02 + g_[3] * s11 + g_[4] * s12 + g_[5] * s22) *
                  inv_n -
              offset_;
        // The seed's rule, jointly: the pair is used only when both values are positive.
        if (raw[0] > 0.0 && raw[1] > 0.0) {
          theta = raw;
        } else {
          ++inadmissible;
        }
      }
      xbp0 = xb0;
      xbp1 = xb1;
      xbp2 = xb2;
      zr_prev = zr;
      zv_prev = zv;
      u_prev = u;
    }
    emit(k);
  }
}

}  // namespace cmkf::mc::detail
