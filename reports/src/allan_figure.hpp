#pragma once
// The Allan-deviation figure of `cmkf allan` and of a recording's report: per axis the curve
// with its interval band and the -1/2 line of its fitted VRW coefficient N (allan_command.cpp).
#include <string>
#include <vector>

#include "cmkf/reports/svg_plot.hpp"
#include "cmkf/verification/allan.hpp"

namespace cmkf::reports::detail {

/// The figure `id` (no caption: the caller says what the curves are of).
Figure allan_figure(std::string id, const std::vector<verification::AllanCurve>& curves,
                    const std::vector<std::string>& axes);

}  // namespace cmkf::reports::detail
