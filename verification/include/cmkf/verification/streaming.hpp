#pragma once
/// @file streaming.hpp
/// Streaming, mergeable moment accumulators for Monte Carlo campaigns: O(1) memory per
/// statistic, one pass, and an exact pairwise merge so that workers can accumulate separately.
///
/// Reproducibility: `merge` is exact in real arithmetic; in floating point, merging A then B
/// agrees with adding all samples sequentially to rounding error (a few n eps relative), and
/// merge_tree combines parts in a fixed balanced order, so the same parts in the same order
/// always give the same bits, whatever the scheduling of the workers that produced them.
#include <Eigen/Core>

#include <cstdint>
#include <span>

namespace cmkf::verification {

/// Running count, mean and sum of squared deviations M2 of a scalar (Welford 1962), with Chan,
/// Golub & LeVeque's (1979) pairwise merge:
///   n = na + nb, delta = mean_b - mean_a, mean = mean_a + delta nb / n,
///   M2 = M2_a + M2_b + delta^2 na nb / n.
/// Numerically stable: no cancellation of large sums of squares.
class Welford {
 public:
  Welford() = default;
  /// Rebuilds an accumulator from stored moments (e.g. a campaign checkpoint).
  /// @throws cmkf::Error if count < 0, m2 < 0, values are not finite, or count == 0
  ///         with non-zero moments.
  static Welford from_moments(std::int64_t count, double mean, double m2);

  /// @throws cmkf::Error if x is not finite (a NaN would silently poison the campaign).
  void add(double x);
  void merge(const Welford& other) noexcept;

  [[nodiscard]] std::int64_t count() const noexcept { return count_; }
  /// NaN when empty.
  [[nodiscard]] double mean() const noexcept;
  [[nodiscard]] double m2() const noexcept { return m2_; }
  /// Unbiased sample variance M2 / (n - 1); NaN when n < 2.
  [[nodiscard]] double variance() const noexcept;
  /// M2 / n; NaN when empty.
  [[nodiscard]] double population_variance() const noexcept;
  [[nodiscard]] double standard_deviation() const noexcept;
  /// Standard error of the mean sqrt(variance / n); NaN when n < 2.
  [[nodiscard]] double standard_error() const noexcept;

 private:
  std::int64_t count_ = 0;
  double mean_ = 0.0;
  double m2_ = 0.0;
};

/// Merge of parts[0..n) in a fixed balanced binary tree ((p0 p1)(p2 p3))...: deterministic for
/// a given order of parts, and with error growing like log(parts) rather than parts.
[[nodiscard]] Welford merge_tree(std::span<const Welford> parts);

/// Vector version of Welford: count, mean vector and scatter matrix M2 = sum (x - m)(x - m)^T,
/// with the same pairwise merge (delta delta^T in place of delta^2).
class VectorMoments {
 public:
  /// @throws cmkf::Error if dimension < 1.
  explicit VectorMoments(int dimension);

  /// @throws cmkf::Error on a size mismatch or a non-finite entry.
  void add(const Eigen::Ref<const Eigen::VectorXd>& x);
  /// @throws cmkf::Error on a dimension mismatch.
  void merge(const VectorMoments& other);

  [[nodiscard]] int dimension() const noexcept { return static_cast<int>(mean_.size()); }
  [[nodiscard]] std::int64_t count() const noexcept { return count_; }
  /// NaN-filled when empty.
  [[nodiscard]] Eigen::VectorXd mean() const;
  [[nodiscard]] const Eigen::MatrixXd& m2() const noexcept { return m2_; }
  /// Unbiased sample covariance M2 / (n - 1); NaN-filled when n < 2.
  [[nodiscard]] Eigen::MatrixXd covariance() const;

 private:
  std::int64_t count_ = 0;
  Eigen::VectorXd mean_;
  Eigen::MatrixXd m2_;
};

/// Fixed-order balanced merge of vector accumulators (see merge_tree for Welford).
/// @throws cmkf::Error on an empty span or mismatched dimensions.
[[nodiscard]] VectorMoments merge_tree(std::span<const VectorMoments> parts);

}  // namespace cmkf::verification
