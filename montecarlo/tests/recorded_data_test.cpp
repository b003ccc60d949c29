#include <fmt/format.h>
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "campaign_test_support.hpp"
#include "cmkf/error.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/montecarlo/recorded_data.hpp"

namespace {

namespace fs = std::filesystem;

// The recordings' files, written into a scratch folder of their own.
struct Files {
  cmkf::mc::testing::TempDir dir{"cmkf_rd", ""};
  std::string write(const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return (dir / name).string();
  }
};

std::string imu(int n, double dt = 0.1) {
  std::string s = "t,dv_x,dv_y\n";
  for (int i = 0; i < n; ++i) s += std::to_string(i * dt) + ",0.001,-0.002\n";
  return s;
}
std::string fixes(int n, double dt = 0.1) {
  std::string s = "t,r_x,v_x,r_y,v_y\n";
  for (int i = 0; i < n; ++i) s += std::to_string(i * dt) + ",0.5,0,0,0.15\n";
  return s;
}

void expect_error(Files& f, const std::string& imu_text, const std::string& fix_text,
                  const std::string& where, const std::string& frag) {
  const auto a = f.write("imu.csv", imu_text), b = f.write("fixes.csv", fix_text);
  try {
    (void)cmkf::mc::read_recorded_data(a, b);
    FAIL() << "accepted";
  } catch (const cmkf::io::InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(where + ": "), std::string::npos) << what;
    EXPECT_NE(what.find(frag), std::string::npos) << what;
  }
}

TEST(RecordedData, ReadsMatchedFiles) {
  Files f;
  const auto d =
      cmkf::mc::read_recorded_data(f.write("imu.csv", imu(10)), f.write("fixes.csv", fixes(11)));
  EXPECT_NEAR(d.dt, 0.1, 1e-12);
  EXPECT_EQ(d.z.size(), 11u);
  EXPECT_EQ(d.u.size(), 10u);
  // Equal counts: the last IMU row has no closing fix.
  const auto e =
      cmkf::mc::read_recorded_data(f.write("imu.csv", imu(10)), f.write("fixes.csv", fixes(10)));
  EXPECT_EQ(e.u.size(), 9u);
}

TEST(RecordedData, RejectsBadTiming) {
  Files f;
  std::string bad = imu(5);
  bad.replace(bad.find("0.300000"), 8, "0.200000");
  expect_error(f, bad, fixes(6), "imu.csv:5", "does not increase");
  std::string jitter = imu(5);
  jitter.replace(jitter.find("0.300000"), 8, "0.310000");
  expect_error(f, jitter, fixes(6), "imu.csv:5", "not uniform");
  expect_error(f, imu(5), fixes(8), "fixes.csv:8", "is beyond the 5 IMU rows");
  expect_error(f, imu(5, 0.1), fixes(6, 0.15), "fixes.csv:3", "is not at an IMU time");
  expect_error(f, imu(1), fixes(2), "imu.csv:2", "at least 2 data rows");
  std::string shifted = "t,r_x,v_x,r_y,v_y\n";
  for (int i = 0; i < 6; ++i) shifted += std::to_string(0.05 + i * 0.1) + ",0.5,0,0,0.15\n";
  expect_error(f, imu(5), shifted, "imu.csv:2", "has no fix at the same time");
  std::string early = "t,r_x,v_x,r_y,v_y\n-0.05,0.5,0,0,0.15\n";
  for (int i = 1; i < 6; ++i) early += std::to_string(i * 0.1) + ",0.5,0,0,0.15\n";
  expect_error(f, imu(5), early, "fixes.csv:2", "is not at the first IMU time");
}

