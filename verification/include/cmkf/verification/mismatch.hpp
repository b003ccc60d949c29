#pragma once
/// @file mismatch.hpp
/// A Kalman filter whose noise covariances differ from the truth's (the same F and H): the
/// moments of the statistics `cmkf verify` tests, computed from the model alone, with no
/// simulation (docs/math.md, "Planning a campaign").
///
/// The filter runs its own Riccati recursion (gain K_k, reported P_k, S_k); its actual error
/// follows the same gains driven by the true noises. With the augmented state
/// x_k = [e_k^-; v_k] (prior error and measurement noise, independent, Cov Pi_k),
///   x_{k+1} = Phi_k x_k + [w_k; v_{k+1}],  Phi_k = [F (I - K_k H), -F K_k; 0, 0],
/// the innovation is nu_k = [H I] x_k and the posterior error e_k^+ = [I - K_k H, -K_k] x_k. Every
/// statistic is a quadratic form q_k = x_k^T B_k x_k with E q_k = tr(B_k Pi_k) and, for
/// Gaussian x, Cov(q_i, q_j) = 2 tr(B_j Phi_{j<-i} Pi_i B_i Pi_i Phi_{j<-i}^T) (j > i), so the
/// variance of a window's sum follows from one forward pass with the accumulator
/// S_{j+1} = Phi_j (S_j + Pi_j B_j Pi_j) Phi_j^T.
#include <cstdint>
#include <span>
#include <vector>

#include "cmkf/types.hpp"

namespace cmkf::verification {

/// The filter and the truth it runs on, at the base step.
struct MismatchedFilter {
  MatrixX F, H;                ///< shared by the truth and the filter
  MatrixX Q_filter, R_filter;  ///< what the filter assumes
  MatrixX Q_truth, R_truth;    ///< what the truth has
  MatrixX P0_filter;           ///< the filter's initial covariance
  MatrixX P0_error;            ///< covariance of its initial error
  std::int64_t steps = 0;      ///< base steps k = 1..steps after the initial one
  int measure_every = 1;       ///< a measurement at the steps k % measure_every == 0
  double dt = 0.0;             ///< base step, s
};

/// Which quadratic statistic: the NEES (posterior error, n dof), the NIS (innovation, m dof,
/// measured steps only) or one state's normalised squared error e_i^2 / P_ii.
enum class Quadratic { Nees, Nis, NeesComponent };

struct QuadraticWindow {
  Quadratic what = Quadratic::Nees;
  int component = 0;              ///< the state, for NeesComponent
  double start = 0.0, end = 0.0;  ///< the steps with t_k in (start, end], s
};
struct QuadraticStep {
  Quadratic what = Quadratic::Nees;
  std::int64_t step = 0;
};

/// One run's average of a statistic over a window: its expectation and variance.
struct WindowMoments {
  double mean = 0.0;
  double variance = 0.0;
  std::int64_t count = 0;  ///< steps averaged
};
/// A statistic at one step: q = sum_i lambda_i chi2_1 with lambda the eigenvalues of B Pi, given
/// by sum lambda = E q and sum lambda^2.
struct StepMoments {
  double mean = 0.0;
  double sum_sq = 0.0;
};

/// The normalised innovations w = L^-1 nu (S = L L^T) over the whiteness window: per component
/// c and lag L = 1..lags, the expected per-run autocorrelation r_c(L) (ratio of the expected
/// sums) and its variance from Bartlett's formula with the steady-state autocorrelation.
struct WhitenessMoments {
  MatrixX mean;            ///< m x lags
  MatrixX variance;        ///< m x lags
  std::int64_t count = 0;  ///< measured steps in the window
};

struct MismatchMoments {
  std::vector<WindowMoments> windows;  ///< one per QuadraticWindow, in order
  /// Covariance of the runs' window averages across the requested windows (the same
  /// statistics' cross terms: 2 tr(A_i C_ij B_j C_ji)); its diagonal is windows[w].variance.
  MatrixX window_covariance;
  std::vector<StepMoments> steps;  ///< one per QuadraticStep, in order
  WhitenessMoments whiteness;
};

/// The moments of the requested statistics. The whiteness window is the measured steps
/// k > white_start; lags = 0 requests none.
/// @pre the shapes agree, the covariances are symmetric PSD, R_filter PD, steps >= 1
///      (cmkf::Error otherwise).
MismatchMoments mismatch_moments(const MismatchedFilter& f,
                                 std::span<const QuadraticWindow> windows,
                                 std::span<const QuadraticStep> steps, std::int64_t white_start,
                                 int lags);

}  // namespace cmkf::verification
