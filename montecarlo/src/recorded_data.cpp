// Recorded IMU and fix files (recorded_data.hpp): validated in streaming passes (values, bounds
// and increasing times; then uniform IMU times and fixes on the IMU grid, whose spacing needs
// the first pass's end), then replayed in a last pass. Every pass reads through io::CsvReader,
// whose memory does not grow with the file.
#include "cmkf/montecarlo/recorded_data.hpp"

#include <cmath>
#include <memory>
#include <numeric>
#include <sstream>
#include <utility>

#include "cmkf/error.hpp"
#include "cmkf/format/csv.hpp"
#include "cmkf/format/csv_reader.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/format/input_paths.hpp"
#include "cmkf/format/sha256.hpp"
#include "cmkf/format/text_file.hpp"
#include "input_bounds.hpp"
#include "recording_io.hpp"

namespace cmkf::mc {

namespace {

const std::vector<std::string> kImuHeader{"t", "dv_x", "dv_y"};
const std::vector<std::string> kFixHeader{"t", "r_x", "v_x", "r_y", "v_y"};

// Magnitude bounds of the recorded columns (docs/cli.md, "What is validated"): far beyond any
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

// One data row as the passes see it.
struct Row {
  const std::vector<double>* cells = nullptr;
  long line = 0;
};

// The first pass over one file: values within their bounds, times strictly increasing, at
// least two rows.
struct TimeSummary {
  std::int64_t rows = 0;
  double t0 = 0.0, t1 = 0.0, t2 = 0.0, t_last = 0.0;  // the first three times and the last
  long first_line = 0, last_line = 0;
};

template <std::size_t K, class Next>
TimeSummary scan_times(const std::string& path, const std::vector<std::string>& header,
                       const ColumnBound (&bounds)[K], Next&& next) {
  TimeSummary s;
  double previous = 0.0;
  for (Row r; next(r);) {
    const std::vector<double>& c = *r.cells;
    for (const ColumnBound& b : bounds)
      if (std::abs(c[b.column]) > b.bound)
        throw io::InputError(path, r.line,
                             fmt::format("column '{}': {} is beyond +-{:g} {}, the bound that "
                                         "keeps the filter's arithmetic finite",
                                         header[b.column], c[b.column], b.bound, b.unit));
    if (s.rows == 0) {
      s.t0 = c[0];
      s.first_line = r.line;
    } else if (!(c[0] > previous)) {
      throw io::InputError(
          path, r.line, fmt::format("time {} does not increase (previous row {})", c[0], previous));
    }
    if (s.rows == 1) s.t1 = c[0];
    if (s.rows == 2) s.t2 = c[0];
    previous = s.t_last = c[0];
    s.last_line = r.line;
    ++s.rows;
  }
  if (s.rows < 2)
    throw io::InputError(path, s.rows == 0 ? 1 : s.last_line,
                         fmt::format("need at least 2 data rows, got {}", s.rows));
  return s;
}

double spacing(const TimeSummary& s) { return (s.t_last - s.t0) / static_cast<double>(s.rows - 1); }

// The second pass over the IMU file: every time on the uniform grid.
template <class Next>
void check_uniform(const std::string& path, const TimeSummary& s, Next&& next) {
  const double dt = spacing(s);
  std::int64_t i = 0;
  for (Row r; next(r); ++i) {
    const double t = (*r.cells)[0], expected = s.t0 + static_cast<double>(i) * dt;
    if (std::abs(t - expected) > kTimeTolerance * dt)
      throw io::InputError(path, r.line,
                           fmt::format("time {} is not uniform: expected {} (dt = {}, tolerance "
                                       "{:.1e} dt)",
                                       t, expected, dt, kTimeTolerance));
  }
}

// A CsvReader as a row source for the passes.
auto rows_of(io::CsvReader& reader) {
  return [&reader](Row& r) {
    if (!reader.next()) return false;
    r = {&reader.row(), reader.line()};
    return true;
  };
}

}  // namespace

Recording Recording::open(const std::string& imu_path, const std::string& fixes_path) {
  // validate() and the replay read each file several times: a pipe would be empty on the
  // second pass and opening a FIFO blocks, so either is refused before it is opened.
  io::require_regular_file(imu_path, "estimate");
  io::require_regular_file(fixes_path, "estimate");
  Recording r;
  r.imu_path_ = imu_path;
  r.fixes_path_ = fixes_path;
  r.validate();
  return r;
}

Recording Recording::from_text(std::string imu_text, const std::string& imu_path,
                               std::string fixes_text, const std::string& fixes_path) {
  Recording r;
  r.imu_path_ = imu_path;
  r.fixes_path_ = fixes_path;
  r.imu_text_ = std::move(imu_text);
  r.fixes_text_ = std::move(fixes_text);
  r.in_memory_ = true;
  r.validate();
  return r;
}

namespace {

}  // namespace

void Recording::validate() {
  const auto imu = [&] {
    return detail::recording_reader(in_memory_, imu_text_, imu_path_, kImuHeader);
  };
  const auto fix = [&] {
    return detail::recording_reader(in_memory_, fixes_text_, fixes_path_, kFixHeader);
  };
  RecordingLayout& L = layout_;
  // Pass 1: each file on its own (a defect is located in the file that has it).
  io::CsvReader imu1 = imu();
  const TimeSummary si = scan_times(imu_path_, kImuHeader, kImuBounds, rows_of(imu1));
  L.imu_sha256 = imu1.sha256_hex();
  io::CsvReader fix1 = fix();
  const TimeSummary sf = scan_times(fixes_path_, kFixHeader, kFixBounds, rows_of(fix1));
  L.fixes_sha256 = fix1.sha256_hex();
  L.dt = spacing(si);
  L.t0 = si.t0;
  L.imu_rows = si.rows;
  L.fixes = sf.rows;

  // Pass 2: uniform IMU times, and every fix on the IMU grid. Fix i lies at IMU step n_i; the
  // grid of fix epochs is every k-th step with k the greatest common divisor of the n_i, so
  // that periodic fixes give their period and a gap leaves epochs without a fix (missing).
  io::CsvReader imu2 = imu();
  check_uniform(imu_path_, si, rows_of(imu2));
  detail::expect_same_bytes(imu2, L.imu_sha256);
  io::CsvReader fix2 = fix();
  std::int64_t i = 0, n_previous = 0, k = 0;
  for (Row r; rows_of(fix2)(r); ++i) {
    const std::vector<double>& c = *r.cells;
    const double t = c[0];
    const double steps = std::round((t - L.t0) / L.dt);
    if (i == 0) {
      L.first_fix = Eigen::Vector4d(c[1], c[2], c[3], c[4]);
      // The files do not line up. If the next fix is on the IMU grid, the first fix is the odd
      // one (the fix file's defect); otherwise every fix is off the IMU times, and the message
      // names the IMU row without a fix.
      const double next = std::round((sf.t1 - L.t0) / L.dt);
      const bool next_on_grid = std::abs(sf.t1 - (L.t0 + next * L.dt)) <= kTimeTolerance * L.dt;
      if (next_on_grid && std::abs(t - L.t0) > kTimeTolerance * L.dt)
        throw io::InputError(fixes_path_, r.line,
                             fmt::format("the first fix (t = {}) is not at the first IMU time {} "
                                         "({}:{}), though the next fix is on the IMU times: a "
                                         "recording starts with a fix at its first IMU row",
                                         t, L.t0, imu_path_, si.first_line));
      if (std::abs(t - L.t0) > kTimeTolerance * L.dt)
        throw io::InputError(imu_path_, si.first_line,
                             fmt::format("IMU time {} has no fix at the same time ({}:{} has {}): "
                                         "a recording starts with a fix at its first IMU row",
                                         L.t0, fixes_path_, r.line, t));
      continue;
    }
    const double on_grid = L.t0 + steps * L.dt;
    if (std::abs(t - on_grid) > kTimeTolerance * L.dt)
      throw io::InputError(fixes_path_, r.line,
                           fmt::format("fix time {} is not at an IMU time (nearest {}; IMU dt = "
                                       "{} s, tolerance {:.1e} dt): fixes are matched to IMU "
                                       "times",
                                       t, on_grid, L.dt, kTimeTolerance));
    // A fix at step n closes the IMU rows before it: at most one past the last row.
    if (steps > static_cast<double>(L.imu_rows))
      throw io::InputError(
          fixes_path_, r.line,
          fmt::format("fix time {} is beyond the {} IMU rows (they end at {}): "
                      "a fix closes the IMU rows before it",
                      t, L.imu_rows, L.t0 + static_cast<double>(L.imu_rows) * L.dt));
    const auto n = static_cast<std::int64_t>(steps);
    if (n == n_previous)
      throw io::InputError(fixes_path_, r.line,
                           fmt::format("fix time {} is at the same IMU time {} as the fix before "
                                       "it",
                                       t, on_grid));
    if (n - n_previous > kMaxMeasureEvery)
      throw io::InputError(fixes_path_, r.line,
                           fmt::format("fix time {} follows the fix before it by {} IMU rows; "
                                       "at most {} are supported",
                                       t, n - n_previous, kMaxMeasureEvery));
    k = std::gcd(k, n);
    n_previous = n;
  }
  detail::expect_same_bytes(fix2, L.fixes_sha256);
  L.measure_every = static_cast<int>(k);
  const std::int64_t E = n_previous / k;  // the last fix's epoch
  L.epochs = E + 1;
  L.missing_fixes = L.epochs - L.fixes;

  // The fixes cover the IMU rows: E k rows used, at most k after the last fix.
  if (L.imu_rows - E * k > k) {
    const std::int64_t expected = (L.imu_rows + k - 1) / k;  // the last epoch a fix should close
    throw io::InputError(
        fixes_path_, sf.last_line,
        fmt::format("the last fix is at IMU row {} of {}: with fixes on a grid of {} IMU rows "
                    "the last one is expected at row {} or later (the fixes cover the IMU rows)",
                    E * k, L.imu_rows, k, std::max<std::int64_t>(expected - 1, 1) * k));
  }
  L.steps = E * k;
  // The base step from the fix times' span (the same as the IMU times' to the tolerance): for
  // k = 1 the value the estimates have always used, so that they do not move by rounding.
  L.dt = (sf.t_last - sf.t0) / static_cast<double>(E * k);

  // Pass 3, only for a recording with gaps: where the first one is (for messages).
  if (L.missing_fixes > 0) {
    io::CsvReader fix3 = fix();
    std::int64_t expected_epoch = 0;
    for (Row r; rows_of(fix3)(r); ++expected_epoch) {
      const auto e = static_cast<std::int64_t>(
          std::round(((*r.cells)[0] - L.t0) / (L.dt * static_cast<double>(k))));
      if (e != expected_epoch) {
        L.first_gap_line = r.line;
        L.first_gap_t = L.t0 + static_cast<double>(expected_epoch * k) * L.dt;
        break;
      }
    }
  }
}

void Recording::replay(const RecordingVisitor& v) const {
  io::CsvReader imu = detail::recording_reader(in_memory_, imu_text_, imu_path_, kImuHeader);
  io::CsvReader fix = detail::recording_reader(in_memory_, fixes_text_, fixes_path_, kFixHeader);
  const auto changed = [](const io::CsvReader& r) {
    return io::InputError(r.source(), 0,
                          "the file changed while it was being read (fewer rows than "
                          "validated)");
  };
  // The epoch of each fix on the grid; the reader is one fix ahead of the replay.
  const double epoch_dt = layout_.dt * static_cast<double>(layout_.measure_every);
  std::int64_t next_epoch = 0;
  const auto read_fix = [&] {
    if (!fix.next()) throw changed(fix);
    next_epoch = static_cast<std::int64_t>(std::round((fix.row()[0] - layout_.t0) / epoch_dt));
  };
  const auto deliver = [&](std::int64_t e) {
    const auto& c = fix.row();
    v.fix(e, c[0], Eigen::Vector4d(c[1], c[2], c[3], c[4]));
  };
  read_fix();
  deliver(0);
  if (layout_.epochs > 1) read_fix();
  for (std::int64_t e = 1; e < layout_.epochs; ++e) {
    for (int i = 0; i < layout_.measure_every; ++i) {
      if (!imu.next()) throw changed(imu);
      v.imu(Eigen::Vector2d(imu.row()[1], imu.row()[2]));
    }
    if (e < next_epoch) {
      CMKF_ENSURE(static_cast<bool>(v.missing),
                  "replay() of a recording with missing fixes "
                  "needs a missing() callback");
      v.missing(e, layout_.t0 + static_cast<double>(e) * epoch_dt);
      continue;
    }
    deliver(e);
    if (e + 1 < layout_.epochs) read_fix();
  }
  while (imu.next()) {
  }
  while (fix.next()) {
  }
  detail::expect_same_bytes(imu, layout_.imu_sha256);
  detail::expect_same_bytes(fix, layout_.fixes_sha256);
}

namespace {

RecordedData collect(const Recording& rec) {
  RecordedData d;
  d.dt = rec.layout().dt;
  d.measure_every = rec.layout().measure_every;
  d.t.reserve(static_cast<std::size_t>(rec.layout().fixes));
  d.z.reserve(static_cast<std::size_t>(rec.layout().fixes));
  d.epoch.reserve(static_cast<std::size_t>(rec.layout().fixes));
  d.u.reserve(static_cast<std::size_t>(rec.layout().steps));
  rec.replay({[&](std::int64_t e, double t, const Eigen::Vector4d& z) {
                d.epoch.push_back(e);
                d.t.push_back(t);
                d.z.push_back(z);
              },
              [&](const Eigen::Vector2d& dv) { d.u.push_back(dv); }, [](std::int64_t, double) {}});
  return d;
}

}  // namespace

RecordedData read_recorded_data(const std::string& imu_path, const std::string& fixes_path) {
  return collect(Recording::open(imu_path, fixes_path));
}

RecordedData parse_recorded_data(const std::string& imu_text, const std::string& imu_path,
                                 const std::string& fixes_text, const std::string& fixes_path) {
  return collect(Recording::from_text(imu_text, imu_path, fixes_text, fixes_path));
}

ImuRecording read_imu(const std::string& imu_path) {
  return parse_imu(io::read_text_file(imu_path), imu_path);
}

ImuRecording parse_imu(const std::string& imu_text, const std::string& imu_path) {
  const io::CsvTable imu = io::parse_csv(imu_text, imu_path, kImuHeader);
  const auto table_rows = [&] {
    return [&imu, i = std::size_t{0}](Row& r) mutable {
      if (i == imu.rows.size()) return false;
      r = {&imu.rows[i], imu.lines[i]};
      ++i;
      return true;
    };
  };
  const TimeSummary s = scan_times(imu_path, kImuHeader, kImuBounds, table_rows());
  check_uniform(imu_path, s, table_rows());
  ImuRecording r;
  r.dt = spacing(s);
  r.sha256 = io::sha256_hex(imu_text);
  r.dv.reserve(imu.rows.size());
  for (const auto& row : imu.rows) r.dv.emplace_back(row[1], row[2]);
  return r;
}

}  // namespace cmkf::mc
