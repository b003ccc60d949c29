#pragma once
// The filter `cmkf estimate` runs over a recording (docs/cli.md, "Estimating from a recording"):
// with a fix at every IMU row, the seed's adaptive filter (its estimators as in the seed
// scenario's campaigns); with a fix every k > 1 IMU rows, the library's multi-rate filter, which
// propagates at the IMU rate and whose estimator works on the lifted system seen at the fixes
// (docs/math.md, "Multi-rate: the lifted system").
#include <limits>
#include <memory>
#include <string_view>

#include "cmkf/lti_model.hpp"
#include "cmkf/montecarlo/scenario.hpp"
#include "cmkf/noise_estimator.hpp"
#include "cmkf/types.hpp"

namespace cmkf::mc::detail {

class RecordingFilter {
 public:
  virtual ~RecordingFilter() = default;

  /// How the recording is fed: the fixes' grid, whether the grid has epochs without a fix, and
  /// the innovation gate (which does not choose the filter: a gate that edits no fix changes
  /// no number).
  struct Options {
    int measure_every = 1;
    bool skips_epochs = false;
    /// A fix whose NIS exceeds this is edited: the filter and the estimator skip it
    /// (docs/math.md, "Missing and edited measurements"). Infinite: no gate.
    double gate_threshold = std::numeric_limits<double>::infinity();
  };

  /// The filter of scenario `s` (dt the IMU period) started from the first fix z0: x0 = G z0
  /// and the seed's initial covariance (seed::initial_state_from_fix). With a fix at every IMU
  /// row and none missing, the seed's adaptive filter; otherwise the multi-rate filter on the
  /// fixes' grid. Either applies the gate after its prediction.
  /// @throws io::InputError `<configuration>:0` for a configuration the filter cannot run.
  static std::unique_ptr<RecordingFilter> make(const Scenario& s, const Options& options,
                                               const Eigen::Vector4d& z0);

  /// Propagates over one IMU interval with its delta-v.
  virtual void imu(const Eigen::Vector2d& dv) = 0;
  /// The innovation of an update: nu = z - H x^-, its covariance S and nu^T S^-1 nu.
  struct Innovation {
    Eigen::Vector4d nu = Eigen::Vector4d::Zero();
    Eigen::Matrix4d S = Eigen::Matrix4d::Identity();
    double nis = 0.0;
    bool edited = false;
  };
  /// Updates with the fix that closes the interval, unless the gate edits it (edited: the
  /// innovation is that of the prediction, and the epoch is skipped).
  virtual Innovation fix(const Eigen::Vector4d& z) = 0;
  /// The epoch that closes the interval has no fix. @pre handles_missing().
  virtual void missing() = 0;
  /// Whether the estimator can skip an epoch (NoiseEstimator::skip).
  virtual bool handles_missing() const = 0;

  virtual std::string_view name() const = 0;
  virtual const NoiseEstimate& estimate() const = 0;
  virtual VectorX state() const = 0;
  virtual MatrixX covariance() const = 0;
  /// The model the estimator works on (the lifted one for k > 1): its asymptotic theory.
  virtual const DynamicModel& estimator_model() const = 0;
};

}  // namespace cmkf::mc::detail
