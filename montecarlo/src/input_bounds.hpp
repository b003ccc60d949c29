#pragma once
// Bounds shared by the readers of user input (scenario TOML, recordings): one value each
// (docs/cli.md, "What is validated").
namespace cmkf::mc::detail {

/// Times and time constants (s): dt, tau, profile.period, a recording's t.
inline constexpr double kMaxTime = 1e12;

/// A model file's recorded inputs and measurements (units are the model's): far beyond any
/// physical value, small enough that the filter's squares and covariances stay finite.
inline constexpr double kMaxRecordedValue = 1e100;

}  // namespace cmkf::mc::detail
