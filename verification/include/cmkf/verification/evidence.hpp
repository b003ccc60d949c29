#pragma once
/// @file evidence.hpp
/// `cmkf verify`: reads a campaign directory (campaign.json, ensemble.csv, runs.csv,
/// blocks.csv) of any model in the one campaign format, or an estimate directory of a
/// recording (estimate.json, innovations.csv), evaluates every check of the
/// requirements file, controls the family-wise false-alarm rate with Holm's procedure, and
/// writes DIR/evidence.json (cmkf/format/evidence_format.hpp) with the verdict.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "cmkf/format/evidence_format.hpp"

namespace cmkf::verification {

struct RequirementSet {
  std::string source;  ///< "requirements.toml" (the built-in file) or a path
  double alpha_family = 0.01;
  std::vector<io::Requirement> requirements;
};

/// The requirements file compiled into the binary (verification/requirements.toml).
const std::string& builtin_requirements_toml();
/// Loads "builtin" or a TOML file; every check must be a row of the check table.
/// @throws cmkf::io::InputError at the offending line.
RequirementSet load_requirements(const std::string& name);
/// The same from a requirements file's text (`source` names it in messages).
RequirementSet parse_requirements(const std::string& text, const std::string& source);

struct VerifyOptions {
  std::string requirements = "builtin";
  std::optional<double> alpha_family;  ///< overrides the requirements file's value
};

/// Evaluates the campaign in `dir`.
/// @throws cmkf::io::InputError for missing or malformed files and for data a check needs
///         that the campaign does not hold.
io::Evidence verify_campaign(const std::filesystem::path& dir, const VerifyOptions& options = {});

/// Evaluates the recording `cmkf estimate` wrote in `dir` (estimate.json, innovations.csv,
/// checked against their records): the requirements' checks that need no truth, on one run
/// (docs/math.md, "Verifying a recording"); the others are not applicable.
/// @throws cmkf::io::InputError for missing, altered or malformed files.
io::Evidence verify_recording(const std::filesystem::path& dir, const VerifyOptions& options = {});

struct VerifyCommandOptions {
  std::string dir;
  VerifyOptions verify;
  bool quiet = false;
};
/// Verifies DIR (a campaign, or a recording's estimate when DIR has estimate.json and no
/// campaign.json), writes DIR/evidence.json and prints a summary; returns 0 (pass) or 1 (fail).
int run_verify(const VerifyCommandOptions& options);

}  // namespace cmkf::verification
