#pragma once
/// @file whiteness.hpp
/// Innovation whiteness tests (Bar-Shalom, Li, Kirubarajan 2001, sec. 5.4.2; docs/math.md,
/// "Whiteness"), in a batch form and in a streaming form that campaigns can feed
/// step by step and merge across runs or workers.
///
/// Two statistics, both normalised about the origin (not demeaned): under the null hypothesis
/// innovations are zero-mean, and a non-zero mean is itself a defect that then shows up as
/// correlation at every lag.
///
/// (a) Ensemble (Monte Carlo) statistic at chosen steps k and lags j = 1..L:
///       rho(k, k+j) = sum_i nu_i(k)^T nu_i(k+j)
///                     / sqrt(sum_i nu_i(k)^T nu_i(k) * sum_i nu_i(k+j)^T nu_i(k+j)),
///     i over the N runs. Bar-Shalom's null distribution N(0, 1/N) is exact in variance for
///     scalar innovations; for m > 1 components the null variance is tr(S_k S_{k+j}) /
///     (N tr S_k tr S_{k+j}) (1/(N m) for white, identically scaled components), which is what
///     is used here, with S estimated by the ensemble scatter sum_i nu_i nu_i^T. It reduces to
///     1/N for m = 1.
/// (b) Time-averaged statistic per run, per component c and lag j over the run's K steps:
///       r_c(j) = sum_{t<K-j} nu_c(t) nu_c(t+j) / sum_{t<K} nu_c(t)^2,
///     null variance (K - j)/K^2 ~ 1/K; averaged over the N independent runs, with variance
///     sum_i (K_i - j)/K_i^2 / N^2. Pass innovations normalised by S^{-1/2} (or at least by the
///     predicted standard deviation) when S varies markedly over the run: the statistic assumes
///     a stationary scale.
///
/// Each entry gets a two-sided normal bound at `test_alpha` (what a plot draws); the overall
/// decision applies Holm's procedure at `family_alpha` to all entries, because L m + L |steps|
/// tests are made at once.
#include <Eigen/Core>

#include <span>
#include <string>
#include <vector>

#include "cmkf/verification/statistics.hpp"

namespace cmkf::verification {

struct WhitenessOptions {
  /// Largest lag L tested; lags 1..L. Must be >= 1.
  int max_lag = 5;
  /// Steps k (0-based) at which the ensemble statistic rho(k, k+j) is computed; every run must
  /// have at least max(k) + max_lag + 1 steps. Empty: only the time-averaged statistic.
  /// Choose steps at least max_lag apart if the entries are to be read as separate tests.
  std::vector<int> ensemble_steps;
  /// Level of each entry's two-sided bound and `passed` flag.
  double test_alpha = 0.05;
  /// Family-wise false-alarm rate of the overall decision (Holm over all entries).
  double family_alpha = 0.05;
};

/// One tested correlation.
struct WhitenessEntry {
  int lag = 0;         ///< j >= 1
  int step = -1;       ///< k for an ensemble entry; -1 for a time-averaged entry
  int component = -1;  ///< component for a time-averaged entry; -1 for an ensemble entry
  double value = 0.0;  ///< rho(k, k+j) or the run-averaged r_c(j)
  double sigma = 0.0;  ///< standard deviation under whiteness
  double lower = 0.0;  ///< -z_{1 - test_alpha/2} sigma
  double upper = 0.0;  ///< +z_{1 - test_alpha/2} sigma
  double p_value = 1.0;
  bool passed = false;  ///< lower <= value <= upper
};

struct WhitenessResult {
  int runs = 0;
  int components = 0;
  int max_lag = 0;
  int min_steps = 0;  ///< shortest run
  /// (a) ordered by step, then lag.
  std::vector<WhitenessEntry> ensemble;
  /// (b) ordered by lag, then component.
  std::vector<WhitenessEntry> time_average;
  /// Holm over ensemble entries followed by time-average entries, in that order.
  FamilyResult family;
  bool passed = false;  ///< no entry rejected by Holm at family_alpha
  std::string message;
};

/// Batch test: `runs[i]` holds run i's innovations, one row per step, one column per component.
/// Runs may differ in length but not in the number of components.
/// @throws cmkf::Error on an empty span, inconsistent column counts, runs too short
///         for max_lag or the ensemble steps, non-finite values, a component that is identically
///         zero in some run, fewer than 2 runs when ensemble steps are requested, or invalid
///         options (max_lag < 1, negative steps, alphas outside (0, 1)).
[[nodiscard]] WhitenessResult innovation_whiteness(std::span<const Eigen::MatrixXd> runs,
                                                   const WhitenessOptions& options);

/// Streaming accumulator for one run, fed one innovation vector per step. O(L m) work per step
/// and O(L m + m |captured steps|) memory, independent of the run length.
class RunWhitenessAccumulator {
 public:
  /// @throws cmkf::Error if components < 1 or the options are invalid.
  RunWhitenessAccumulator(int components, const WhitenessOptions& options);

  /// Adds the innovation of the next step (step index = steps() before the call).
  /// @throws cmkf::Error on a size mismatch or a non-finite entry.
  void add(const Eigen::Ref<const Eigen::VectorXd>& innovation);

  [[nodiscard]] int steps() const noexcept { return steps_; }
  [[nodiscard]] int components() const noexcept { return components_; }

 private:
  friend class WhitenessAccumulator;
  int components_;
  int max_lag_;
  std::vector<int> captured_steps_;  ///< sorted union of [k, k + L] over ensemble steps
  std::size_t next_capture_ = 0;
  int steps_ = 0;
  Eigen::MatrixXd history_;   ///< m x (L+1) ring buffer of the last L+1 innovations
  Eigen::MatrixXd lagged_;    ///< m x (L+1); column j = sum_t nu(t-j) .* nu(t)
  Eigen::MatrixXd captured_;  ///< m x |captured_steps_|
};

/// Streaming accumulator across runs: add finished runs, merge accumulators of separate
/// workers, then read the result. Merging is exact up to the order of floating-point additions;
/// merge in a fixed order for bit-reproducible results.
class WhitenessAccumulator {
 public:
  /// @throws cmkf::Error if components < 1 or the options are invalid.
  WhitenessAccumulator(int components, WhitenessOptions options);

  /// @throws cmkf::Error if the run was built with other options or component count,
  ///         is too short, or has an identically zero component.
  void add_run(const RunWhitenessAccumulator& run);
  /// @throws cmkf::Error if the accumulators were built with different options.
  void merge(const WhitenessAccumulator& other);

  [[nodiscard]] int runs() const noexcept { return runs_; }
  /// @throws cmkf::Error if no run was added, or fewer than 2 with ensemble steps.
  [[nodiscard]] WhitenessResult result() const;

 private:
  void require_compatible(const WhitenessOptions& other_options, int other_components,
                          const char* what) const;
  int components_;
  WhitenessOptions options_;         ///< ensemble_steps sorted and unique
  std::vector<int> captured_steps_;  ///< as in RunWhitenessAccumulator
  int runs_ = 0;
  int min_steps_ = 0;
  Eigen::MatrixXd r_sum_;                 ///< m x L: sum over runs of r_c(j)
  Eigen::VectorXd var_sum_;               ///< L: sum over runs of (K_i - j) / K_i^2
  std::vector<Eigen::MatrixXd> scatter_;  ///< per captured step: sum_i nu_i nu_i^T
  Eigen::MatrixXd cross_;                 ///< |ensemble steps| x L: sum_i nu_i(k).nu_i(k+j)
};

}  // namespace cmkf::verification
