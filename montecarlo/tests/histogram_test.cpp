// The fold's run-length histograms (ensemble.csv's theta quantiles): merging is exact integer
// addition whatever the entry limit, and a bin split over several entries gives the quantile of
// the bin held whole.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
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

namespace {

using cmkf::mc::detail::BinWindow;
using cmkf::mc::detail::kMaxHistCount;

std::vector<HistEntry> entries(const BinWindow& w) {
  std::vector<HistEntry> out;
  w.append_entries(out);
  return out;
}

TEST(BinWindow, CountsBinsOnBothSidesOfTheFirstAndListsThemIncreasing) {
  BinWindow w(16);
  std::vector<HistEntry> spill;
  EXPECT_TRUE(w.add(100, 2, spill));
  EXPECT_TRUE(w.add(95, 1, spill));   // widens to the left
  EXPECT_TRUE(w.add(108, 3, spill));  // and to the right
  EXPECT_TRUE(w.add(100, 4, spill));
  const std::vector<HistEntry> want{{95, 1}, {100, 6}, {108, 3}};
  EXPECT_EQ(entries(w), want);
  EXPECT_TRUE(spill.empty());
  EXPECT_LE(w.span(), 16u);
}

TEST(BinWindow, RefusesBinsOutsideItsWidthAndChangesNothing) {
  BinWindow w(8);
  std::vector<HistEntry> spill;
  ASSERT_TRUE(w.add(-3, 1, spill));
  EXPECT_FALSE(w.add(5, 1, spill)) << "9 bins from -3 to 5 in a window of 8";
  EXPECT_FALSE(w.add(-11, 1, spill));
  EXPECT_TRUE(w.add(4, 1, spill)) << "8 bins from -3 to 4";
  EXPECT_FALSE(w.add(std::numeric_limits<std::int32_t>::min(), 1, spill)) << "the lowest bin";
  EXPECT_FALSE(w.add(std::numeric_limits<std::int32_t>::max(), 1, spill));
  const std::vector<HistEntry> want{{-3, 1}, {4, 1}};
  EXPECT_EQ(entries(w), want);
  EXPECT_TRUE(spill.empty());
}

TEST(BinWindow, AFullBinLetsItsCountGoAsAnEntry) {
  constexpr std::uint32_t kMax = BinWindow::kMaxWindowCount;
  BinWindow w(8);
  std::vector<HistEntry> spill;
  ASSERT_TRUE(w.add(0, kMax - 1, spill));
  ASSERT_TRUE(w.add(0, 1, spill));
  EXPECT_TRUE(spill.empty()) << "exactly full";
  ASSERT_TRUE(w.add(0, 2, spill));
  EXPECT_EQ(spill, (std::vector<HistEntry>{{0, kMax}}));
  ASSERT_TRUE(w.add(1, kMax + 5, spill)) << "too large for a bin: spilled whole";
  ASSERT_TRUE(w.add(0, kMaxHistCount, spill));
  const std::vector<HistEntry> want_spill{{0, kMax}, {1, kMax + 5}, {0, 2}, {0, kMaxHistCount}};
  EXPECT_EQ(spill, want_spill);
  EXPECT_TRUE(entries(w).empty());
}

// What the fold does with a cell: the window takes what it can, a run-length list the rest;
// merged, they are the histogram of all the values.
TEST(BinWindow, WithARunLengthListForTheRestHoldsEveryValue) {
  std::vector<HistEntry> all, rest, scratch;
  BinWindow w(4);
  const std::vector<HistEntry> values{{10, 1}, {12, 2}, {30, 1},      {9, 1},      {13, 1},
                                      {10, 3}, {7, 1},  {12, 0xFFFF}, {12, 0xFFFF}};
  std::vector<HistEntry> spill;
  for (const HistEntry& v : values) {
    merge_histogram(all, {v}, scratch);
    if (!w.add(v.first, v.second, spill)) merge_histogram(rest, {v}, scratch);
  }
  std::sort(spill.begin(), spill.end());
  merge_histogram(rest, spill, scratch);
  std::vector<HistEntry> window = entries(w);
  merge_histogram(rest, window, scratch);
  EXPECT_EQ(rest, all);
  EXPECT_EQ(total(rest), 10u + 2u * 0xFFFF);
}

}  // namespace
