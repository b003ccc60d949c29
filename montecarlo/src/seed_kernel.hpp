#pragma once
// The campaign's fast path for the seed scenario: truth, filter and estimator of both axes in
// the two lanes of one SIMD vector (lane 0 = x axis, lane 1 = y axis), and of W runs at once in
// 2 W lanes (lanes 2j, 2j + 1 = run j's axes; docs/architecture.md, "SIMD across runs").
//
// Why it is exact: the two axes are decoupled (docs/math.md, "The seed model and the Q_a
// correction"): every matrix of the 6-state model is block diagonal, the filter covariance stays
// block diagonal (exact zeros), and the lag-0 least-squares problem of the seed estimator separates
// into one 9-row problem per axis because the design columns of the two axes have disjoint
// supports. So each axis is a 3-state filter with its own 3-state covariance-matching estimator;
// only the seed's admissibility rule is joint (the pair of S_v in force changes only when both raw
// values are positive), and it is applied jointly here. seed_kernel_test checks NEES, NIS,
// estimates, covariances and S_v against cmkf::AdaptiveKalmanFilter<6, 4, 2> to rounding.
//
// Why a batch of runs gives the same bits as one run at a time: every lane does the IEEE
// operations of the one-run code in the same order (the same template, W = 1 being the
// one-run path), runs never mix (each has its own normal streams, estimator and admissibility
// decision), and nothing is contracted into FMA (-ffp-contract=off) whatever instruction set
// the batch is compiled for. seed_kernel_test compares batch and single runs bit for bit.
//
// The truth is cmkf::seed::TruthSimulator's, bit for bit (same streams, same operations in the
// same order; the normals come from NormalStream): `cmkf simulate --seed S --run r`
// reproduces run r of a campaign with seed S. The filter reads only the fixes and the IMU.
#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <optional>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "cmkf/det_math.hpp"
#include "cmkf/format/campaign_format.hpp"
#include "cmkf/montecarlo/campaign.hpp"
#include "cmkf/montecarlo/scenario.hpp"
#include "cmkf/normal_stream.hpp"
#include "seed_estimators.hpp"

