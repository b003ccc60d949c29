#pragma once
/// @file options.hpp
/// Command-line options that several sub-commands share, and the validator of whole numbers.
#include <CLI/CLI.hpp>

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace cmkf::cli {

/// The largest seed: seeds are recorded as JSON integers, which readers take as int64.
inline constexpr auto kMaxSeed =
    static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());

/// An unsigned decimal integer in [lo, hi]: digits only, no sign, no overflow. (CLI11's own
/// conversion wraps "-1" to 2^64 - 1 and saturates a number too large for the type.)
CLI::Validator whole_number_in(std::uint64_t lo, std::uint64_t hi);

/// --scenario and --set.
void add_scenario_options(CLI::App* sub, std::string& scenario, std::vector<std::string>& sets);
/// --requirements.
void add_requirements_option(CLI::App* sub, std::string& requirements);
/// --out DIR, required.
void add_out_option(CLI::App* sub, std::string& out);

}  // namespace cmkf::cli
