#pragma once
/// @file seed_ml_estimator.hpp
/// The maximum-likelihood estimator of ml_estimator.hpp on the seed model (docs/math.md, "The
/// seed model and the Q_a correction"): the generic class started like the seed filter, and the
/// fast per-axis path the campaign's seed kernel runs (one axis, 3 states [r v b], fixes [r v],
/// plain doubles or SIMD lanes through ml_axis_step.hpp), which agrees with the generic class to
/// rounding. Kept apart from the generic header: nothing here applies to another model.
#include <array>
#include <cmath>
#include <cstdint>
#include <string_view>

#include "cmkf/det_math.hpp"
#include "cmkf/ml_axis_step.hpp"
#include "cmkf/ml_estimator.hpp"
#include "cmkf/seed_model.hpp"

namespace cmkf {

namespace seed {

/// The generic estimator on the two-axis seed model, started like the filter
/// (initial_state_from_fix: x_0 = [r v 0] per axis from z_0, P0 = diag(R, sigma_ss^2)).
MlEstimator<kStates, kMeasurements, kInputs> make_ml_estimator(
    const FilterParameters& p, const VectorX& theta0, const MlEstimatorOptions& options = {});

/// The scalar state of the per-axis recursion besides its filter: the estimate, the value in
/// force, the accumulated information in u = log theta, the forgetting factor and counters.
struct MlAxisScalars {
  double theta = 0, theta_used = 0, Ru = 0, forget = 0, score = 0;
  std::int64_t samples = 0, refused = 0, restarts = 0;
};

/// Bounds of the estimate ([lo, hi] around theta0) and of the relative linear step, for one
/// value (MlAxisBounds) or one per lane of a vector type.
template <class T>
struct MlStepBounds {
  T lo{}, hi{}, step_lo{}, step_hi{};
};
using MlAxisBounds = MlStepBounds<double>;

namespace ml_detail {

// std::clamp's definition, (v < lo) ? lo : (hi < v) ? hi : v, for a value or for lanes (a NaN
// v stays NaN, as with std::clamp).
template <class T>
T clamp(const T& v, const T& lo, const T& hi) {
  return v < lo ? lo : (hi < v ? hi : v);
}

}  // namespace ml_detail

/// The arithmetic of (GN) with the trust region in u = log theta, for one value (`double`) or
/// for lanes (a GCC vector type: the campaign's seed kernel): where the step's score `g` and
/// information increment `J` are finite, score += g, Ru = (1 - forget) Ru + theta J theta,
/// forget *= forgetting_rate and, if `adapt`, theta moves by r = theta g / Ru: to
/// clamp(theta (1 + clamp(r, step_lo, step_hi)), lo, hi) (Linear) or to
/// clamp(theta exp(clamp(r, -max_step, max_step)), lo, hi) (Log; `exp` is det::exp applied to
/// each lane). Where g or J is not finite nothing changes. Returns the mask "g and J finite"
/// (a bool for a value). Each lane does the value's operations in the same order, and the
/// build contracts nothing into FMA, so a lane equals the double computation bit for bit.
template <class T, class Exp>
auto ml_gauss_newton_step(const MlEstimatorOptions& o, const MlStepBounds<T>& b, const T& g,
                          const T& J, T& theta, T& Ru, T& forget, T& score, const Exp& exp) {
  // x - x is 0 for a finite x and NaN for an infinite or NaN one.
  const auto used = ((g - g) == (g - g)) & ((J - J) == (J - J));
  score = used ? score + g : score;
  const T lambda = 1.0 - forget;
  forget = used ? forget * o.forgetting_rate : forget;
  const T Ru_next = lambda * Ru + theta * J * theta;
  if (o.adapt) {
    const T r = theta * g / Ru_next;
    T next;
    if (o.step_space == MlStepSpace::Log) {
      const T max_step = T{} + o.max_step;
      next =
          ml_detail::clamp<T>(theta * exp(ml_detail::clamp<T>(r, -max_step, max_step)), b.lo, b.hi);
    } else {
      next = ml_detail::clamp<T>(theta * (1.0 + ml_detail::clamp<T>(r, b.step_lo, b.step_hi)), b.lo,
                                 b.hi);
    }
    theta = used ? next : theta;
  }
  Ru = used ? Ru_next : Ru;
  return used;
}

/// The value in force theta exp(c sd(u)), sd(u) = 1 / sqrt(Ru), for c = conservative_sigmas
/// != 0 (with c = 0 the value in force is theta itself).
inline double ml_conservative_value(double c, double theta, double Ru) {
  return theta * det::exp(c * (1.0 / std::sqrt(Ru)));
}

/// (GN) with the trust region in u = log theta, given a step's score `g` and information
/// increment `J` (ml_axis_step.hpp); counts the sample, refuses non-finite g or J, and sets the
/// value in force theta_used = theta exp(c sd(u)): ml_gauss_newton_step for one value, used by
/// MlAxisEstimator (the campaign's lanes use the same template on vectors).
void ml_gauss_newton(const MlEstimatorOptions& o, const MlAxisBounds& b, double g, double J,
                     MlAxisScalars& s);

/// The fast per-axis path: one axis of the seed model (3 states [r v b], fixes [r v], scalar
/// theta = S_v), plain doubles, the same recursions as MlEstimator<3, 2, 1> ((S1)-(S5), (G),
/// (J), (GN)) written out for H = [I_2 0] (ml_axis_step.hpp); F, B, Q0, Phi, R general. It
/// agrees with the generic class to rounding (ml_estimator_test). The internal filter uses
/// P = P- - K H P- (equal to the Joseph form at the optimal gain).
class MlAxisEstimator {
 public:
  /// @pre model.H() == [I_2 0]; theta0 > 0 finite; P0 symmetric PSD; options valid.
  MlAxisEstimator(const AxisModel& model, double theta0, const Covariance<3>& P0,
                  const MlEstimatorOptions& options = {});
  /// x_0 = [z_r, z_v, 0], P = P0, sensitivities zero.
  void start(double z_r, double z_v);
  /// One step with u_{k-1} (delta-v) and z_k = (z_r, z_v). @pre finite values, started.
  void update(double u_prev, double z_r, double z_v);
  /// An epoch without a fix: the internal filter and its sensitivities only predict ((S1));
  /// score, information and theta unchanged. @pre finite u_prev, started.
  void skip(double u_prev);

