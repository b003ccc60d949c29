#pragma once
/// @file ml_axis_step.hpp
/// One step of the per-axis maximum-likelihood recursion of ml_estimator.hpp ((S1)-(S5), (G),
/// (J)) for the seed axis (3 states [r v b], fixes [r v], H = [I_2 0]), written once for any
/// value type with IEEE arithmetic: `double` (seed::MlAxisEstimator) or a vector of lanes,
/// each lane one axis of one run (the campaign's seed kernel, docs/architecture.md, "SIMD
/// across runs"). Every lane does the double code's operations in the same order, and the
/// build contracts nothing into FMA, so each lane equals the double computation bit for bit.
/// The Gauss-Newton step (GN) that follows is scalar (seed::ml_gauss_newton).

namespace cmkf::seed {

/// The constants of one axis: F row-major, symmetric matrices as [00 01 02 11 12 22].
template <class T>
struct MlAxisModel {
  T f[9]{}, b[3]{}, q0[6]{}, phi[6]{};
  T r00{}, r01{}, r11{};
};

/// The internal filter and its sensitivities to theta: x, P, dx/dtheta, dP/dtheta.
template <class T>
struct MlAxisState {
  T x[3]{}, p[6]{}, dx[3]{}, dp[6]{};
};

/// What a step gives the Gauss-Newton update and the log-likelihood: the score g (G), the
/// information increment J (J), det S and nu^T S^-1 nu.
template <class T>
struct MlAxisStepResult {
  T g{}, J{}, det{}, quad{};
};

namespace ml_detail {

// Index of (i, j) in the symmetric storage [00 01 02 11 12 22].
constexpr int sym(int i, int j) {
  const int a = i < j ? i : j, b = i < j ? j : i;
  return a == 0 ? b : (a == 1 ? 2 + b : 5);
}

// out = F P F^T (upper triangle) for row-major F and symmetric P.
template <class T>
void fpft(const T* f, const T* p, T* out) {
  T a[9];  // A = F P
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      a[3 * i + j] =
          f[3 * i] * p[sym(0, j)] + f[3 * i + 1] * p[sym(1, j)] + f[3 * i + 2] * p[sym(2, j)];
  for (int i = 0; i < 3; ++i)
    for (int j = i; j < 3; ++j)
      out[sym(i, j)] =
          a[3 * i] * f[3 * j] + a[3 * i + 1] * f[3 * j + 1] + a[3 * i + 2] * f[3 * j + 2];
}

}  // namespace ml_detail

/// (S1): the prediction at theta_{k-1} = `theta` with input u_{k-1} = `u` and its
/// sensitivities, from `s` into x-, dx-, P-, dP- (`xp`, `dxp`, `pp`, `dpp`).
template <class T>
void ml_axis_predict(const MlAxisModel<T>& m, const MlAxisState<T>& s, const T& theta, const T& u,
                     T* xp, T* dxp, T* pp, T* dpp) {
  const T* f = m.f;
  for (int i = 0; i < 3; ++i) {
    xp[i] = f[3 * i] * s.x[0] + f[3 * i + 1] * s.x[1] + f[3 * i + 2] * s.x[2] + m.b[i] * u;
    dxp[i] = f[3 * i] * s.dx[0] + f[3 * i + 1] * s.dx[1] + f[3 * i + 2] * s.dx[2];
  }
  ml_detail::fpft(f, s.p, pp);
  ml_detail::fpft(f, s.dp, dpp);
  for (int k = 0; k < 6; ++k) {
    pp[k] = pp[k] + (m.q0[k] + theta * m.phi[k]);
    dpp[k] = dpp[k] + m.phi[k];
  }
}

/// An epoch without a fix (missing, or edited by an innovation gate): (S1) alone, into `s`.
/// The score, the information and theta are unchanged (ml_estimator.hpp, MlEstimator::skip).
template <class T>
void ml_axis_skip(const MlAxisModel<T>& m, MlAxisState<T>& s, const T& theta, const T& u) {
  T xp[3], dxp[3], pp[6], dpp[6];
  ml_axis_predict(m, s, theta, u, xp, dxp, pp, dpp);
  for (int i = 0; i < 3; ++i) {
    s.x[i] = xp[i];
    s.dx[i] = dxp[i];
  }
  for (int k = 0; k < 6; ++k) {
    s.p[k] = pp[k];
    s.dp[k] = dpp[k];
  }
}

/// One step at theta_{k-1} = `theta` with input u_{k-1} = `u` and fix z_k = (z_r, z_v):
/// prediction and sensitivities (S1), innovation (S2), gain and its sensitivity (S3), the
/// updates (S4), (S5) (P = P- - K H P-, equal to the Joseph form at the optimal gain), and
/// (G), (J) of ml_estimator.hpp. Updates `s` in place.
template <class T>
MlAxisStepResult<T> ml_axis_step(const MlAxisModel<T>& m, MlAxisState<T>& s, const T& theta,
                                 const T& u, const T& z_r, const T& z_v) {
  using ml_detail::sym;
  // (S1): prediction at theta_{k-1} and the sensitivities.
  T xp[3], dxp[3], pp[6], dpp[6];
  ml_axis_predict(m, s, theta, u, xp, dxp, pp, dpp);
  // (S2): innovation, S = P-_(0:2,0:2) + R, and their sensitivities.
  const T S00 = pp[0] + m.r00, S01 = pp[1] + m.r01, S11 = pp[3] + m.r11;
  const T dS00 = dpp[0], dS01 = dpp[1], dS11 = dpp[3];
  const T nu0 = z_r - xp[0], nu1 = z_v - xp[1];
  const T dn0 = -dxp[0], dn1 = -dxp[1];
  MlAxisStepResult<T> r;
  r.det = S00 * S11 - S01 * S01;
  const T id = 1.0 / r.det;
  const T Si00 = S11 * id, Si01 = -S01 * id, Si11 = S00 * id;
  const T a0 = Si00 * nu0 + Si01 * nu1, a1 = Si01 * nu0 + Si11 * nu1;  // S^-1 nu
  const T c0 = Si00 * dn0 + Si01 * dn1, c1 = Si01 * dn0 + Si11 * dn1;  // S^-1 dnu
  const T M00 = Si00 * dS00 + Si01 * dS01, M01 = Si00 * dS01 + Si01 * dS11;
  const T M10 = Si01 * dS00 + Si11 * dS01, M11 = Si01 * dS01 + Si11 * dS11;
  // (G) and (J).
  const T adSa = a0 * (dS00 * a0 + dS01 * a1) + a1 * (dS01 * a0 + dS11 * a1);
  r.g = -0.5 * ((M00 + M11) - adSa) - (dn0 * a0 + dn1 * a1);
  r.J = (dn0 * c0 + dn1 * c1) + 0.5 * (M00 * M00 + M01 * M10 + M10 * M01 + M11 * M11);
  r.quad = nu0 * a0 + nu1 * a1;
  // Measurement update at theta_{k-1}: K = W S^-1 with W = P- H^T, and (S3)-(S5).
  const T W[3][2] = {{pp[0], pp[1]}, {pp[1], pp[3]}, {pp[2], pp[4]}};
  const T dW[3][2] = {{dpp[0], dpp[1]}, {dpp[1], dpp[3]}, {dpp[2], dpp[4]}};
  T K[3][2], KD[3][2];
  for (int i = 0; i < 3; ++i) {
    K[i][0] = W[i][0] * Si00 + W[i][1] * Si01;
    K[i][1] = W[i][0] * Si01 + W[i][1] * Si11;
    KD[i][0] = K[i][0] * dS00 + K[i][1] * dS01;  // K dS
    KD[i][1] = K[i][0] * dS01 + K[i][1] * dS11;
    const T e0 = dW[i][0] - KD[i][0], e1 = dW[i][1] - KD[i][1];
    const T dK0 = e0 * Si00 + e1 * Si01, dK1 = e0 * Si01 + e1 * Si11;
    s.x[i] = xp[i] + (K[i][0] * nu0 + K[i][1] * nu1);
    s.dx[i] = dxp[i] + (dK0 * nu0 + dK1 * nu1) + (K[i][0] * dn0 + K[i][1] * dn1);
  }
  // P = P- - K W^T; dP = dP- - K dW^T - dW K^T + K dS K^T = (I - KH) dP- (I - KH)^T.
  for (int i = 0; i < 3; ++i)
    for (int j = i; j < 3; ++j) {
      const int k = sym(i, j);
      s.p[k] = pp[k] - (K[i][0] * W[j][0] + K[i][1] * W[j][1]);
      s.dp[k] = dpp[k] - (K[i][0] * dW[j][0] + K[i][1] * dW[j][1]) -
                (dW[i][0] * K[j][0] + dW[i][1] * K[j][1]) +
                (KD[i][0] * K[j][0] + KD[i][1] * K[j][1]);
    }
  return r;
}

/// The state started from the fix z = (z_r, z_v): x = [z_r, z_v, 0], P = P0 (`p0`, six
/// entries), sensitivities zero (MlAxisEstimator::start, and its restart after an overflow).
template <class T>
void ml_axis_restart(MlAxisState<T>& s, const T* p0, const T& z_r, const T& z_v) {
  s.x[0] = z_r;
  s.x[1] = z_v;
  s.x[2] = T{};
  for (int i = 0; i < 3; ++i) s.dx[i] = T{};
  for (int k = 0; k < 6; ++k) {
    s.p[k] = p0[k];
    s.dp[k] = T{};
  }
}

/// Zero where every entry of `s` is finite, NaN where one is not (a non-finite entry times
/// zero is NaN, a finite one is zero): the overflow test of the internal filter, for one value
/// or for all lanes at once.
template <class T>
T ml_axis_nonfinite(const MlAxisState<T>& s) {
  T bad{};
  for (int i = 0; i < 3; ++i) bad = bad + (s.x[i] * 0.0 + s.dx[i] * 0.0);
  for (int k = 0; k < 6; ++k) bad = bad + (s.p[k] * 0.0 + s.dp[k] * 0.0);
  return bad;
}

}  // namespace cmkf::seed
