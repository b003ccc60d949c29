#include "cmkf/montecarlo/recorded_data.hpp"

#include <cmath>
#include <utility>

#include "cmkf/format/csv.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/format/sha256.hpp"
#include "cmkf/format/text_file.hpp"
#include "input_bounds.hpp"

namespace cmkf::mc {

namespace {

// Checks strictly increasing, uniform times in column 0; returns dt.
double check_times(const io::CsvTable& t) {
  if (t.rows.size() < 2)
    throw io::InputError(t.path, t.lines.empty() ? 1 : t.lines.back(),
                         fmt::format("need at least 2 data rows, got {}", t.rows.size()));
  for (std::size_t i = 1; i < t.rows.size(); ++i)
    if (!(t.rows[i][0] > t.rows[i - 1][0]))
      throw io::InputError(t.path, t.lines[i],
                           fmt::format("time {} does not increase (previous row {})", t.rows[i][0],
                                       t.rows[i - 1][0]));
  const double t0 = t.rows.front()[0];
  const double dt = (t.rows.back()[0] - t0) / static_cast<double>(t.rows.size() - 1);
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    const double expected = t0 + static_cast<double>(i) * dt;
    if (std::abs(t.rows[i][0] - expected) > kTimeTolerance * dt)
      throw io::InputError(t.path, t.lines[i],
                           fmt::format("time {} is not uniform: expected {} (dt = {}, tolerance "
                                       "{:.1e} dt)",
                                       t.rows[i][0], expected, dt, kTimeTolerance));
  }
  return dt;
}

// Magnitude bounds of the recorded columns (README, "What is validated"): far beyond any
// accelerometer or fix receiver of the seed's kind, and small enough that the filter's squares
// and covariances stay finite. A delta-v of 1e300 used to give states near 1e298 and a null
// S_v estimate with exit 0.
struct ColumnBound {
  std::size_t column;
  double bound;
  const char* unit;
};
using detail::kMaxTime;  // s (input_bounds.hpp)
constexpr ColumnBound kImuBounds[] = {{0, kMaxTime, "s"}, {1, 1e6, "m/s"}, {2, 1e6, "m/s"}};
constexpr ColumnBound kFixBounds[] = {
    {0, kMaxTime, "s"}, {1, 1e12, "m"}, {2, 1e8, "m/s"}, {3, 1e12, "m"}, {4, 1e8, "m/s"}};

template <std::size_t K>
void check_bounds(const io::CsvTable& t, const ColumnBound (&bounds)[K]) {
  for (std::size_t i = 0; i < t.rows.size(); ++i)
    for (const ColumnBound& b : bounds)
      if (std::abs(t.rows[i][b.column]) > b.bound)
        throw io::InputError(t.path, t.lines[i],
                             fmt::format("column '{}': {} is beyond +-{:g} {}, the bound that "
                                         "keeps the filter's arithmetic finite",
                                         t.header[b.column], t.rows[i][b.column], b.bound, b.unit));
}

// The IMU table with its header, bounds and times checked; its dt.
std::pair<io::CsvTable, double> imu_table(const std::string& text, const std::string& path) {
  io::CsvTable imu = io::parse_csv(text, path, {"t", "dv_x", "dv_y"});
  check_bounds(imu, kImuBounds);
  const double dt = check_times(imu);
  return {std::move(imu), dt};
}

}  // namespace

ImuRecording read_imu(const std::string& imu_path) {
  return parse_imu(io::read_text_file(imu_path), imu_path);
}

ImuRecording parse_imu(const std::string& imu_text, const std::string& imu_path) {
  const auto [imu, dt] = imu_table(imu_text, imu_path);
  ImuRecording r;
  r.dt = dt;
  r.sha256 = io::sha256_hex(imu_text);
  r.dv.reserve(imu.rows.size());
  for (const auto& row : imu.rows) r.dv.emplace_back(row[1], row[2]);
  return r;
}

RecordedData read_recorded_data(const std::string& imu_path, const std::string& fixes_path) {
  const std::string imu_text = io::read_text_file(imu_path);
  return parse_recorded_data(imu_text, imu_path, io::read_text_file(fixes_path), fixes_path);
}

RecordedData parse_recorded_data(const std::string& imu_text, const std::string& imu_path,
                                 const std::string& fixes_text, const std::string& fixes_path) {
  const auto [imu, dt_imu] = imu_table(imu_text, imu_path);
  const io::CsvTable fix = io::parse_csv(fixes_text, fixes_path, {"t", "r_x", "v_x", "r_y", "v_y"});
  check_bounds(fix, kFixBounds);
  const double dt_fix = check_times(fix);
  if (std::abs(dt_imu - dt_fix) > kTimeTolerance * dt_fix)
    throw io::InputError(
        fixes_path, fix.lines.front(),
        fmt::format("fix period {} s differs from the IMU period {} s", dt_fix, dt_imu));
  if (fix.rows.size() != imu.rows.size() && fix.rows.size() != imu.rows.size() + 1)
    throw io::InputError(fixes_path, fix.lines.back(),
                         fmt::format("{} fixes for {} IMU rows: expected as many or one more",
                                     fix.rows.size(), imu.rows.size()));
  for (std::size_t i = 0; i < imu.rows.size(); ++i)
    if (std::abs(imu.rows[i][0] - fix.rows[i][0]) > kTimeTolerance * dt_fix)
      throw io::InputError(imu_path, imu.lines[i],
                           fmt::format("IMU time {} has no fix at the same time ({}:{} has {})",
                                       imu.rows[i][0], fixes_path, fix.lines[i], fix.rows[i][0]));
  RecordedData d;
  d.dt = dt_fix;
  for (std::size_t i = 0; i < fix.rows.size(); ++i) {
    const auto& r = fix.rows[i];
    d.t.push_back(r[0]);
    d.z.emplace_back(r[1], r[2], r[3], r[4]);
  }
  // With equal counts the last IMU row has no closing fix and is not used.
  const std::size_t nu = fix.rows.size() - 1;
  for (std::size_t i = 0; i < nu; ++i) d.u.emplace_back(imu.rows[i][1], imu.rows[i][2]);
  return d;
}

}  // namespace cmkf::mc
