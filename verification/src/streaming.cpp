// Streaming moment accumulators (Welford 1962; pairwise merge of Chan, Golub & LeVeque 1979).
#include "cmkf/verification/streaming.hpp"
#include "cmkf/constants.hpp"

#include <cmath>
#include <cstddef>
#include <limits>
#include <string_view>

#include "validate.hpp"

namespace cmkf::verification {

namespace {

// Chan, Golub & LeVeque's pairwise merge of (count, mean, M2) into the first accumulator, the
// same for a scalar and a vector; `outer(delta)` is delta^2 or delta delta^T (streaming.hpp).
template <typename Mean, typename M2, typename Outer>
void merge_moments(std::int64_t& count, Mean& mean, M2& m2, std::int64_t other_count,
                   const Mean& other_mean, const M2& other_m2, Outer outer) {
  if (other_count == 0) {
    return;
  }
  if (count == 0) {
    count = other_count;
    mean = other_mean;
    m2 = other_m2;
    return;
  }
  const double na = static_cast<double>(count);
  const double nb = static_cast<double>(other_count);
  const double n = na + nb;
  const Mean delta = other_mean - mean;
  mean += delta * (nb / n);
  m2 += other_m2 + outer(delta) * (na * nb / n);
  count += other_count;
}

}  // namespace

Welford Welford::from_moments(std::int64_t count, double mean, double m2) {
  constexpr std::string_view fn = "Welford::from_moments";
  if (count < 0) {
    detail::fail(fn, "count must be >= 0, got {}", count);
  }
  detail::require_finite(fn, "mean", mean);
  if (!(std::isfinite(m2) && m2 >= 0.0)) {
    detail::fail(fn, "m2 must be finite and >= 0, got {}", m2);
  }
  if (count == 0 && (mean != 0.0 || m2 != 0.0)) {
    detail::fail(fn, "an empty accumulator must have mean 0 and m2 0, got {} and {}", mean, m2);
  }
  Welford w;
  w.count_ = count;
  w.mean_ = mean;
  w.m2_ = m2;
  return w;
}

void Welford::add(double x) {
  if (!std::isfinite(x)) {
    detail::fail("Welford::add", "x must be finite, got {} (after {} samples)", x, count_);
  }
  ++count_;
  const double delta = x - mean_;
  mean_ += delta / static_cast<double>(count_);
  m2_ += delta * (x - mean_);
}

void Welford::merge(const Welford& other) noexcept {
  merge_moments(count_, mean_, m2_, other.count_, other.mean_, other.m2_,
                [](double delta) { return delta * delta; });
}

double Welford::mean() const noexcept { return count_ > 0 ? mean_ : kNaN; }

double Welford::variance() const noexcept {
  return count_ > 1 ? m2_ / static_cast<double>(count_ - 1) : kNaN;
}

double Welford::population_variance() const noexcept {
  return count_ > 0 ? m2_ / static_cast<double>(count_) : kNaN;
}

double Welford::standard_deviation() const noexcept { return std::sqrt(variance()); }

double Welford::standard_error() const noexcept {
  return std::sqrt(variance() / static_cast<double>(count_));
}

namespace {

// Balanced split at the midpoint: the tree shape depends only on the number of parts.
template <typename T>
T merge_range(std::span<const T> parts) {
  if (parts.size() == 1) {
    return parts[0];
  }
  const std::size_t mid = parts.size() / 2;
  T left = merge_range(parts.first(mid));
  left.merge(merge_range(parts.subspan(mid)));
  return left;
}

}  // namespace

Welford merge_tree(std::span<const Welford> parts) {
  return parts.empty() ? Welford{} : merge_range(parts);
}

VectorMoments::VectorMoments(int dimension) {
  detail::require_positive("VectorMoments", "dimension", dimension);
  mean_ = Eigen::VectorXd::Zero(dimension);
  m2_ = Eigen::MatrixXd::Zero(dimension, dimension);
}

void VectorMoments::add(const Eigen::Ref<const Eigen::VectorXd>& x) {
  constexpr std::string_view fn = "VectorMoments::add";
  if (x.size() != mean_.size()) {
    detail::fail(fn, "x has {} entries, expected {}", x.size(), mean_.size());
  }
  if (!x.allFinite()) {
    detail::fail(fn, "x has a non-finite entry (after {} samples)", count_);
  }
  ++count_;
  const Eigen::VectorXd delta = x - mean_;
  mean_ += delta / static_cast<double>(count_);
  m2_ += delta * (x - mean_).transpose();
}

void VectorMoments::merge(const VectorMoments& other) {
  if (other.mean_.size() != mean_.size()) {
    detail::fail("VectorMoments::merge", "dimension {} differs from this accumulator's {}",
                 other.mean_.size(), mean_.size());
  }
  // The outer product stays a lazy expression, evaluated as the inline update was.
  merge_moments(count_, mean_, m2_, other.count_, other.mean_, other.m2_,
                [](const Eigen::VectorXd& delta) { return delta * delta.transpose(); });
}

Eigen::VectorXd VectorMoments::mean() const {
  return count_ > 0 ? mean_ : Eigen::VectorXd::Constant(mean_.size(), kNaN);
}

Eigen::MatrixXd VectorMoments::covariance() const {
  if (count_ < 2) {
    return Eigen::MatrixXd::Constant(m2_.rows(), m2_.cols(), kNaN);
  }
  // Symmetrise: the rank-one updates delta (x - mean)^T are not exactly symmetric in rounding.
  return (m2_ + m2_.transpose()) / (2.0 * static_cast<double>(count_ - 1));
}

VectorMoments merge_tree(std::span<const VectorMoments> parts) {
  if (parts.empty()) {
    detail::fail("merge_tree", "parts must not be empty (the dimension would be unknown)");
  }
  for (std::size_t i = 1; i < parts.size(); ++i) {
    if (parts[i].dimension() != parts[0].dimension()) {
      detail::fail("merge_tree", "parts[{}] has dimension {}, parts[0] has {}", i,
                   parts[i].dimension(), parts[0].dimension());
    }
  }
  return merge_range(parts);
}

}  // namespace cmkf::verification
