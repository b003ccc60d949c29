#pragma once
/// @file recorded_data.hpp
/// Recorded IMU and fix files for `cmkf estimate` (docs/cli.md, "File formats"):
///   imu.csv    t,dv_x,dv_y          delta-v accumulated over [t, t+dt), m/s
///   fixes.csv  t,r_x,v_x,r_y,v_y    position/velocity fix at t, m and m/s
/// IMU times strictly increasing and uniform: |t_i - (t_0 + i dt)| <= kTimeTolerance * dt with
/// dt = (t_last - t_0)/(rows - 1). Fixes at any IMU times, matched by time (the same
/// tolerance), the first at the first IMU row, strictly increasing, at most
/// kMaxMeasureEvery rows apart. With n_i the IMU step of fix i, the fixes' grid is every k-th
/// IMU time, k = gcd(n_i): periodic fixes give their period, and an epoch of the grid without a
/// fix is a missing fix (a gap, or irregular fixes). The fixes cover the IMU rows: at most k
/// rows follow the last fix's time. The epoch e closes the IMU rows (e - 1) k .. e k - 1. The
/// filter's base step is the fix times' span over the IMU rows they cover, (t_last - t_0) /
/// (E k) with E the last fix's epoch.
///
/// A Recording is validated completely, in streaming passes over both files, before any of its
/// values is used, and replayed in a further pass: memory does not grow with the number of rows.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "cmkf/types.hpp"

namespace cmkf::mc {

/// The most IMU rows between two fixes (the lifted model of k steps is built once, docs/math.md,
/// "Multi-rate: the lifted system"; the model files' measure_every has the same bound).
inline constexpr std::int64_t kMaxMeasureEvery = 1000000;

/// Relative tolerance on timestamps (1e-6 of dt: 0.1 us at 10 Hz; generous for printed times).
inline constexpr double kTimeTolerance = 1e-6;

/// What validation found.
struct RecordingLayout {
  double dt = 0.0;        ///< the filter's base step, (t_J - t_0) / (J k), s
  int measure_every = 1;  ///< k: the fixes' grid is every k-th IMU time (gcd of their steps)
  double t0 = 0.0;        ///< time of the first IMU row and of the first fix, s
  std::int64_t imu_rows = 0;
  std::int64_t fixes = 0;          ///< fixes present (all used), z_0 first
  std::int64_t epochs = 0;         ///< epochs of the grid, 0 .. E: fixes + missing_fixes
  std::int64_t missing_fixes = 0;  ///< epochs of the grid without a fix
  long first_gap_line = 0;         ///< the fix after the first missing one (0: no gap)
  double first_gap_t = 0.0;        ///< the first missing fix's time, s
  std::int64_t steps = 0;          ///< IMU rows used, E k
  Eigen::Vector4d first_fix = Eigen::Vector4d::Zero();  ///< z_0 (the filter starts from it)
  std::string imu_sha256, fixes_sha256;                 ///< of the files' bytes
};

/// What a replay delivers, in time order: fix(0, t_0, z_0), then for each epoch e = 1..E the k
/// IMU rows imu(dv) of its interval, then fix(e, t_e, z_e), or missing(e, t_e) for an epoch
/// without a fix (t_e its grid time).
struct RecordingVisitor {
  std::function<void(std::int64_t e, double t, const Eigen::Vector4d& z)> fix;
  std::function<void(const Eigen::Vector2d& dv)> imu;
  /// Required when the layout has missing fixes (replay throws at the gap otherwise).
  std::function<void(std::int64_t e, double t)> missing;
};

class Recording {
 public:
  /// Validates the two files. @throws io::InputError at the offending file and line.
  static Recording open(const std::string& imu_path, const std::string& fixes_path);
  /// The same from the files' text (tests, fuzzing); the paths name them in messages. The
  /// texts are copied.
  static Recording from_text(std::string imu_text, const std::string& imu_path,
                             std::string fixes_text, const std::string& fixes_path);

  const RecordingLayout& layout() const { return layout_; }
  const std::string& imu_path() const { return imu_path_; }
  const std::string& fixes_path() const { return fixes_path_; }

  /// Reads the files again and delivers their rows. @throws io::InputError if a file's bytes
  /// differ from the validated ones (changed while it was being read).
  void replay(const RecordingVisitor& v) const;

 private:
  Recording() = default;
  void validate();

  std::string imu_path_, fixes_path_;
  std::string imu_text_, fixes_text_;  // held only for from_text
  bool in_memory_ = false;
  RecordingLayout layout_;
};

/// A recording held in memory (tests, short recordings): the rows replay() delivers.
struct RecordedData {
  double dt = 0.0;                 ///< IMU period, s
  int measure_every = 1;           ///< k
  std::vector<double> t;           ///< the fixes' times
  std::vector<std::int64_t> epoch;  ///< the fixes' epochs on the grid (0 first)
  std::vector<Eigen::Vector2d> u;   ///< IMU rows 0 .. E k - 1
  std::vector<Eigen::Vector4d> z;   ///< the fixes
};
RecordedData read_recorded_data(const std::string& imu_path, const std::string& fixes_path);
RecordedData parse_recorded_data(const std::string& imu_text, const std::string& imu_path,
                                 const std::string& fixes_text, const std::string& fixes_path);

/// An IMU file alone (`cmkf allan`): the same header, bounds and uniform-time checks.
struct ImuRecording {
  double dt = 0.0;                  ///< s, from the timestamps
  std::vector<Eigen::Vector2d> dv;  ///< delta-v of rows 0 .. n-1, m/s
  std::string sha256;               ///< of the bytes parsed (the outputs record it)
};
/// @throws io::InputError at the offending file and line.
ImuRecording read_imu(const std::string& imu_path);
ImuRecording parse_imu(const std::string& imu_text, const std::string& imu_path);

}  // namespace cmkf::mc
