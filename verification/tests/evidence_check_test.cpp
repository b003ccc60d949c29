// checked_evidence (evidence_check.cpp): a report shows a verdict only as the verdict of the
// data in its folder. Evidence that is stale, copied, or edited in any well-formed way is
// refused; so is a campaign whose campaign.json no longer matches its run.json.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "cmkf/format/campaign_format.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/format/text_file.hpp"
#include "cmkf/verification/evidence.hpp"
#include "seed_synthetic.hpp"

namespace {

namespace fs = std::filesystem;
using cmkf::io::InputError;
using cmkf::verification::checked_evidence;
using cmkf::verification::testing::seed_campaign;
using cmkf::verification::testing::write_campaign;
using nlohmann::json;

// The file's bytes, read as the verifier reads its inputs.
std::string slurp(const fs::path& p) { return cmkf::io::read_text_file(p.string()); }
void spit(const fs::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary | std::ios::trunc) << text;
}

// The error checked_evidence raises for DIR, or "" when it accepts the evidence.
std::string refusal(const fs::path& dir) {
  try {
    (void)checked_evidence(dir);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

void verify_into(const fs::path& dir, const cmkf::verification::VerifyOptions& o = {}) {
  cmkf::verification::VerifyCommandOptions c;
  c.dir = dir.string();
  c.verify = o;
  (void)cmkf::verification::run_verify(c);
}

class CheckedEvidence : public ::testing::Test {
 protected:
  void SetUp() override {
    auto s = seed_campaign();
    s.info.runs = 40;
    dir_ = write_campaign(s, "checked_a");
    verify_into(dir_);
    evidence_ = slurp(dir_ / "evidence.json");
  }
  void TearDown() override { fs::remove_all(dir_); }
  // Edits evidence.json as JSON (a well-formed edit) and returns the refusal.
  template <class Edit>
  std::string edited(Edit edit) {
    json j = json::parse(evidence_);
    edit(j);
    spit(dir_ / "evidence.json", j.dump(2) + "\n");
    const std::string why = refusal(dir_);
    spit(dir_ / "evidence.json", evidence_);
    return why;
  }
  fs::path dir_;
  std::string evidence_;
};

TEST_F(CheckedEvidence, TheEvidenceOfTheDataIsAccepted) {
  const auto ev = checked_evidence(dir_);
  EXPECT_EQ(ev.file_text(), evidence_);
  ASSERT_EQ(ev.judged.size(), 1u);
  EXPECT_EQ(ev.judged[0].name, "campaign.json");
  EXPECT_EQ(ev.requirements_source, "builtin");
  EXPECT_EQ(ev.requirements_toml, cmkf::verification::builtin_requirements_toml());
}

TEST_F(CheckedEvidence, AFlippedVerdictOrTestIsRefused) {
  EXPECT_NE(edited([](json& j) {
              j["verdict"] = j["verdict"] == "pass" ? "fail" : "pass";
            }).find("/verdict"),
            std::string::npos);
  EXPECT_NE(edited([](json& j) {
              for (auto& t : j["tests"])
                if (t["applicable"].get<bool>()) {
                  t["passed"] = !t["passed"].get<bool>();
                  break;
                }
            }).find("/tests/"),
            std::string::npos);
  EXPECT_NE(edited([](json& j) { j["message"] = "pass: all good"; }).find("/message"),
            std::string::npos);
  EXPECT_NE(
      edited([](json& j) { j["estimates"]["theta_final_mean"][0] = 5e-6; }).find("/estimates"),
      std::string::npos);
}

TEST_F(CheckedEvidence, EditedRequirementsAreRefused) {
  // Removed from the list: the recomputation with the recorded text disagrees.
  EXPECT_NE(edited([](json& j) { j["requirements"].erase(0); }), "");
  // The text changed without its hash, or with it but claiming to be built in.
  EXPECT_NE(edited([](json& j) {
              j["requirements_applied"]["toml"] = "alpha_family = 0.01\n";
            }).find("SHA-256"),
            std::string::npos);
  EXPECT_NE(edited([](json& j) { j["alpha_family"] = 0.2; }), "");
}

TEST_F(CheckedEvidence, EvidenceOfOtherDataIsRefused) {
  auto s = seed_campaign();
  s.info.runs = 40;
  s.info.seed = 2;
  const fs::path other = write_campaign(s, "checked_b");
  verify_into(other);
  spit(dir_ / "evidence.json", slurp(other / "evidence.json"));
  EXPECT_NE(refusal(dir_).find("judged campaign.json"), std::string::npos) << refusal(dir_);
  fs::remove_all(other);
  spit(dir_ / "evidence.json", evidence_);
  EXPECT_EQ(refusal(dir_), "");
}

TEST_F(CheckedEvidence, AnEditedCampaignJsonIsRefusedByVerify) {
  const std::string campaign = slurp(dir_ / "campaign.json");
  json c = json::parse(campaign);
  c["model"]["truth"]["theta"][0] = 2e-6;
  spit(dir_ / "campaign.json", c.dump(2) + "\n");
  try {
    verify_into(dir_);
    ADD_FAILURE() << "verify accepted an edited campaign.json";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("run.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("belongs to another campaign.json"), std::string::npos);
  }
  spit(dir_ / "campaign.json", campaign);
}

TEST_F(CheckedEvidence, VerifyRemovesTheReportOfEarlierEvidence) {
  fs::create_directories(dir_ / "figures");
  for (const char* f :
       {"report.html", "report.md", "manifest.sha256", "report.pdf", "figures/x.svg"})
    spit(dir_ / f, "old");
  verify_into(dir_);
  for (const char* f : {"report.html", "report.md", "manifest.sha256", "report.pdf", "figures"})
    EXPECT_FALSE(fs::exists(dir_ / f)) << f;
  EXPECT_EQ(slurp(dir_ / "evidence.json"), evidence_);
}

TEST_F(CheckedEvidence, ARequirementsFileNeedNotOutliveItsEvidence) {
  const fs::path req = dir_.string() + ".requirements.toml";
  std::string text = cmkf::verification::builtin_requirements_toml();
  text += "\n# a copy of the built-in requirements\n";
  spit(req, text);
  cmkf::verification::VerifyOptions o;
  o.requirements = req.string();
  o.alpha_family = 0.05;
  verify_into(dir_, o);
  fs::remove(req);
  const auto ev = checked_evidence(dir_);
  EXPECT_EQ(ev.requirements_source, req.string());
  EXPECT_EQ(ev.alpha_family, 0.05);
  // Claimed to be the built-in set, it is not this build's.
  json j = json::parse(slurp(dir_ / "evidence.json"));
  j["requirements_applied"]["source"] = "builtin";
  spit(dir_ / "evidence.json", j.dump(2) + "\n");
  EXPECT_NE(refusal(dir_).find("other built-in requirements"), std::string::npos);
}

// One requirement in the requirements file's format, its `windows` on the requirement's 8th line.
std::string requirement_toml(std::string_view id, std::string_view statement,
                             std::string_view check, std::string_view applies_to,
                             std::string_view windows) {
  return fmt::format(
      "[[requirement]]\nid = \"{}\"\nstatement = \"{}\"\nmethod = \"test\"\ncheck = \"{}\"\n"
      "level = \"system\"\napplies_to = \"{}\"\nwindows = {}\n",
      id, statement, check, applies_to, windows);
}

// A 20-run seed campaign verified against a requirements file of the test's own, written
// beside the campaign's folder.
class VerifyMessages : public cmkf::verification::testing::SeedCampaignTest {
 protected:
  cmkf::verification::VerifyOptions with_requirements(const fs::path& dir,
                                                      const std::string& toml) {
    const fs::path req = dir.string() + ".requirements.toml";
    spit(req, toml);
    remove_later(req);
    cmkf::verification::VerifyOptions o;
    o.requirements = req.string();
    return o;
  }
};

// A window that holds no whole block of blocks.csv is the requirements file's fault: located
// at its `windows` line, not at blocks.csv.
// A window that holds no whole block of blocks.csv cannot be tested on these blocks: the check
// is not verified, saying what would serve it, and the verdict is incomplete, never a pass.
TEST_F(VerifyMessages, AWindowShorterThanABlockIsNotVerified) {
  const fs::path dir = write("short_window");
  const auto o = with_requirements(
      dir, "alpha_family = 0.01\n" +
               requirement_toml("REQ-NIS-SHORT", "short", "nis_window", "all", "[[600, 630]]") +
               requirement_toml("REQ-NIS-LONG", "long", "nis_window", "all", "[[600, 1800]]"));
  const auto ev = cmkf::verification::verify_campaign(dir, o);
  EXPECT_FALSE(ev.pass);
  EXPECT_TRUE(ev.incomplete);
  EXPECT_EQ(ev.unverified_requirements, std::vector<std::string>{"REQ-NIS-SHORT"});
  const auto it = std::find_if(ev.tests.begin(), ev.tests.end(),
                               [](const auto& t) { return t.requirement == "REQ-NIS-SHORT"; });
  ASSERT_NE(it, ev.tests.end());
  EXPECT_TRUE(it->not_verified);
  EXPECT_NE(it->note.find("holds no whole block"), std::string::npos) << it->note;
  EXPECT_NE(it->note.find("campaign.block"), std::string::npos) << it->note;
  EXPECT_NE(ev.message.find("incomplete: "), std::string::npos) << ev.message;
  EXPECT_NE(ev.message.find("REQ-NIS-SHORT (REQ-NIS-SHORT.w600-630: window [600, 630] s holds"),
            std::string::npos)
      << ev.message;
}

// A verdict that verified nothing says why, requirement by requirement: here a recording's
// check on a campaign, not a campaign "shorter than every window".
TEST_F(VerifyMessages, NothingVerifiedSaysWhy) {
  const fs::path dir = write("nothing_verified");
  const auto o = with_requirements(
      dir,
      requirement_toml("REQ-SV-05", "halves agree", "theta_stability", "adaptive", "[[0, 3600]]"));
  const auto ev = cmkf::verification::verify_campaign(dir, o);
  EXPECT_FALSE(ev.pass);
  EXPECT_NE(ev.message.find("a recording's check"), std::string::npos) << ev.message;
  EXPECT_EQ(ev.message.find("shorter than every"), std::string::npos) << ev.message;
}

}  // namespace
