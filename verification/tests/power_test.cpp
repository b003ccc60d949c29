#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "cmkf/format/input_error.hpp"
#include "cmkf/verification/power.hpp"
#include "verify_test_util.hpp"

namespace {

using cmkf::verification::PowerRecord;

TEST(Power, SummarisesRatesWithExactIntervals) {
  std::vector<PowerRecord> r;
  for (int i = 0; i < 100; ++i) r.push_back({"correct", 1.0, "correct", 1u + i, 50, 600, i == 7});
  for (int i = 0; i < 20; ++i) r.push_back({"R", 2.0, "R x2", 1u + i, 50, 600, true});
  for (int i = 0; i < 20; ++i) r.push_back({"R", 1.1, "R x1.1", 1u + i, 50, 600, i < 5});
  const auto s = cmkf::verification::summarize_power(r, 0.01);
  EXPECT_EQ(s.false_alarm.campaigns, 100);
  EXPECT_EQ(s.false_alarm.alarms, 1);
  EXPECT_DOUBLE_EQ(s.false_alarm.rate, 0.01);
  EXPECT_NEAR(s.false_alarm.upper, 0.0545, 1e-4);  // Clopper-Pearson 1/100
  ASSERT_EQ(s.classes.size(), 2u);
  EXPECT_EQ(s.classes[0].rate, 1.0);
  EXPECT_NEAR(s.classes[0].lower, 0.8316, 1e-4);  // 20/20
  EXPECT_EQ(s.classes[1].alarms, 5);
  ASSERT_EQ(s.smallest_detected.size(), 1u);
  EXPECT_EQ(s.smallest_detected[0].magnitude, 2.0);
  EXPECT_EQ(s.to_json()["classes"][1]["detections"], 5);
}

TEST(Power, EveryCorrectFilterIsAFalseAlarmCell) {
  // The fixed filter ("correct") and the adaptive one at the true model ("correct_ml"): each a
  // false-alarm rate of its own, neither a fault class.
  std::vector<PowerRecord> r;
  for (int i = 0; i < 400; ++i)
    r.push_back({"correct", 1.0, "correct filter", 1u + i, 50, 600, i % 100 == 0});
  for (int i = 0; i < 400; ++i)
    r.push_back({"correct_ml", 1.0, "correct adaptive filter (ml)", 1u + i, 50, 600, i < 6});
  for (int i = 0; i < 10; ++i) r.push_back({"R", 2.0, "R x2", 1u + i, 50, 600, true});
  const auto s = cmkf::verification::summarize_power(r, 0.01);
  ASSERT_EQ(s.false_alarms.size(), 2u);
  EXPECT_EQ(s.false_alarm.alarms, 4);
  EXPECT_EQ(s.false_alarms[1].fault_class, "correct_ml");
  EXPECT_EQ(s.false_alarms[1].alarms, 6);
  EXPECT_DOUBLE_EQ(s.false_alarms[1].rate, 0.015);
  ASSERT_EQ(s.classes.size(), 1u);
  const auto j = s.to_json();
  EXPECT_EQ(j["false_alarms"][1]["label"], "correct adaptive filter (ml)");
  EXPECT_EQ(j["false_alarm"]["alarms"], 4);
}

TEST(Power, ThresholdsAreInterpolatedInLogMagnitude) {
  // R above 1: 10/100 at x1.01, 60/100 at x1.02, 100/100 at x1.05, 100/100 at x2. Below 1: 100 at
  // x0.95 already (at most). S_v above 1: never detected (not reached).
  std::vector<PowerRecord> r;
  const auto add = [&](const char* cls, double m, int detected) {
    for (int i = 0; i < 100; ++i) r.push_back({cls, m, "x", 1u + i, 50, 600, i < detected});
  };
  add("R", 2.0, 100);
  add("R", 1.02, 60);
  add("R", 1.01, 10);
  add("R", 1.05, 100);
  add("R", 0.95, 100);
  add("S_v", 1.2, 3);
  const auto s = cmkf::verification::summarize_power(r, 0.01);
  ASSERT_EQ(s.thresholds.size(), 6u);  // (R above, R below, S_v above) x (0.5, 0.99)
  const auto& half = s.thresholds[0];
  EXPECT_EQ(half.fault_class, "R");
  EXPECT_EQ(half.direction, "above");
  EXPECT_EQ(half.level, 0.5);
  EXPECT_EQ(half.status, "interpolated");
  // log m = log 1.01 + (0.5 - 0.1) / (0.6 - 0.1) (log 1.02 - log 1.01)
  EXPECT_NEAR(std::log(half.magnitude), std::log(1.01) + 0.8 * (std::log(1.02) - std::log(1.01)),
              1e-12);
  EXPECT_LT(half.low, half.magnitude);
  EXPECT_GT(half.high, half.magnitude);
  const auto& high = s.thresholds[1];
  EXPECT_EQ(high.level, 0.99);
  EXPECT_GT(high.magnitude, 1.02);
  EXPECT_LT(high.magnitude, 1.05);
  EXPECT_EQ(s.thresholds[2].direction, "below");
  EXPECT_LE(s.thresholds[2].low, s.thresholds[2].high);
  EXPECT_EQ(s.thresholds[2].status, "at most");
  EXPECT_EQ(s.thresholds[2].magnitude, 0.95);
  EXPECT_EQ(s.thresholds[4].fault_class, "S_v");
  EXPECT_EQ(s.thresholds[4].status, "not reached");
  const auto j = s.to_json();
  EXPECT_TRUE(j["thresholds"][4]["magnitude"].is_null());
  EXPECT_EQ(j["thresholds"][0]["status"], "interpolated");
}

TEST(Power, ResultsFileIsValidated) {
  const auto p = std::filesystem::temp_directory_path() / ("cmkf_pw_" + std::to_string(::getpid()));
  auto expect = [&](const std::string& text, const std::string& where) {
    cmkf::verification::testing::expect_read_error(p, text, where, [](const std::string& file) {
      (void)cmkf::verification::read_power_results(file);
    });
  };
  const std::string h = "class,magnitude,label,seed,runs,duration,failed\n";
  expect("class,x\n", ":1: wrong header");
  expect(h + "R,2,R x2,1,50,600\n", ":2: expected 7 cells");
  expect(h + "R,abc,R x2,1,50,600,0\n", ":2:");
  expect(h + "R,2,R x2,1,50,600,3\n", ":2: failed must be 0 or 1");
  expect(h + "R,-2,R x2,1,50,600,1\n", ":2: magnitude must be > 0");
  expect(h + "R,abc,R x2,1,50,600,0\n", "column 'magnitude'");  // named, not 'm'
  expect(h + "R,2,R x2,1,1e300,600,0\n", ":2: runs must be a whole number");
  expect(h + "R,2,R x2,1,0,600,0\n", ":2: runs must be a whole number");
  expect(h + "R,2,R x2,1.5,50,600,0\n", ":2: seed must be a whole number");
  expect(h, ":1: no results");  // a header alone is no campaign, not a 0/0 rate
  std::ofstream(p) << h << "correct,1,ok,5,50,600,0\n";
  EXPECT_EQ(cmkf::verification::read_power_results(p.string()).size(), 1u);
  std::filesystem::remove(p);
}

}  // namespace
