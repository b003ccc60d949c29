// RowReducer (recording_inputs.hpp): a short table is kept whole; a long one, streamed, keeps a
// bounded number of rows that hold every run's first, last, lowest, highest and first undefined
// value of each series, so the figure's lines reach the same extremes.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "recording_inputs.hpp"

namespace {

using cmkf::reports::detail::RowReducer;

TEST(RowReducer, KeepsEveryRowOfAShortTable) {
  const std::uintmax_t n = RowReducer::kKeepAll;
  RowReducer r(n, {[](const std::vector<double>& row) { return row[1]; }});
  for (std::uintmax_t i = 0; i < n; ++i) {
    const auto x = static_cast<double>(i);
    r.add({x, std::sin(0.01 * x)});
  }
  EXPECT_FALSE(r.reduces());
  const auto kept = r.finish();
  ASSERT_EQ(kept.size(), n);
  EXPECT_EQ(kept[12345][1], std::sin(0.01 * 12345));
}

TEST(RowReducer, ALongTableKeepsBoundedRowsWithTheExtremesOfEachRun) {
  const std::uintmax_t n = 40 * RowReducer::kKeepAll;  // 5.2 million rows
  const auto value = [](std::uintmax_t i) {
    // A slow wave with one spike up, one down, and one undefined value.
    if (i == 3'000'001) return 50.0;
    if (i == 4'100'017) return -70.0;
    if (i == 2'222'222) return std::numeric_limits<double>::quiet_NaN();
    return std::sin(1e-5 * static_cast<double>(i));
  };
  RowReducer r(n, {[](const std::vector<double>& row) { return row[1]; }});
  std::vector<double> row(2);
  for (std::uintmax_t i = 0; i < n; ++i) {
    row[0] = static_cast<double>(i);
    row[1] = value(i);
    r.add(row);
  }
  EXPECT_TRUE(r.reduces());
  const auto kept = r.finish();
  // At most first, last, lowest, highest and first undefined per run.
  EXPECT_LE(kept.size(), 5 * RowReducer::kBuckets);
  EXPECT_GE(kept.size(), 2 * RowReducer::kBuckets);
  bool up = false, down = false, gap = false;
  for (std::size_t i = 0; i < kept.size(); ++i) {
    if (i > 0) {
      ASSERT_LT(kept[i - 1][0], kept[i][0]) << "rows out of order or repeated";
    }
    const auto at = static_cast<std::uintmax_t>(kept[i][0]);
    ASSERT_TRUE(std::isnan(kept[i][1]) ? std::isnan(value(at)) : kept[i][1] == value(at));
    up = up || at == 3'000'001;
    down = down || at == 4'100'017;
    gap = gap || at == 2'222'222;
  }
  EXPECT_TRUE(up && down && gap) << "an extreme or the undefined value was dropped";
  EXPECT_EQ(kept.front()[0], 0.0);
  EXPECT_EQ(kept.back()[0], static_cast<double>(n - 1));
}

}  // namespace
