// Streaming moment accumulators: correctness, merge equivalence and determinism.
#include <gtest/gtest.h>

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "cmkf/verification/streaming.hpp"
#include "test_support.hpp"

namespace cmkf::verification {
namespace {

using testing::ThrowsInvalid;

constexpr double kEps = std::numeric_limits<double>::epsilon();

// Rounding-error allowance for n accumulated samples: the forward error of Welford's updates
// and of a pairwise merge is bounded by a small multiple of n eps times the magnitude involved
// (Chan, Golub & LeVeque 1983); 8 n eps is that worst-case bound with a margin.
double rounding_tol(std::int64_t n, double magnitude) {
  return 8.0 * static_cast<double>(n) * kEps * magnitude;
}

std::vector<double> normal_samples(std::uint64_t seed, int n, double mean, double sd) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(mean, sd);
  std::vector<double> v(static_cast<std::size_t>(n));
  for (double& x : v) {
    x = normal(rng);
  }
  return v;
}

bool bit_equal(const Welford& a, const Welford& b) {
  return a.count() == b.count() && a.mean() == b.mean() && a.m2() == b.m2();
}

TEST(Welford, KnownSmallData) {
  // {2, 4, 4, 4, 5, 5, 7, 9}: mean 5, sum of squared deviations 32.
  Welford w;
  for (const double x : {2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0}) {
    w.add(x);
  }
  EXPECT_EQ(w.count(), 8);
  EXPECT_DOUBLE_EQ(w.mean(), 5.0);
  EXPECT_DOUBLE_EQ(w.m2(), 32.0);
  EXPECT_DOUBLE_EQ(w.population_variance(), 4.0);
  EXPECT_DOUBLE_EQ(w.variance(), 32.0 / 7.0);
  EXPECT_DOUBLE_EQ(w.standard_error(), std::sqrt(32.0 / 7.0 / 8.0));
}

TEST(Welford, EmptyAndSingle) {
  Welford w;
  EXPECT_TRUE(std::isnan(w.mean()));
  EXPECT_TRUE(std::isnan(w.variance()));
  w.add(3.0);
  EXPECT_EQ(w.mean(), 3.0);
  EXPECT_TRUE(std::isnan(w.variance()));
  EXPECT_EQ(w.population_variance(), 0.0);
}

TEST(Welford, StableUnderLargeOffset) {
  // 1e9 + {4, 7, 13, 16}: variance 30. The textbook sum-of-squares formula loses every digit
  // here (sum x^2 ~ 4e18, eps * 4e18 ~ 900 >> 30); Welford keeps the error at the level of the
  // rounding of the running mean, delta <= 8 n eps 1e9. A mean error delta perturbs each
  // deviation (at most 6) by delta, so the variance by at most 2 * 6 * delta * n / (n - 1).
  Welford w;
  for (const double x : {4.0, 7.0, 13.0, 16.0}) {
    w.add(1e9 + x);
  }
  EXPECT_NEAR(w.variance(), 30.0, 2.0 * 6.0 * rounding_tol(4, 1e9) * 4.0 / 3.0);
}

TEST(Welford, MergeEqualsSequential) {
  const std::vector<double> x = normal_samples(11, 1000, 100.0, 2.0);
  Welford sequential;
  Welford a;
  Welford b;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sequential.add(x[i]);
    (i < 337 ? a : b).add(x[i]);
  }
  Welford merged = a;
  merged.merge(b);
  const auto n = static_cast<std::int64_t>(x.size());
  EXPECT_EQ(merged.count(), sequential.count());
  EXPECT_NEAR(merged.mean(), sequential.mean(), rounding_tol(n, 100.0));
  EXPECT_NEAR(merged.m2(), sequential.m2(), rounding_tol(n, sequential.m2()));
}

TEST(Welford, MergeWithEmptyIsIdentity) {
  Welford a;
  for (const double x : {1.5, -2.0, 7.25}) {
    a.add(x);
  }
  Welford left = a;
  left.merge(Welford{});
  Welford right;
  right.merge(a);
  EXPECT_TRUE(bit_equal(left, a));
  EXPECT_TRUE(bit_equal(right, a));
}

TEST(Welford, TreeMergeIsDeterministicAndAccurate) {
  // 13 parts of unequal sizes, as workers of a campaign would produce them.
  const std::vector<double> x = normal_samples(12, 5000, -3.0, 0.5);
  std::vector<Welford> parts(13);
  Welford sequential;
  for (std::size_t i = 0; i < x.size(); ++i) {
    parts[(i * i) % parts.size()].add(x[i]);
    sequential.add(x[i]);
  }
  const Welford first = merge_tree(parts);
  const Welford second = merge_tree(parts);
  EXPECT_TRUE(bit_equal(first, second));
  const auto n = static_cast<std::int64_t>(x.size());
  EXPECT_EQ(first.count(), n);
  EXPECT_NEAR(first.mean(), sequential.mean(), rounding_tol(n, 3.0));
  EXPECT_NEAR(first.m2(), sequential.m2(), rounding_tol(n, sequential.m2()));
  // A left fold in the same order also agrees to rounding (but need not be bit-identical).
  Welford fold;
  for (const Welford& p : parts) {
    fold.merge(p);
  }
  EXPECT_NEAR(fold.m2(), first.m2(), rounding_tol(n, first.m2()));
  EXPECT_EQ(merge_tree(std::span<const Welford>{}).count(), 0);
}