// A fix every k-th IMU row (a 100 Hz IMU with 10 Hz fixes): fix j closes IMU rows
// (j - 1) k .. j k - 1; rows after the last fix number at most k.
TEST(RecordedData, ReadsFixesAtEveryKthImuRow) {
  Files f;
  const auto d = cmkf::mc::read_recorded_data(f.write("imu.csv", imu(40, 0.01)),
                                              f.write("fixes.csv", fixes(5, 0.1)));
  EXPECT_NEAR(d.dt, 0.01, 1e-12);
  EXPECT_EQ(d.measure_every, 10);
  EXPECT_EQ(d.z.size(), 5u);
  EXPECT_EQ(d.u.size(), 40u);
  const auto e = cmkf::mc::read_recorded_data(f.write("imu.csv", imu(49, 0.01)),
                                              f.write("fixes.csv", fixes(5, 0.1)));
  EXPECT_EQ(e.u.size(), 40u);  // 9 rows after the last fix: not used
  // Eleven rows or more after the last fix: the fixes do not cover the recording.
  expect_error(f, imu(51, 0.01), fixes(5, 0.1), "fixes.csv:6",
               "the last fix is at IMU row 40 of 51");
  // Fixes beyond the IMU rows.
  expect_error(f, imu(35, 0.01), fixes(5, 0.1), "fixes.csv:6", "is beyond the 35 IMU rows");
}

std::string fixes_at(const std::vector<double>& times) {
  std::string s = "t,r_x,v_x,r_y,v_y\n";
  for (double t : times) s += fmt::format("{:.12g},0.5,0,0,0.15\n", t);
  return s;
}

// Fixes at any IMU times: the grid is every k-th row with k the gcd of the fixes' steps, and
// the epochs without a fix are missing, delivered in time order between the IMU rows.
TEST(RecordedData, AFixMissingFromTheGridIsAGapNotAnError) {
  Files f;
  const auto layout = [&](const std::string& imu_text, const std::string& fix_text) {
    return cmkf::mc::Recording::open(f.write("imu.csv", imu_text), f.write("fixes.csv", fix_text))
        .layout();
  };
  // 10 Hz fixes over a 100 Hz IMU with the fourth fix missing (line 5 follows the gap).
  const auto g = layout(imu(50, 0.01), fixes_at({0.0, 0.1, 0.2, 0.4, 0.5}));
  EXPECT_EQ(g.measure_every, 10);
  EXPECT_EQ(g.fixes, 5);
  EXPECT_EQ(g.epochs, 6);
  EXPECT_EQ(g.missing_fixes, 1);
  EXPECT_EQ(g.first_gap_line, 5);
  EXPECT_NEAR(g.first_gap_t, 0.3, 1e-12);
  EXPECT_EQ(g.steps, 50);
  // Irregular fixes (steps 0, 20, 30, 50): the grid is every 10th row, two epochs missing.
  const auto irregular = layout(imu(50, 0.01), fixes_at({0.0, 0.2, 0.3, 0.5}));
  EXPECT_EQ(irregular.measure_every, 10);
  EXPECT_EQ(irregular.missing_fixes, 2);
  EXPECT_EQ(irregular.first_gap_line, 3);
  // Steps 0, 6, 10: gcd 2.
  const auto fine = layout(imu(10, 0.01), fixes_at({0.0, 0.06, 0.1}));
  EXPECT_EQ(fine.measure_every, 2);
  EXPECT_EQ(fine.epochs, 6);
  EXPECT_EQ(fine.missing_fixes, 3);
  // Without a gap the layout is the periodic one.
  const auto periodic = layout(imu(40, 0.01), fixes(5, 0.1));
  EXPECT_EQ(periodic.missing_fixes, 0);
  EXPECT_EQ(periodic.first_gap_line, 0);

  // The replay: every IMU row once, the fixes at their epochs, the gaps between.
  const auto rec = cmkf::mc::Recording::open(f.write("imu.csv", imu(50, 0.01)),
                                             f.write("fixes.csv", fixes_at({0.0, 0.2, 0.3, 0.5})));
  std::vector<std::string> events;
  int rows = 0;
  rec.replay({[&](std::int64_t e, double, const Eigen::Vector4d&) {
                events.push_back(fmt::format("fix {} after {}", e, rows));
              },
              [&](const Eigen::Vector2d&) { ++rows; },
              [&](std::int64_t e, double t) {
                events.push_back(fmt::format("missing {} at {:.2f} after {}", e, t, rows));
              }});
  EXPECT_EQ(events, (std::vector<std::string>{"fix 0 after 0", "missing 1 at 0.10 after 10",
                                              "fix 2 after 20", "fix 3 after 30",
                                              "missing 4 at 0.40 after 40", "fix 5 after 50"}));
  // A replay that cannot take a gap is refused, not fed a shifted record.
  EXPECT_THROW(
      rec.replay(
          {[](std::int64_t, double, const Eigen::Vector4d&) {}, [](const Eigen::Vector2d&) {}, {}}),
      cmkf::Error);
  // The in-memory form keeps each fix's epoch.
  const auto d = cmkf::mc::read_recorded_data(f.write("imu.csv", imu(50, 0.01)),
                                              f.write("fixes.csv", fixes_at({0.0, 0.2, 0.3, 0.5})));
  EXPECT_EQ(d.epoch, (std::vector<std::int64_t>{0, 2, 3, 5}));
  EXPECT_EQ(d.u.size(), 50u);

  // What stays an error: a fix between IMU times, two fixes at one IMU time.
  expect_error(f, imu(50, 0.01), fixes_at({0.0, 0.1, 0.155, 0.3}), "fixes.csv:4",
               "is not at an IMU time");
  expect_error(f, imu(50, 0.01), fixes_at({0.0, 0.1, 0.1000000001, 0.3}), "fixes.csv:4",
               "at the same IMU time");
}

