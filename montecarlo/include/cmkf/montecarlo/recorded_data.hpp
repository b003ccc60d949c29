#pragma once
/// @file recorded_data.hpp
/// Recorded IMU and fix files for `cmkf estimate`:
///   imu.csv    t,dv_x,dv_y          delta-v accumulated over [t, t+dt), m/s
///   fixes.csv  t,r_x,v_x,r_y,v_y    position/velocity fix at t, m and m/s
/// Times strictly increasing and uniform: |t_i - (t_0 + i dt)| <= kTimeTolerance * dt with
/// dt = (t_last - t_0)/(rows - 1); IMU row k and fix row k must carry the same time (same
/// tolerance). The fix file has as many rows as the IMU file or one more (the fix at the end of
/// the last IMU interval).
#include <string>
#include <vector>

#include "cmkf/types.hpp"

namespace cmkf::mc {

/// Relative tolerance on timestamps (1e-6 of dt: 0.1 us at 10 Hz; generous for printed times).
inline constexpr double kTimeTolerance = 1e-6;

struct RecordedData {
  double dt = 0.0;
  std::vector<double> t;           ///< fix times t_0 .. t_K
  std::vector<Eigen::Vector2d> u;  ///< u_0 .. u_{K-1}
  std::vector<Eigen::Vector4d> z;  ///< z_0 .. z_K
};

/// An IMU file alone (`cmkf allan`): the same header, bounds and uniform-time checks.
struct ImuRecording {
  double dt = 0.0;                  ///< s, from the timestamps
  std::vector<Eigen::Vector2d> dv;  ///< delta-v of rows 0 .. n-1, m/s
  std::string sha256;               ///< of the bytes parsed (the outputs record it)
};
/// @throws io::InputError at the offending file and line.
ImuRecording read_imu(const std::string& imu_path);
ImuRecording parse_imu(const std::string& imu_text, const std::string& imu_path);

/// @throws io::InputError at the offending file and line.
RecordedData read_recorded_data(const std::string& imu_path, const std::string& fixes_path);
/// The same from the files' text (the paths name them in messages).
RecordedData parse_recorded_data(const std::string& imu_text, const std::string& imu_path,
                                 const std::string& fixes_text, const std::string& fixes_path);

}  // namespace cmkf::mc
