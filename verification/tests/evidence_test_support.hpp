#pragma once
// Helpers of the `cmkf verify` tests on synthetic campaigns (synthetic_campaign.hpp): verify
// one, and find its checks.
#include <gtest/gtest.h>

#include <filesystem>
#include <initializer_list>
#include <string>
#include <utility>

#include "cmkf/format/evidence_format.hpp"
#include "cmkf/verification/evidence.hpp"
#include "synthetic_campaign.hpp"

namespace cmkf::verification::testing {

/// The check `id` of `e`, or nullptr.
inline const io::CheckResult* find(const io::Evidence& e, const std::string& id) {
  for (const auto& t : e.tests)
    if (t.id == id) return &t;
  return nullptr;
}

/// The check `id` is listed, was not made, is (or is not) `not_verified`, and its note gives
/// every fragment of `why`.
inline ::testing::AssertionResult skipped(const io::Evidence& e, const std::string& id,
                                          bool not_verified,
                                          std::initializer_list<const char*> why) {
  const io::CheckResult* t = find(e, id);
  if (t == nullptr) return ::testing::AssertionFailure() << id << " is not listed";
  if (t->applicable) return ::testing::AssertionFailure() << id << " is applicable";
  if (t->not_verified != not_verified)
    return ::testing::AssertionFailure()
           << id << (t->not_verified ? " is not verified" : " is not applicable") << ": "
           << t->note;
  for (const char* w : why)
    if (t->note.find(w) == std::string::npos)
      return ::testing::AssertionFailure()
             << id << ": note '" << t->note << "' lacks '" << w << "'";
  return ::testing::AssertionSuccess();
}

/// Not applicable to this kind of evidence.
inline ::testing::AssertionResult not_applicable(const io::Evidence& e, const std::string& id,
                                                 std::initializer_list<const char*> why = {}) {
  return skipped(e, id, false, why);
}

/// Applies, but was not verified (the verdict is then at best incomplete).
inline ::testing::AssertionResult not_verified(const io::Evidence& e, const std::string& id,
                                               std::initializer_list<const char*> why = {}) {
  return skipped(e, id, true, why);
}

/// The number of applicable checks.
inline int applicable(const io::Evidence& e) {
  int n = 0;
  for (const auto& t : e.tests) n += t.applicable;
  return n;
}

/// The built-in requirements with their windows in seconds as on a 1-hour record (a user's
/// file in seconds: windows beyond a shorter record are not verified, not scaled).
inline RequirementSet requirements_in_seconds() {
  std::string text = builtin_requirements_toml();
  const std::pair<const char*, const char*> forms[] = {
      {R"([["1/6", "1/2"], ["1/2", "1"]])", "[[600, 1800], [1800, 3600]]"},
      {R"([["1/6", "1"]])", "[[600, 3600]]"},
      {R"([["0", "1"]])", "[[0, 3600]]"}};
  for (const auto& [from, to] : forms)
    for (auto at = text.find(from); at != std::string::npos; at = text.find(from, at))
      text.replace(at, std::string(from).size(), to);
  return parse_requirements(text, "requirements-in-seconds.toml");
}

/// VerifyOptions with requirements_in_seconds().
inline VerifyOptions seconds_options() {
  VerifyOptions o;
  o.requirement_set = requirements_in_seconds();
  return o;
}

/// The evidence of `s`, written as the campaign folder `name` (removed after).
inline io::Evidence verify(const Synthetic& s, const std::string& name,
                           const VerifyOptions& o = {}) {
  const auto dir = write_campaign(s, name);
  io::Evidence ev = verify_campaign(dir, o);
  std::filesystem::remove_all(dir);
  return ev;
}

}  // namespace cmkf::verification::testing
