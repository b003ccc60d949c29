#pragma once
/// @file allan.hpp
/// Overlapping Allan deviation of an accelerometer axis (IEEE Std 952-1997, annex C; Riley,
/// NIST SP 1065, 2008), the velocity-random-walk coefficient read from its -1/2 slope and the
/// bias instability (docs/math.md, "Allan deviation"). The cross-check practitioners make of an
/// on-line S_v estimate: white acceleration noise of PSD S_v has sigma^2(tau) = S_v / tau, so
/// N^2 = sigma^2(1 s) = S_v.
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace cmkf::verification {

struct AllanPoint {
  std::int64_t m = 1;            ///< averaging factor: tau = m dt
  double tau = 0.0;              ///< s
  double adev = 0.0;             ///< overlapping Allan deviation, m/s^2
  double edf = 0.0;              ///< equivalent degrees of freedom (white noise)
  double low = 0.0, high = 0.0;  ///< confidence interval of adev (chi-square with edf)
};

struct AllanCurve {
  std::vector<AllanPoint> points;
  /// The white-noise region: the points from the first up to the last before the log-log
  /// slope between neighbours rises above -1/4 (there flicker or random walk take over).
  std::size_t white_points = 0;
  /// VRW coefficient N (m/s/sqrt(s)) fitted with slope -1/2 to the white region (weights edf),
  /// and its interval from the region's point with the most degrees of freedom.
  double N = 0.0, N_low = 0.0, N_high = 0.0;
  /// Bias instability B = min adev / 0.664 at a minimum followed by a rise, and its tau; empty
  /// when the curve still falls at its last tau (no flicker floor within the record).
  std::optional<double> bias_instability, bias_instability_tau;
};

/// The averaging factors 1, 2, 4, ... up to (n - 1) / 2 for n samples, with `extra` (each in
/// [1, (n - 1) / 2]) merged in; sorted, without repeats.
/// @throws cmkf::Error if n < 3 or an extra factor is out of range.
std::vector<std::int64_t> allan_factors(std::size_t n, std::span<const std::int64_t> extra = {});

/// The curve of one axis from its delta-v samples dv_i over [t_i, t_i + dt) (the velocity
/// x_i = sum_{j<i} dv_j is the "phase"): sigma^2(m dt) = sum_i (x_{i+2m} - 2 x_{i+m} + x_i)^2 /
/// (2 (m dt)^2 (N - 2m)), N = n + 1 velocity points. EDF for white noise (NIST SP 1065,
/// eq. 46): [3 (N - 1) / (2m) - 2 (N - 2) / N] 4 m^2 / (4 m^2 + 5).
/// @throws cmkf::Error if dt is not finite and > 0, a sample is not finite, fewer
///         than 3 samples, a factor out of range, confidence outside (0, 1).
AllanCurve overlapping_allan(std::span<const double> dv, double dt,
                             std::span<const std::int64_t> factors, double confidence = 0.95);

/// The fewest cluster times the white-noise region must hold for N to be fitted: a line of
/// slope -1/2 through one or two points is not a test that the region is white.
inline constexpr std::size_t kMinWhitePoints = 3;

/// Variation of the samples below this fraction of their magnitude (about 4500 units in the
/// last place of a double) is the rounding of decimal output or of arithmetic: no accelerometer
/// resolves 40 bits.
inline constexpr double kRoundingLevel = 1e-12;

/// What the samples of one axis resolve (docs/math.md, "Allan deviation").
struct AllanResolution {
  double magnitude = 0.0;    ///< max |dv_i|, m/s
  double residual_sd = 0.0;  ///< sd of dv_i about the least-squares line in i, m/s
  /// The data's step q: the smallest gap between two distinct sample values (0 if all equal),
  /// m/s. Quantisation at q is white noise of variance q^2 / 12 per sample.
  double step = 0.0;
  /// q / sqrt(12 dt), m/s/sqrt(s): the N of that quantisation noise alone.
  double quantisation_N = 0.0;
};

/// @throws cmkf::Error if dt is not finite and > 0, a sample is not finite or fewer
///         than 3 samples.
AllanResolution allan_resolution(std::span<const double> dv, double dt);

/// Why `curve` (of the samples `dv`) gives no sensor's N, empty when it does: the samples are
/// constant or a linear ramp up to rounding (residual_sd <= kRoundingLevel magnitude), the
/// white region holds fewer than kMinWhitePoints cluster times, or N lies below the
/// quantisation noise of the data's own step.
std::string allan_fit_problem(std::span<const double> dv, double dt, const AllanCurve& curve);

}  // namespace cmkf::verification
