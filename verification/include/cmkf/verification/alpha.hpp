#pragma once
/// @file alpha.hpp
/// The one range of a family-wise false-alarm probability: `--alpha` of `cmkf verify`, `cmkf
/// plan` and `cmkf power-summary`, and `alpha_family` of a requirements file (which `cmkf
/// campaign` verifies with); docs/cli.md, "Bad input", lists them.
#include <fmt/format.h>

#include <string>
#include <string_view>

namespace cmkf::verification {

/// Below 0.5: a two-sided region at alpha >= 0.5 would reject a correct filter half the time.
inline constexpr double kMaxAlpha = 0.5;
/// From 1e-12: Holm's procedure tests each of the m checks at down to alpha / m, and the
/// checks form their regions at that level: as a confidence 1 - alpha / m (which rounds to 1
/// once alpha / m < 1.1e-16: `verify --alpha 1e-17` stopped in the bootstrap interval), as
/// quantiles at alpha / (2 m) (Student's t quantile overflows at 1e-300: `plan`), and at
/// 5e-324 alpha / m is 0. For families of up to 1e4 checks (the seed's has 52), alpha >=
/// 1e-12 keeps alpha / m >= 1e-16, where all of these are finite and distinct from 1; no
/// campaign needs a false-alarm probability below 1e-12.
inline constexpr double kMinAlpha = 1e-12;

/// Empty when `alpha` lies in [kMinAlpha, kMaxAlpha); else why not, as `NAME must be in
/// [1e-12, 0.5), got ALPHA ...` (`name` is "--alpha" or "alpha_family").
inline std::string alpha_problem(std::string_view name, double alpha) {
  if (alpha >= kMinAlpha && alpha < kMaxAlpha) return {};
  const bool tiny = alpha > 0.0 && alpha < kMinAlpha;
  return fmt::format("{} must be in [{:g}, {:g}), got {}{}", name, kMinAlpha, kMaxAlpha, alpha,
                     tiny ? " (Holm's per-check levels alpha / m would round the checks' "
                            "confidence 1 - alpha / m to 1 and their quantiles to infinity)"
                          : "");
}

}  // namespace cmkf::verification