// A file rewritten between the validation and the estimation passes is refused, not estimated
// from a mixture of its versions.
TEST(RecordedData, AFileThatChangesBetweenPassesIsRefused) {
  Files f;
  const auto rec = cmkf::mc::Recording::open(f.write("imu.csv", imu(10)),
                                             f.write("fixes.csv", fixes(11)));
  std::string changed = imu(10);
  changed.replace(changed.find("0.001"), 5, "0.002");
  f.write("imu.csv", changed);
  try {
    rec.replay(
        {[](std::int64_t, double, const Eigen::Vector4d&) {}, [](const Eigen::Vector2d&) {}, {}});
    FAIL() << "replayed a changed file";
  } catch (const cmkf::io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("changed while it was being read"), std::string::npos)
        << e.what();
  }
}

// Values whose squares would overflow the filter (a delta-v of 1e300 used to exit 0 with
// states near 1e298), located at their row.
TEST(RecordedData, RejectsValuesBeyondTheirBounds) {
  Files f;
  std::string huge_dv = imu(5);
  huge_dv.replace(huge_dv.find("0.001", huge_dv.find("0.300000")), 5, "1e300");
  expect_error(f, huge_dv, fixes(6), "imu.csv:5", "column 'dv_x': 1e+300 is beyond");
  std::string huge_r = fixes(6);
  huge_r.replace(huge_r.find(",0.5,", huge_r.find("0.100000")), 5, ",1e13,");
  expect_error(f, imu(5), huge_r, "fixes.csv:3", "column 'r_x'");
}

}  // namespace

// The recording is read in several passes: a pipe is read to its end by the first and is empty
// for the second, and opening a FIFO blocks until a writer appears. Both, and a character
// device, are refused at PATH:0 before they are opened.
TEST(RecordedData, AnInputThatCannotBeReadTwiceIsRefusedBeforeItIsOpened) {
  Files f;
  const std::string fix = f.write("fixes.csv", fixes(11));
  const std::string frag =
      "not a regular file (a pipe or FIFO cannot be read in the several passes estimate makes; "
      "write it to a file first)";
  const auto expect_refused = [&](const std::string& imu_path, const std::string& fix_path,
                                  const std::string& where) {
    try {
      (void)cmkf::mc::read_recorded_data(imu_path, fix_path);
      ADD_FAILURE() << "accepted " << where;
    } catch (const cmkf::io::InputError& e) {
      EXPECT_EQ(e.file(), where);
      EXPECT_EQ(e.line(), 0);
      EXPECT_EQ(e.reason(), frag) << e.what();
    }
  };
  // A pipe holding a valid IMU file (as `<(cat imu.csv)` gives it): without the check, the
  // second pass would read it as empty.
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const std::string text = imu(10);
  ASSERT_EQ(::write(fds[1], text.data(), text.size()), static_cast<ssize_t>(text.size()));
  ::close(fds[1]);
  expect_refused(fmt::format("/dev/fd/{}", fds[0]), fix, fmt::format("/dev/fd/{}", fds[0]));
  ::close(fds[0]);
  // A FIFO: refused by its type, so the call returns instead of blocking in open().
  const fs::path fifo = f.dir / "fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  expect_refused(f.write("imu.csv", imu(10)), fifo.string(), fifo.string());
  expect_refused("/dev/null", fix, "/dev/null");
}
