#pragma once
// Private precondition helpers: each throws cmkf::Error with a message that names the
// function, the argument and the offending value (docs/architecture.md). They build the message
// themselves, as "function: what", instead of CMKF_ENSURE's "what (in function: `condition`
// failed)", because the function they name is the public one the caller called.
#include <fmt/format.h>

#include <cmath>
#include <cstddef>
#include <span>
#include <string_view>
#include <utility>

#include "cmkf/error.hpp"

namespace cmkf::verification::detail {

template <typename... Args>
[[noreturn]] void fail(std::string_view function, fmt::format_string<Args...> format,
                       Args&&... args) {
  throw cmkf::Error(
      fmt::format("{}: {}", function, fmt::format(format, std::forward<Args>(args)...)));
}

/// A probability level strictly inside (0, 1): alpha, a confidence, ...
inline void require_probability(std::string_view function, std::string_view name, double p) {
  if (!(p > 0.0 && p < 1.0)) {
    fail(function, "{} must be in the open interval (0, 1), got {}", name, p);
  }
}

inline void require_positive(std::string_view function, std::string_view name, long long value) {
  if (value <= 0) {
    fail(function, "{} must be > 0, got {}", name, value);
  }
}

inline void require_finite(std::string_view function, std::string_view name, double value) {
  if (!std::isfinite(value)) {
    fail(function, "{} must be finite, got {}", name, value);
  }
}

/// At least `min_size` values, all finite; names the first bad index.
inline void require_finite_values(std::string_view function, std::string_view name,
                                  std::span<const double> values, std::size_t min_size = 1) {
  if (values.size() < min_size) {
    fail(function, "{} needs at least {} value(s), got {}", name, min_size, values.size());
  }
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      fail(function, "{}[{}] must be finite, got {}", name, i, values[i]);
    }
  }
}

/// As require_finite_values, and every value >= 0 (NEES, NIS and their averages).
inline void require_nonnegative_values(std::string_view function, std::string_view name,
                                       std::span<const double> values, std::size_t min_size = 1) {
  require_finite_values(function, name, values, min_size);
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (values[i] < 0.0) {
      fail(function, "{}[{}] must be >= 0 (a chi-square quantity), got {}", name, i, values[i]);
    }
  }
}

}  // namespace cmkf::verification::detail