namespace cmkf::mc::detail {

/// Two doubles, lane 0 the x axis and lane 1 the y axis (GCC/Clang vector extension: each
/// operation is the IEEE operation per lane, exactly as scalar code would do it).
using d2 = double __attribute__((vector_size(16)));

/// Runs per batch the kernel is instantiated for (1: one run at a time).
inline constexpr int kMaxBatchRuns = 4;

/// W runs' axes: lanes 2j (x) and 2j + 1 (y) are run j's; W = 1 is d2. (Specialised one by
/// one: GCC drops a vector_size that depends on a template parameter in an alias.)
template <int W>
struct BatchVector;
template <>
struct BatchVector<1> {
  using type = d2;
};
template <>
struct BatchVector<2> {
  using type = double __attribute__((vector_size(32)));
};
template <>
struct BatchVector<4> {
  using type = double __attribute__((vector_size(64)));
};
template <int W>
using dbatch = typename BatchVector<W>::type;

inline d2 splat(double a) { return d2{a, a}; }
inline d2 lanes(double x, double y) { return d2{x, y}; }
inline d2 vsqrt(d2 a) {
#if defined(__SSE2__)
  return _mm_sqrt_pd(a);
#else
  return d2{std::sqrt(a[0]), std::sqrt(a[1])};
#endif
}

/// `a` in every lane.
template <int W>
inline dbatch<W> bsplat(double a) {
  dbatch<W> v;
  for (int l = 0; l < 2 * W; ++l) v[l] = a;
  return v;
}
/// The per-axis pair `a` repeated for each run.
template <int W>
inline dbatch<W> brep(d2 a) {
  dbatch<W> v;
  for (int j = 0; j < W; ++j) {
    v[2 * j] = a[0];
    v[2 * j + 1] = a[1];
  }
  return v;
}
/// Run j's pair of lanes.
template <int W>
inline d2 bpick(dbatch<W> v, int j) {
  if constexpr (W == 1) {
    return v;
  } else {
    return d2{v[2 * j], v[2 * j + 1]};
  }
}
/// Lane-wise square root (correctly rounded, like std::sqrt).
template <int W>
inline dbatch<W> bsqrt(dbatch<W> a) {
  if constexpr (W == 1) {
    return vsqrt(a);
  } else {
    for (int l = 0; l < 2 * W; ++l) a[l] = __builtin_sqrt(a[l]);
    return a;
  }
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
/// transition differs from the filter's by the bias feed-forward, paper eqs. (6) and (17)).
void seed_model_matrices(const Scenario& s, io::ModelMatrices& truth, io::ModelMatrices& filter);

/// Which estimator of S_v drives the filter (filter.estimator).
enum class KernelEstimator {
  Fixed,  ///< "fixed": S_v0 held
  Cm,     ///< "cm": the seed's covariance matching, written out in the lanes below
  /// "ml": the library's per-axis maximum likelihood (seed::MlAxisEstimator) in the lanes: its
  /// step (ml_axis_step.hpp) in vector arithmetic, its Gauss-Newton update per lane.
  Ml,
  /// Every other name: the library's estimator (seed_estimators.hpp: "gls", "als",
  /// "sage_husa", "vb"), called per step with both axes' data.
  Library,
};

/// Where an estimator the lanes can run ("ml") runs: in the lanes, or (the reference the
/// lanes are tested against) as the library's object called per run.
enum class EstimatorPath { Lanes, Library };

class SeedKernel {
 public:
  /// @throws cmkf::Error if the configuration makes no valid model (validated parameters that
  ///         are still unusable, e.g. an unidentifiable estimator).
  explicit SeedKernel(const Scenario& s, EstimatorPath path = EstimatorPath::Lanes);

  std::int64_t steps() const { return K_; }
  double dt() const { return T_; }
  bool adaptive() const { return estimator_ != KernelEstimator::Fixed; }
  /// Whether the estimator runs in the lanes ("fixed", "cm", "ml"), not as the library's
  /// object per run.
  bool vectorised() const { return estimator_ != KernelEstimator::Library; }

  /// Runs one campaign run; calls sink(view) for k = 0 .. steps(), in order. Looks at `stop`
  /// (may be null) every kStopPollSteps steps: false if it was set (the run is abandoned).
  template <class Sink>
  bool run(std::uint64_t seed, std::uint64_t run, Sink& sink,
           const std::atomic<bool>* stop = nullptr) const {
    Sink* sinks[1] = {&sink};
    return run_batch<1>(seed, run, sinks, stop);
  }

  /// Runs first_run .. first_run + W - 1 in lock-step; for each k = 0 .. steps() in order,
  /// calls sinks[j](view) for j = 0 .. W - 1 in order with run first_run + j's view. Each run's
  /// views are bit-identical to run()'s. `stop` as for run().
  template <int W, class Sink>
  bool run_batch(std::uint64_t seed, std::uint64_t first_run, Sink* const* sinks,
                 const std::atomic<bool>* stop = nullptr) const {
    static_assert(W >= 1 && W <= kMaxBatchRuns && (W & (W - 1)) == 0);
    switch (estimator_) {
      case KernelEstimator::Fixed:
        return run_impl<KernelEstimator::Fixed, W>(seed, first_run, sinks, stop);
      case KernelEstimator::Cm:
        return run_impl<KernelEstimator::Cm, W>(seed, first_run, sinks, stop);
      case KernelEstimator::Ml:
        return run_impl<KernelEstimator::Ml, W>(seed, first_run, sinks, stop);
      case KernelEstimator::Library:
        return run_impl<KernelEstimator::Library, W>(seed, first_run, sinks, stop);
    }
    return true;
  }

 private:
  template <KernelEstimator kEstimator, int W, class Sink>
  bool run_impl(std::uint64_t seed, std::uint64_t first_run, Sink* const* sinks,
                const std::atomic<bool>* stop) const;
  /// Library: a copy of the prototype in `slot`, not started. Out of line, so that the batch
  /// kernels compiled for wider vectors (seed_recorder.cpp) do not inline the estimators.
  SeedEstimator* new_estimator(std::optional<SeedEstimators>& slot) const;

  std::int64_t K_ = 0;
  double T_ = 0.0;
  KernelEstimator estimator_ = KernelEstimator::Cm;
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
  // Ml: what the library's estimator as constructed holds, per axis (lane 0 x, lane 1 y):
  // constants, P0, bounds and starting scalars; its options are the same for both axes.
  seed::MlAxisModel<d2> ml_model_;
  d2 ml_p0_[6]{};
  std::array<seed::MlAxisBounds, 2> ml_bounds_{};
  std::array<seed::MlAxisScalars, 2> ml_start_{};
  MlEstimatorOptions ml_options_;
};

template <KernelEstimator kEstimator, int W, class Sink>
bool SeedKernel::run_impl(std::uint64_t seed, std::uint64_t first_run, Sink* const* sinks,
                          const std::atomic<bool>* stop) const {
  using V = dbatch<W>;
  // Run j draws from its own two streams, exactly as a run on its own does.
  std::array<std::optional<NormalStream>, W> nx, ny;
  for (int j = 0; j < W; ++j) {
    nx[j].emplace(StreamKey{seed, first_run + static_cast<std::uint64_t>(j), 0});
    ny[j].emplace(StreamKey{seed, first_run + static_cast<std::uint64_t>(j), 1});
  }
  const auto draw = [&]() {
    V n;
    for (int j = 0; j < W; ++j) {
      n[2 * j] = nx[j]->normal();
      n[2 * j + 1] = ny[j]->normal();
    }
    return n;
  };
  const V T = bsplat<W>(T_);
  const V hTT = bsplat<W>(hTT_);
  const V zero = bsplat<W>(0.0);
  // Constants, repeated for each run.
  const V t_phi = brep<W>(t_phi_), t_sd_w = brep<W>(t_sd_w_), t_sd_nu = brep<W>(t_sd_nu_),
          t_sd_r = brep<W>(t_sd_r_), t_sd_v = brep<W>(t_sd_v_);
  const V f_T = brep<W>(f_T_), f_02 = brep<W>(f_02_), f_12 = brep<W>(f_12_),
          f_phi = brep<W>(f_phi_), f_b0 = brep<W>(f_b0_), f_b1 = brep<W>(f_b1_);
  const V q_00 = brep<W>(q_00_), q_01 = brep<W>(q_01_), q_11 = brep<W>(q_11_),
          q_bb = brep<W>(q_bb_), R_r = brep<W>(R_r_), R_v = brep<W>(R_v_);
  V pa[3][2], pb[3][2], wu[3], eF[3][3], eB[3], g[6];
  for (int i = 0; i < 3; ++i) {
    for (int c = 0; c < 2; ++c) {
      pa[i][c] = brep<W>(pa_[i][c]);
      pb[i][c] = brep<W>(pb_[i][c]);
    }
    wu[i] = brep<W>(wu_[i]);
    for (int c = 0; c < 3; ++c) eF[i][c] = brep<W>(eF_[i][c]);
    eB[i] = brep<W>(eB_[i]);
  }
  for (int i = 0; i < 6; ++i) g[i] = brep<W>(g_[i]);
  const V offset = brep<W>(offset_);
  // Truth at k = 0 (TruthSimulator's constructor: b_0, then the fix noise r, v per axis).
  V b = brep<W>(t_sigma_) * draw();
  V r = brep<W>(t_r0_), v = brep<W>(t_v0_);
  V zr = r + t_sd_r * draw();
  V zv = v + t_sd_v * draw();
  // Fault injection, as TruthSimulator::draw_fix: a delay line of the drawn fixes. Kept as
  // plain doubles (copied in and out): heap storage of a 64-byte vector type is not
  // guaranteed its alignment in every instruction-set build of this code.
  const auto delay_len = static_cast<std::size_t>(fix_delay_) + 1;
  std::vector<double> line_r, line_v;
  const auto store = [](std::vector<double>& line, std::size_t i, const V& x) {
    std::memcpy(line.data() + i * (2 * W), &x, sizeof x);
  };
  const auto load = [](const std::vector<double>& line, std::size_t i) {
    V x;
    std::memcpy(&x, line.data() + i * (2 * W), sizeof x);
    return x;
  };
  if (fix_delay_ > 0) {
    line_r.resize(delay_len * 2 * W);
    line_v.resize(delay_len * 2 * W);
    for (std::size_t i = 0; i < delay_len; ++i) {
      store(line_r, i, zr);
      store(line_v, i, zv);
    }
  }
  const int per_step = student_ ? 8 : 4;
  // Filter initialised from the first fix (seed::initial_state_from_fix).
  V xr = zr, xv = zv, xb = zero;
  V p00 = R_r, p01 = zero, p02 = zero, p11 = R_v, p12 = zero, p22 = brep<W>(P0_bb_);
  // Estimator.
  V theta = brep<W>(theta0_);
  // The covariance-matching estimate is undefined before its first sample; "fixed" has its
  // value; a library estimator says what it has after start().
  V raw = kEstimator == KernelEstimator::Cm ? bsplat<W>(std::numeric_limits<double>::quiet_NaN())
                                            : brep<W>(theta0_);
  // Library: one estimator per run, started from the first fix like the filter.
  std::array<std::optional<SeedEstimators>, W> library;
  std::array<SeedEstimator*, W> est{};
  if constexpr (kEstimator == KernelEstimator::Library) {
    for (int j = 0; j < W; ++j) {
      est[j] = new_estimator(library[j]);
      est[j]->start(Vector<4>(zr[2 * j], zv[2 * j], zr[2 * j + 1], zv[2 * j + 1]));
      const NoiseEstimate& e = est[j]->estimate();
      theta[2 * j] = e.theta(0);
      theta[2 * j + 1] = e.theta(1);
      raw[2 * j] = e.theta_latest(0);
      raw[2 * j + 1] = e.theta_latest(1);
    }
  }
  // Ml: the per-axis recursion in the lanes, started from the first fix like the library's
  // (MlAxisEstimator::start: x = [z_r, z_v, 0], P = P0, sensitivities zero), and its scalars
  // per lane. Its own filter runs at its estimate ml_theta; the kernel's at the value in force.
  // Its Gauss-Newton step (GN) runs in the lanes too (seed::ml_gauss_newton_step, the template
  // of seed::ml_gauss_newton): theta, R^u, the forgetting factor and the score per lane, the
  // refused steps counted as doubles (exact far beyond any run's length).
  seed::MlAxisModel<V> mlm;
  seed::MlAxisState<V> mls;
  V ml_p0[6]{};
  seed::MlStepBounds<V> gn_bounds;
  V ml_theta = zero, gn_Ru = zero, gn_forget = zero, gn_score = zero, gn_refused = zero;
  [[maybe_unused]] const auto lanes_exp = [](V x) {
    for (int l = 0; l < 2 * W; ++l) x[l] = det::exp(x[l]);
    return x;
  };
  // The value in force, theta_used = theta exp(c sd(u)) (seed::ml_gauss_newton).
  [[maybe_unused]] const auto ml_in_force = [&] {
    if (ml_options_.conservative_sigmas == 0.0) return ml_theta;
    V used = ml_theta;
    for (int l = 0; l < 2 * W; ++l)
      used[l] = seed::ml_conservative_value(ml_options_.conservative_sigmas, ml_theta[l], gn_Ru[l]);
    return used;
  };
  if constexpr (kEstimator == KernelEstimator::Ml) {
    for (int i = 0; i < 9; ++i) mlm.f[i] = brep<W>(ml_model_.f[i]);
    for (int i = 0; i < 3; ++i) mlm.b[i] = brep<W>(ml_model_.b[i]);
    for (int i = 0; i < 6; ++i) {
      mlm.q0[i] = brep<W>(ml_model_.q0[i]);
      mlm.phi[i] = brep<W>(ml_model_.phi[i]);
      ml_p0[i] = brep<W>(ml_p0_[i]);
    }
    mlm.r00 = brep<W>(ml_model_.r00);
    mlm.r01 = brep<W>(ml_model_.r01);
    mlm.r11 = brep<W>(ml_model_.r11);
    seed::ml_axis_restart<V>(mls, ml_p0, zr, zv);
    for (int l = 0; l < 2 * W; ++l) {
      const auto axis = static_cast<std::size_t>(l % 2);
      const seed::MlAxisScalars& sc = ml_start_[axis];
      ml_theta[l] = sc.theta;
      gn_Ru[l] = sc.Ru;
      gn_forget[l] = sc.forget;
      gn_score[l] = sc.score;
      theta[l] = sc.theta_used;
      raw[l] = sc.theta;
      gn_bounds.lo[l] = ml_bounds_[axis].lo;
      gn_bounds.hi[l] = ml_bounds_[axis].hi;
      gn_bounds.step_lo[l] = ml_bounds_[axis].step_lo;
      gn_bounds.step_hi[l] = ml_bounds_[axis].step_hi;
    }
  }
  V zr_prev = zr, zv_prev = zv, u_prev = zero;
  V xbp0 = zero, xbp1 = zero, xbp2 = zero;
  V s00 = zero, s01 = zero, s02 = zero, s11 = zero, s12 = zero, s22 = zero;
  double samples = 0.0;
  std::array<std::int64_t, W> inadmissible{};
  V nis = zero, w_r = zero, w_v = zero, u = zero, acc = zero;

  StepView view;
  const auto emit = [&](std::int64_t k) {
    const V e_r = xr - r, e_v = xv - v, e_b = xb - b;
    // NEES e^T P^-1 e through P = L D L^T (no square roots).
    const V id0 = 1.0 / p00;
    const V l10 = p01 * id0, l20 = p02 * id0;
    const V d1 = p11 - l10 * p01;
    const V t12 = p12 - l20 * p01;
    const V id1 = 1.0 / d1;
    const V l21 = t12 * id1;
    const V dd2 = p22 - l20 * p02 - l21 * t12;
    const V y0 = e_r;
    const V y1 = e_v - l10 * y0;
    const V y2 = e_b - l20 * y0 - l21 * y1;
    const V nees = y0 * y0 * id0 + y1 * y1 * id1 + y2 * y2 / dd2;
    // Reciprocals: multiplications are cheaper than divisions on this path (rounding only).
    const V nc_r = e_r * e_r * id0;
    const V nc_v = e_v * e_v * (1.0 / p11);
    const V nc_b = e_b * e_b * (1.0 / p22);
    view.k = k;
    for (int j = 0; j < W; ++j) {
      view.x_r = bpick<W>(r, j);
      view.x_v = bpick<W>(v, j);
      view.x_b = bpick<W>(b, j);
      view.xh_r = bpick<W>(xr, j);
      view.xh_v = bpick<W>(xv, j);
      view.xh_b = bpick<W>(xb, j);
      view.e_r = bpick<W>(e_r, j);
      view.e_v = bpick<W>(e_v, j);
      view.e_b = bpick<W>(e_b, j);
      view.p_rr = bpick<W>(p00, j);
      view.p_vv = bpick<W>(p11, j);
      view.p_bb = bpick<W>(p22, j);
      view.nc_r = bpick<W>(nc_r, j);
      view.nc_v = bpick<W>(nc_v, j);
      view.nc_b = bpick<W>(nc_b, j);
      view.nees = bpick<W>(nees, j);
      view.nis = bpick<W>(nis, j);
      view.w_r = bpick<W>(w_r, j);
      view.w_v = bpick<W>(w_v, j);
      view.theta = bpick<W>(theta, j);
      view.raw = bpick<W>(raw, j);
      view.u = bpick<W>(u, j);
      view.acc = bpick<W>(acc, j);
      view.inadmissible_steps = inadmissible[static_cast<std::size_t>(j)];
      (*sinks[j])(view);
    }
  };
  emit(0);

  static_assert((kStopPollSteps & (kStopPollSteps - 1)) == 0);
  for (std::int64_t k = 1; k <= K_; ++k) {
    // A stop (CampaignOptions::stop) abandons the run: its chunk is discarded, not written.
    if ((k & (kStopPollSteps - 1)) == 0 && stop != nullptr && stop->load(std::memory_order_relaxed))
      return false;
    // --- truth, t_{k-1} -> t_k (TruthSimulator::advance: nu, w, then the fix noise) -------
    acc = brep<W>(acc_[static_cast<std::size_t>(k - 1)]);
    std::array<const double*, W> nxp, nyp;
    for (int j = 0; j < W; ++j) {
      nxp[j] = nx[j]->take(per_step);
      nyp[j] = ny[j]->take(per_step);
    }
    const auto at = [&](int i) {
      V n;
      for (int j = 0; j < W; ++j) {
        n[2 * j] = nxp[j][i];
        n[2 * j + 1] = nyp[j][i];
      }
      return n;
    };
    V vrw = at(0);
    int next = 1;
    if (student_) {
      // TruthSimulator::vrw_sample: g / sqrt(V / 4) / sqrt(2), V the sum of four squares.
      V chi = zero;
      for (int i = 1; i <= 4; ++i) {
        const V n = at(i);
        chi = chi + n * n;
      }
      vrw = vrw / bsqrt<W>(chi / 4.0) / std::sqrt(2.0);
      next = 5;
    }
    u = (T * acc + T * b) + t_sd_nu * vrw;
    r = r + (T * v + hTT * acc);
    v = v + T * acc;
    b = t_phi * b + t_sd_w * at(next);
    zr = r + t_sd_r * at(next + 1);
    zv = v + t_sd_v * at(next + 2);
    if (fix_delay_ > 0) {
      store(line_r, static_cast<std::size_t>(k) % delay_len, zr);
      store(line_v, static_cast<std::size_t>(k) % delay_len, zv);
      const auto src = static_cast<std::size_t>(std::max<std::int64_t>(0, k - fix_delay_));
      zr = load(line_r, src % delay_len);
      zv = load(line_v, src % delay_len);
    }

    // --- filter prediction with the S_v in force (data up to z_{k-1}) -------------------
    xr = xr + f_T * xv + f_02 * xb + f_b0 * u;
    xv = xv + f_12 * xb + f_b1 * u;
    xb = f_phi * xb;
    {
      // P^- = F P F^T + Q0 + theta Phi, written out for F's pattern (upper triangle).
      const V a00 = p00 + f_T * p01 + f_02 * p02;
      const V a01 = p01 + f_T * p11 + f_02 * p12;
      const V a02 = p02 + f_T * p12 + f_02 * p22;
      const V a11 = p11 + f_12 * p12;
      const V a12 = p12 + f_12 * p22;
      const V a22 = f_phi * p22;
      p00 = a00 + f_T * a01 + f_02 * a02 + theta * q_00;
      p01 = a01 + f_12 * a02 + theta * q_01;
      p02 = f_phi * a02;
      p11 = a11 + f_12 * a12 + theta * q_11;
      p12 = f_phi * a12;
      p22 = f_phi * a22 + q_bb;
    }

    // --- measurement update with z_k (Joseph form, paper eq. 27) -------------------------
    const V S00 = p00 + R_r, S01 = p01, S11 = p11 + R_v;
    const V nu_r = zr - xr, nu_v = zv - xv;
    const V il00 = 1.0 / bsqrt<W>(S00);
    const V l10 = S01 * il00;
    const V il11 = 1.0 / bsqrt<W>(S11 - l10 * l10);
    w_r = nu_r * il00;
    w_v = (nu_v - l10 * w_r) * il11;
    const V idet = 1.0 / (S00 * S11 - S01 * S01);
    const V k00 = (p00 * S11 - p01 * S01) * idet, k01 = (p01 * S00 - p00 * S01) * idet;
    const V k10 = (p01 * S11 - p11 * S01) * idet, k11 = (p11 * S00 - p01 * S01) * idet;
    const V k20 = (p02 * S11 - p12 * S01) * idet, k21 = (p12 * S00 - p02 * S01) * idet;
    xr = xr + k00 * nu_r + k01 * nu_v;
    xv = xv + k10 * nu_r + k11 * nu_v;
    xb = xb + k20 * nu_r + k21 * nu_v;
    {
      // (I - KH) P (I - KH)^T + K R K^T with M = I - KH = [1-k00 -k01 0; -k10 1-k11 0;
      // -k20 -k21 1].
      const V m00 = 1.0 - k00, m01 = -k01, m10 = -k10, m11 = 1.0 - k11, m20 = -k20, m21 = -k21;
      const V b00 = m00 * p00 + m01 * p01, b01 = m00 * p01 + m01 * p11, b02 = m00 * p02 + m01 * p12;
      const V b10 = m10 * p00 + m11 * p01, b11 = m10 * p01 + m11 * p11, b12 = m10 * p02 + m11 * p12;
      const V b20 = m20 * p00 + m21 * p01 + p02, b21 = m20 * p01 + m21 * p11 + p12,
              b22 = m20 * p02 + m21 * p12 + p22;
      const V rk00 = R_r * k00, rk01 = R_v * k01, rk10 = R_r * k10, rk11 = R_v * k11;
      p00 = b00 * m00 + b01 * m01 + (rk00 * k00 + rk01 * k01);
      p01 = b00 * m10 + b01 * m11 + (rk00 * k10 + rk01 * k11);
      p02 = b00 * m20 + b01 * m21 + b02 + (rk00 * k20 + rk01 * k21);
      p11 = b10 * m10 + b11 * m11 + (rk10 * k10 + rk11 * k11);
      p12 = b10 * m20 + b11 * m21 + b12 + (rk10 * k20 + rk11 * k21);
      p22 = b20 * m20 + b21 * m21 + b22 + (R_r * k20 * k20 + R_v * k21 * k21);
    }
    nis = w_r * w_r + w_v * w_v;

    // --- estimator update with (u_{k-1}, z_k) ---------------------------------------------
    if constexpr (kEstimator == KernelEstimator::Library) {
      for (int j = 0; j < W; ++j) {
        est[j]->update(Vector<2>(u[2 * j], u[2 * j + 1]),
                       Vector<4>(zr[2 * j], zv[2 * j], zr[2 * j + 1], zv[2 * j + 1]));
        const NoiseEstimate& e = est[j]->estimate();
        theta[2 * j] = e.theta(0);
        theta[2 * j + 1] = e.theta(1);
        raw[2 * j] = e.theta_latest(0);
        raw[2 * j + 1] = e.theta_latest(1);
        inadmissible[static_cast<std::size_t>(j)] = e.inadmissible_steps;
      }
    }
    if constexpr (kEstimator == KernelEstimator::Ml) {
      const auto step = seed::ml_axis_step<V>(mlm, mls, ml_theta, u, zr, zv);
      const V bad = seed::ml_axis_nonfinite(mls);
      const auto used = seed::ml_gauss_newton_step<V>(
          ml_options_, gn_bounds, step.g, step.J, ml_theta, gn_Ru, gn_forget, gn_score, lanes_exp);
      gn_refused = used ? gn_refused : gn_refused + 1.0;
      theta = ml_in_force();
      raw = ml_theta;
      bool restart = false;
      for (int l = 0; l < 2 * W; ++l) restart = restart || bad[l] != bad[l];
      if (restart) {
        // MlAxisEstimator's restart, in the lanes that overflowed only.
        seed::MlAxisState<V> fresh;
        seed::ml_axis_restart<V>(fresh, ml_p0, zr, zv);
        for (int l = 0; l < 2 * W; ++l) {
          if (bad[l] == bad[l]) continue;
          for (int i = 0; i < 3; ++i) {
            mls.x[i][l] = fresh.x[i][l];
            mls.dx[i][l] = fresh.dx[i][l];
          }
          for (int i = 0; i < 6; ++i) {
            mls.p[i][l] = fresh.p[i][l];
            mls.dp[i][l] = fresh.dp[i][l];
          }
        }
      }
      for (int j = 0; j < W; ++j)
        inadmissible[static_cast<std::size_t>(j)] =
            static_cast<std::int64_t>(gn_refused[2 * j]) +
            static_cast<std::int64_t>(gn_refused[2 * j + 1]);
    }
    if constexpr (kEstimator == KernelEstimator::Cm) {
      const V xb0 =
          pa[0][0] * zr_prev + pa[0][1] * zv_prev + pb[0][0] * zr + pb[0][1] * zv - wu[0] * u;
      const V xb1 =
          pa[1][0] * zr_prev + pa[1][1] * zv_prev + pb[1][0] * zr + pb[1][1] * zv - wu[1] * u;
      const V xb2 =
          pa[2][0] * zr_prev + pa[2][1] * zv_prev + pb[2][0] * zr + pb[2][1] * zv - wu[2] * u;
      if (k >= 2) {
        const V Z0 = xb0 - (eF[0][0] * xbp0 + eF[0][1] * xbp1 + eF[0][2] * xbp2) - eB[0] * u_prev;
        const V Z1 = xb1 - (eF[1][0] * xbp0 + eF[1][1] * xbp1 + eF[1][2] * xbp2) - eB[1] * u_prev;
        const V Z2 = xb2 - (eF[2][0] * xbp0 + eF[2][1] * xbp1 + eF[2][2] * xbp2) - eB[2] * u_prev;
        s00 = s00 + Z0 * Z0;
        s01 = s01 + Z0 * Z1;
        s02 = s02 + Z0 * Z2;
        s11 = s11 + Z1 * Z1;
        s12 = s12 + Z1 * Z2;
        s22 = s22 + Z2 * Z2;
        samples += 1.0;
        const V inv_n = bsplat<W>(1.0 / samples);
        raw =
            (g[0] * s00 + g[1] * s01 + g[2] * s02 + g[3] * s11 + g[4] * s12 + g[5] * s22) * inv_n -
            offset;
        // The seed's rule, jointly per run: the pair is used only when both values are
        // positive.
        for (int j = 0; j < W; ++j) {
          if (raw[2 * j] > 0.0 && raw[2 * j + 1] > 0.0) {
            theta[2 * j] = raw[2 * j];
            theta[2 * j + 1] = raw[2 * j + 1];
          } else {
            ++inadmissible[static_cast<std::size_t>(j)];
          }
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
  return true;
}

}  // namespace cmkf::mc::detail
