// The fold's run-length histograms (ensemble.csv's theta quantiles): merging is exact integer
// addition whatever the entry limit, and a bin split over several entries gives the quantile of
// the bin held whole.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include "campaign_engine.hpp"

namespace {

using cmkf::mc::detail::HistEntry;
using cmkf::mc::detail::histogram_quantile;
using cmkf::mc::detail::merge_histogram;

std::uint64_t total(const std::vector<HistEntry>& h) {
  std::uint64_t n = 0;
  for (const auto& e : h) n += e.second;
  return n;
}

TEST(Histogram, MergeAddsCountsOfEqualBinsAndKeepsBinsIncreasing) {
  std::vector<HistEntry> dst{{-5, 2}, {0, 1}, {7, 4}};
  const std::vector<HistEntry> add{{-6, 1}, {0, 3}, {0, 2}, {9, 1}};
  std::vector<HistEntry> scratch;
  merge_histogram(dst, add, scratch);
  const std::vector<HistEntry> want{{-6, 1}, {-5, 2}, {0, 6}, {7, 4}, {9, 1}};
  EXPECT_EQ(dst, want);
}

TEST(Histogram, ACountPastTheEntryLimitContinuesInTheNextEntryOfTheSameBin) {
  std::vector<HistEntry> dst{{3, 6}};
  std::vector<HistEntry> scratch;
  merge_histogram(dst, {{3, 7}, {4, 1}}, scratch, /*max_count=*/10);
  const std::vector<HistEntry> want{{3, 10}, {3, 3}, {4, 1}};
  EXPECT_EQ(dst, want);
  merge_histogram(dst, {{3, 9}}, scratch, 10);
  const std::vector<HistEntry> again{{3, 10}, {3, 10}, {3, 2}, {4, 1}};
  EXPECT_EQ(dst, again);
  EXPECT_EQ(total(dst), 23u);
}

TEST(Histogram, ASplitBinGivesTheQuantileOfTheWholeBin) {
  // The same 30 values (bins 10, 20, 30 with 5, 20, 5 of them) held with a limit of 4 per
  // entry and without one: every quantile the ensemble reports is the same double.
  const std::vector<HistEntry> whole{{10, 5}, {20, 20}, {30, 5}};
  std::vector<HistEntry> split, scratch;
  merge_histogram(split, whole, scratch, /*max_count=*/4);
  ASSERT_GT(split.size(), whole.size());
  ASSERT_EQ(total(split), 30u);
  const double lo = 0.5, hi = 3.0;
  for (const double q : {0.05, 0.2, 0.5, 0.8, 0.95})
    EXPECT_EQ(histogram_quantile(split, 30, q, lo, hi), histogram_quantile(whole, 30, q, lo, hi))
        << q;
  // The median is inside bin 20 (values 10^(20/100) to 10^(21/100)), the 5 % quantile in bin 10.
  const double median = histogram_quantile(whole, 30, 0.5, lo, hi);
  EXPECT_GT(median, std::pow(10.0, 0.20));
  EXPECT_LT(median, std::pow(10.0, 0.21));
  EXPECT_LT(histogram_quantile(whole, 30, 0.05, lo, hi), std::pow(10.0, 0.11));
  EXPECT_TRUE(std::isnan(histogram_quantile(whole, 0, 0.5, lo, hi)));
}

}  // namespace