TEST(Welford, FromMomentsRoundTripAndPreconditions) {
  Welford a;
  for (const double x : {1.0, 2.0, 6.0}) {
    a.add(x);
  }
  EXPECT_TRUE(bit_equal(Welford::from_moments(a.count(), a.mean(), a.m2()), a));
  EXPECT_TRUE(ThrowsInvalid([] { (void)Welford::from_moments(-1, 0.0, 0.0); }, {"count", "-1"}));
  EXPECT_TRUE(ThrowsInvalid([] { (void)Welford::from_moments(3, 0.0, -1.0); }, {"m2", "-1"}));
  EXPECT_TRUE(ThrowsInvalid([] { (void)Welford::from_moments(0, 1.0, 0.0); }, {"empty"}));
  Welford w;
  EXPECT_TRUE(ThrowsInvalid([&] { w.add(std::numeric_limits<double>::quiet_NaN()); },
                            {"Welford::add", "nan"}));
  EXPECT_TRUE(ThrowsInvalid([&] { w.add(std::numeric_limits<double>::infinity()); },
                            {"Welford::add", "inf"}));
}

TEST(VectorMoments, MatchesTwoPassAndMergesLikeSequential) {
  std::mt19937_64 rng(13);
  std::normal_distribution<double> normal(0.0, 1.0);
  constexpr int kDim = 3;
  constexpr int kSamples = 2000;
  Eigen::Matrix3d mix;
  mix << 1.0, 0.0, 0.0, 0.5, 2.0, 0.0, -0.3, 0.1, 0.2;
  Eigen::MatrixXd data(kDim, kSamples);
  for (int i = 0; i < kSamples; ++i) {
    const Eigen::Vector3d z(normal(rng), normal(rng), normal(rng));
    data.col(i) = Eigen::Vector3d(10.0, -1.0, 0.5) + mix * z;
  }
  VectorMoments sequential(kDim);
  VectorMoments a(kDim);
  VectorMoments b(kDim);
  for (int i = 0; i < kSamples; ++i) {
    sequential.add(data.col(i));
    (i % 3 == 0 ? a : b).add(data.col(i));
  }
  const Eigen::VectorXd mean = data.rowwise().mean();
  const Eigen::MatrixXd centred = data.colwise() - mean;
  const Eigen::MatrixXd covariance = centred * centred.transpose() / (kSamples - 1.0);
  const double scale = covariance.cwiseAbs().maxCoeff();
  EXPECT_LT((sequential.mean() - mean).cwiseAbs().maxCoeff(), rounding_tol(kSamples, 10.0));
  EXPECT_LT((sequential.covariance() - covariance).cwiseAbs().maxCoeff(),
            rounding_tol(kSamples, scale));
  VectorMoments merged = a;
  merged.merge(b);
  EXPECT_EQ(merged.count(), kSamples);
  EXPECT_LT((merged.covariance() - covariance).cwiseAbs().maxCoeff(),
            rounding_tol(kSamples, scale));
  const std::vector<VectorMoments> parts{a, b, a};
  const VectorMoments tree = merge_tree(parts);
  EXPECT_EQ(tree.count(), a.count() * 2 + b.count());
  EXPECT_TRUE(tree.m2() == merge_tree(parts).m2());
}

TEST(VectorMoments, Preconditions) {
  EXPECT_TRUE(ThrowsInvalid([] { VectorMoments m(0); }, {"dimension", "0"}));
  VectorMoments m(2);
  EXPECT_TRUE(ThrowsInvalid([&] { m.add(Eigen::Vector3d::Zero()); }, {"3", "2"}));
  EXPECT_TRUE(
      ThrowsInvalid([&] { m.add(Eigen::Vector2d(1.0, std::numeric_limits<double>::quiet_NaN())); },
                    {"non-finite"}));
  EXPECT_TRUE(ThrowsInvalid([&] { m.merge(VectorMoments(3)); }, {"dimension", "3", "2"}));
  EXPECT_TRUE(ThrowsInvalid([] { (void)merge_tree(std::span<const VectorMoments>{}); },
                            {"merge_tree", "empty"}));
  EXPECT_TRUE(std::isnan(m.covariance()(0, 0)));
}

}  // namespace
}  // namespace cmkf::verification
