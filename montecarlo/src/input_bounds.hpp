#pragma once
// Bounds shared by the readers of user input (scenario TOML, recordings): one value each
// (docs/cli.md, "What is validated").
namespace cmkf::mc::detail {

/// Times and time constants (s): dt, tau, profile.period, a recording's t.
inline constexpr double kMaxTime = 1e12;

}  // namespace cmkf::mc::detail
