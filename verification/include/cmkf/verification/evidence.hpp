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

#include "cmkf/format/command_summary.hpp"
#include "cmkf/format/evidence_format.hpp"

namespace cmkf::verification {

struct RequirementSet {
  std::string source;      ///< "requirements.toml" (the built-in file) or a path, for messages
  std::string applied_as;  ///< "builtin" or the file given (evidence.json's record of it)
  std::string text;        ///< the TOML text it was parsed from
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
/// Every requirement's windows in seconds on a record of `duration` s: a bound given as a
/// fraction of the record is that fraction of it (a set built in code, without given bounds,
/// is left as it is).
void resolve_windows(RequirementSet& set, double duration);

struct VerifyOptions {
  std::string requirements = "builtin";
  std::optional<double> alpha_family;  ///< overrides the requirements file's value
  /// A set already parsed (the one an evidence.json records), used instead of `requirements`.
  std::optional<RequirementSet> requirement_set;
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

/// The evidence in DIR/evidence.json, accepted only as the verdict of the data now in DIR:
/// the root file it judged (campaign.json or estimate.json) is as it was, its requirements
/// text is intact (and, for "builtin", this build's), and `cmkf verify` run again on DIR with
/// those requirements and alpha writes exactly its bytes (docs/architecture.md, "Integrity").
/// So a copied, stale or edited evidence.json (a flipped verdict, a flipped test) is refused.
/// @throws io::InputError `DIR/evidence.json:0: ...` (or at the changed file) saying what
///         differs and to rerun `cmkf verify`; the errors of verify_campaign/verify_recording.
io::Evidence checked_evidence(const std::filesystem::path& dir);

/// The first part of checked_evidence, alone: `ev` (read from `where`) judged DIR's root file
/// (campaign.json, or a recording's estimate.json) as it is now.
/// @throws io::InputError `WHERE:0: ...` for evidence of other or changed data.
void check_judged(const std::filesystem::path& dir, const io::Evidence& ev,
                  const std::string& where);

struct VerifyCommandOptions {
  std::string dir;
  VerifyOptions verify;
  std::string junit;  ///< also write the checks as JUnit XML to this file (junit.hpp)
};
/// The verdict: outcome Done (PASS) or VerdictFail; the message names it, each rejected test and
/// the files written.
struct VerifySummary : io::CommandSummary {
  bool pass = false;
};
/// Verifies DIR (a campaign, or a recording's estimate when DIR has estimate.json and no
/// campaign.json) and writes DIR/evidence.json (and the JUnit file, if asked).
VerifySummary run_verify(const VerifyCommandOptions& options);

}  // namespace cmkf::verification