  double theta_hat() const { return sc_.theta; }
  /// Value in force: theta_hat exp(c sd(u)).
  double theta() const { return sc_.theta_used; }
  /// sd(u) = 1 / sqrt(R^u_k).
  double sd_log() const { return 1.0 / std::sqrt(sc_.Ru); }
  double information_log() const { return sc_.Ru; }
  double score() const { return sc_.score; }
  double log_likelihood() const { return loglik_; }
  std::int64_t samples() const { return sc_.samples; }
  std::int64_t refused() const { return sc_.refused; }
  std::int64_t restarts() const { return sc_.restarts; }
  Vector<3> x() const { return Vector<3>(s_.x[0], s_.x[1], s_.x[2]); }
  Covariance<3> P() const;
  Vector<3> state_sensitivity() const { return Vector<3>(s_.dx[0], s_.dx[1], s_.dx[2]); }
  Covariance<3> covariance_sensitivity() const;

  /// What a copy of the recursion in other arithmetic (the campaign's lanes) starts from:
  /// the constants, P0 ([00 01 02 11 12 22]), the bounds, the options and the scalars.
  const MlAxisModel<double>& constants() const { return m_; }
  const double* initial_covariance() const { return p0_; }
  const MlAxisBounds& bounds() const { return bounds_; }
  const MlEstimatorOptions& options() const { return opt_; }
  const MlAxisScalars& scalars() const { return sc_; }

 private:
  void restart(double z_r, double z_v);
  MlAxisModel<double> m_;
  double p0_[6]{};
  MlEstimatorOptions opt_;
  MlAxisBounds bounds_;
  bool started_ = false;
  MlAxisState<double> s_;
  MlAxisScalars sc_;
  double loglik_ = 0;
};

/// The seed scenario's "ml" estimator on the fast path: two MlAxisEstimator (x, y), as a
/// NoiseEstimator<6, 4, 2>. theta = (S_vx, S_vy); equal to make_ml_estimator to rounding.
class SeedMlEstimator final : public NoiseEstimator<kStates, kMeasurements, kInputs> {
 public:
  /// @pre validate(p); theta0 has 2 positive finite entries. @throws cmkf::Error.
  SeedMlEstimator(const FilterParameters& p, const VectorX& theta0,
                  const MlEstimatorOptions& options = {});
  std::string_view name() const override { return "ml"; }
  void start(const Vector<4>& z0) override;
  void update(const Vector<2>& u_prev, const Vector<4>& z) override;
  const NoiseEstimate& estimate() const override { return est_; }
  bool handles_missing_measurements() const override { return true; }
  /// Both axes skip (MlAxisEstimator::skip), as the generic estimator's skip does.
  void skip(const Vector<2>& u_prev) override;
  const MlAxisEstimator& axis(int a) const { return axes_[static_cast<std::size_t>(a)]; }

 private:
  void publish();
  std::array<MlAxisEstimator, 2> axes_;
  NoiseEstimate est_;
};

}  // namespace seed

/// The per-axis seed model's generic estimator (MlAxisEstimator's reference), compiled once
/// (estimator_instances.cpp).
extern template class MlEstimator<seed::kAxisStates, seed::kAxisMeasurements, seed::kAxisInputs>;

}  // namespace cmkf
