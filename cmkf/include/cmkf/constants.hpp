#pragma once
/// @file constants.hpp
/// Numeric constants named once for the whole suite (no Eigen: light enough for any file).
#include <limits>

namespace cmkf {

/// Not-a-number: "not defined" (an empty window, a quantity a run does not have).
inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
/// +infinity.
inline constexpr double kInf = std::numeric_limits<double>::infinity();
/// z_0.975: the half-width of a two-sided 95% normal interval in standard errors.
inline constexpr double kZ95 = 1.959963984540054;

}  // namespace cmkf
