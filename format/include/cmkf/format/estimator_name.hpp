#pragma once
/// @file estimator_name.hpp
/// The name of the covariance-matching estimator (cmkf/covariance_matching.hpp), "cm", and its
/// old name "seed", which configurations may still give and which campaign.json of format 4
/// and estimate.json of format 2 recorded (docs/cli.md, "Estimator names"). The configuration
/// readers and the readers of those formats map it here, in one place.
#include <fmt/format.h>

#include <string>
#include <string_view>

namespace cmkf::io {

inline constexpr std::string_view kCovarianceMatchingName = "cm";
inline constexpr std::string_view kCovarianceMatchingOldName = "seed";

/// `name`, with covariance matching's old name read as its current one.
inline std::string current_estimator_name(std::string_view name) {
  return std::string(name == kCovarianceMatchingOldName ? kCovarianceMatchingName : name);
}

/// The line a reader reports once when a configuration gave the old name (CommandSummary::notes).
inline std::string old_estimator_name_note() {
  return fmt::format(
      "filter.estimator \"{0}\" is the old name of \"{1}\" (covariance matching); it runs as "
      "\"{1}\"",
      kCovarianceMatchingOldName, kCovarianceMatchingName);
}

}  // namespace cmkf::io
