#pragma once
/// @file junit.hpp
/// `--junit FILE` of `cmkf verify` and `cmkf campaign`: evidence.json's check table as a JUnit
/// XML file, the test-result format Jenkins and GitLab read (docs/schemas/junit.xsd, which
/// follows the common JUnit schema; docs/architecture.md, "Data flow"). One
/// <testsuite> per requirement (per estimator and requirement for a paired campaign), one
/// <testcase> per check: a rejected check is a <failure>, a check that is not applicable a
/// <skipped>. The counts are evidence.json's: test cases = checks, failures = applicable checks
/// rejected, skipped = checks not applicable.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "cmkf/format/evidence_format.hpp"

namespace cmkf::verification {

/// One verdict's evidence and what names it in the JUnit file.
struct JunitSource {
  /// Prefix of the suites' names ("<label>/<requirement>"): the estimator of a paired
  /// campaign; empty for one campaign (the suites are named by the requirement alone).
  std::string label;
  io::Evidence evidence;
  std::optional<std::uint64_t> seed;  ///< the campaign's seed (a recording has none)
};

/// The JUnit XML document of `sources`, in their order. Deterministic: the same evidence
/// gives the same bytes (no time stamps, no host names).
std::string junit_xml(const std::vector<JunitSource>& sources);

/// The source of the verdict in `dir`: `evidence` and, for a campaign, the seed its
/// campaign.json records.
JunitSource junit_source(const std::filesystem::path& dir, io::Evidence evidence,
                         std::string label = {});

/// Refuses, before any work, a --junit path that cannot be written: an existing folder or
/// other non-regular file, a folder that does not exist or cannot be written in, or a path
/// inside `campaign_dir` (whose files the campaign records and the report covers; it may not
/// exist yet). Leaves nothing behind.
/// @throws io::InputError `PATH:0: ...`.
void check_junit_path(const std::string& path, const std::filesystem::path& campaign_dir);

/// Writes junit_xml(sources) to `path` through io::OutputDir (a partial file renamed into
/// place), so that a failure leaves no file that looks complete.
/// @throws io::InputError `PATH:0: ...` on an I/O failure.
void write_junit(const std::string& path, const std::vector<JunitSource>& sources);

}  // namespace cmkf::verification
