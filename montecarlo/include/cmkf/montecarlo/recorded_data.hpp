#pragma once
/// @file recorded_data.hpp
/// Recorded IMU and fix files for `cmkf estimate` (README, "File formats"):
///   imu.csv    t,dv_x,dv_y          delta-v accumulated over [t, t+dt), m/s
///   fixes.csv  t,r_x,v_x,r_y,v_y    position/velocity fix at t, m and m/s
/// IMU times strictly increasing and uniform: |t_i - (t_0 + i dt)| <= kTimeTolerance * dt with
/// dt = (t_last - t_0)/(rows - 1). Fixes at every k-th IMU time: the fix
/// period (the first two fix times' interval) is a whole multiple k >= 1 of dt, and fix j lies at
/// t_0 + j k dt (the same tolerance; the first fix at the first IMU row). The fixes cover the
/// IMU rows: at most k rows follow the last fix's time (for k = 1: as many fixes as IMU rows or
/// one more). Fix j closes the IMU rows (j - 1) k .. j k - 1. The filter's base step is the fix
/// times' span over the IMU rows they cover, (t_J - t_0) / (J k).
///
/// A Recording is validated completely, in streaming passes over both files, before any of its
/// values is used, and replayed in a further pass: memory does not grow with the number of rows.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "cmkf/types.hpp"

namespace cmkf::mc {

/// Relative tolerance on timestamps (1e-6 of dt: 0.1 us at 10 Hz; generous for printed times).
inline constexpr double kTimeTolerance = 1e-6;

/// What validation found.
struct RecordingLayout {
  double dt = 0.0;        ///< the filter's base step, (t_J - t_0) / (J k), s
  int measure_every = 1;  ///< k: a fix every k-th IMU time
  double t0 = 0.0;        ///< time of the first IMU row and of the first fix, s
  std::int64_t imu_rows = 0;
  std::int64_t fixes = 0;                               ///< fixes used, z_0 .. z_J
  std::int64_t steps = 0;                               ///< IMU rows used, J k
  Eigen::Vector4d first_fix = Eigen::Vector4d::Zero();  ///< z_0 (the filter starts from it)
  std::string imu_sha256, fixes_sha256;                 ///< of the files' bytes
};

/// What a replay delivers, in time order: fix(0, t_0, z_0), then for j = 1..J the k IMU rows
/// imu(dv) of the interval, then fix(j, t_j, z_j).
struct RecordingVisitor {
  std::function<void(std::int64_t j, double t, const Eigen::Vector4d& z)> fix;
  std::function<void(const Eigen::Vector2d& dv)> imu;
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
  std::vector<double> t;           ///< fix times t_0 .. t_J
  std::vector<Eigen::Vector2d> u;  ///< IMU rows 0 .. J k - 1
  std::vector<Eigen::Vector4d> z;  ///< z_0 .. z_J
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
