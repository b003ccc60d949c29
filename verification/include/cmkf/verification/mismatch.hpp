#pragma once
/// @file mismatch.hpp
/// A Kalman filter whose model differs from the truth's (noise covariances, and the transition
/// F): the moments of the statistics `cmkf verify` tests, computed from the model alone, with
/// no simulation (docs/math.md, "Planning a campaign").
///
/// The filter runs its own Riccati recursion (gain K_k, reported P_k, S_k); its actual error
/// follows the same gains driven by the true noises. When the truth's transition F_t differs
/// from the filter's F, the prior error gains (F_t - F) x_k, so the truth states entering it (the
/// set J: the columns where F_t - F is non-zero, closed under F_t) join the state. With the
/// augmented state z_k = [x_J,k; e_k^-; v_k] (Cov Pi_k) and the gain's closed loop
/// M_k = [I 0 0; 0 I - K_k H -K_k],
///   z_{k+1} = Phi_k z_k + [w_J,k; w_k; v_{k+1}],  Phi_k = [A M_k; 0],
///   A = [F_t,JJ 0; (F_t - F)_{:J} F]   (the same w_k drives the truth and the error),
/// the innovation is nu_k = [0 H I] z_k and the posterior error e_k^+ = [0 I - K_k H -K_k] z_k.
/// Every statistic is a quadratic form q_k = z_k^T B_k z_k with E q_k = tr(B_k Pi_k) and, for
/// Gaussian z, Cov(q_i, q_j) = 2 tr(B_j Phi_{j<-i} Pi_i B_i Pi_i Phi_{j<-i}^T) (j > i), so the
/// variance of a window's sum follows from one forward pass with the accumulator
/// S_{j+1} = Phi_j (S_j + Pi_j B_j Pi_j) Phi_j^T. The truth states in J must have mean zero
/// throughout (no input drives them, zero initial mean): a mean would add non-central terms.
#include <cstdint>
#include <span>
#include <vector>

#include "cmkf/types.hpp"

namespace cmkf::verification {

/// The filter and the truth it runs on, at the base step.
struct MismatchedFilter {
  MatrixX F, H;                ///< the filter's transition and measurement (H is the truth's too)
  MatrixX F_truth;             ///< the truth's transition; empty: F (no dynamics mismatch)
  MatrixX Q_filter, R_filter;  ///< what the filter assumes
  MatrixX Q_truth, R_truth;    ///< what the truth has
  MatrixX P0_filter;           ///< the filter's initial covariance
  MatrixX P0_error;            ///< covariance of its initial error e_0
  MatrixX P0_truth;            ///< Cov(x_0) of the truth's state (used on J only)
  MatrixX P0_truth_error;      ///< Cov(x_0, e_0) (used on J only)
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

/// The truth states J that enter the filter's error when F_truth differs from F: the columns of
/// F_truth - F with a non-zero entry, closed under F_truth (a state of J evolves from states of J
/// only), in increasing order; empty when F_truth = F.
/// @pre F_truth and F_filter are square of the same size (cmkf::Error otherwise).
std::vector<int> truth_states_entering(const MatrixX& F_truth, const MatrixX& F_filter);

/// The moments of the requested statistics. The whiteness window is the measured steps
/// k > white_start; lags = 0 requests none.
/// @pre the shapes agree, the covariances are symmetric PSD, R_filter PD, steps >= 1, and
///      with F_truth set, P0_truth and P0_truth_error are n x n and the joint covariance of
///      [x_J,0; e_0] is PSD (cmkf::Error otherwise).
MismatchMoments mismatch_moments(const MismatchedFilter& f,
                                 std::span<const QuadraticWindow> windows,
                                 std::span<const QuadraticStep> steps, std::int64_t white_start,
                                 int lags);

/// The steady-state means of the statistics of `f` (docs/math.md, "The adaptive filter's
/// null"): the NEES and each state's e_i^2 / P_ii averaged over the base steps of one
/// measurement interval (the posterior at the measured step, the prior between), and the NIS at
/// the measured step. The filter's periodic steady state comes from the lifted Riccati equation
/// (structured doubling), the true error's from a Lyapunov equation under the same gain; the
/// initial covariances and `steps` play no part.
struct SteadyStateMeans {
  double nees = 0.0;
  VectorX components;  ///< n
  double nis = 0.0;
};
/// @pre the shapes agree, the covariances are symmetric PSD, R_filter PD, F_truth empty or equal
///      to F, measure_every >= 1; the lifted filter has a stabilising steady state
///      (cmkf::Error otherwise).
SteadyStateMeans steady_state_means(const MismatchedFilter& f);

}  // namespace cmkf::verification
