// The JUnit writer of `--junit` (cmkf/verification/junit.hpp): the counts agree with the
// evidence, the document is valid against docs/schemas/junit.xsd and reads back through a real
// XML parser (xmllint, libxml2) with hostile text intact, a failure carries its statistic,
// region, p-values and note, several verdicts become one file, and a refused path leaves
// nothing behind.
#include "cmkf/verification/junit.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "cmkf/format/input_error.hpp"

namespace cmkf::verification {
namespace {

namespace fs = std::filesystem;

// A folder of its own for each test (ctest runs them in parallel).
class JunitTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           fmt::format("cmkf_junit_{}_{}", ::getpid(),
                       ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string save(const std::string& xml, const std::string& name = "junit.xml") {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << xml;
    return p.string();
  }
  std::vector<std::string> listing() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir_)) names.push_back(e.path().filename());
    std::sort(names.begin(), names.end());
    return names;
  }
  fs::path dir_;
};

struct Shell {
  int status = -1;
  std::string out;
};

Shell shell(const std::string& command) {
  Shell r;
  FILE* p = ::popen((command + " 2>&1").c_str(), "r");
  if (!p) return r;
  char buf[4096];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  r.status = ::pclose(p);
  return r;
}

std::string quoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// An XPath 1.0 expression evaluated by libxml2 on `file` (what a CI server's parser reads).
std::string xpath(const std::string& file, const std::string& expr) {
  Shell r = shell("xmllint --xpath " + quoted(expr) + " " + quoted(file));
  EXPECT_EQ(r.status, 0) << expr << ": " << r.out;
  if (!r.out.empty() && r.out.back() == '\n') r.out.pop_back();  // xmllint adds a line break
  return r.out;
}
long xcount(const std::string& file, const std::string& expr) {
  return std::stol(xpath(file, "count(" + expr + ")"));
}

// "tests failures skipped": the counts of the testsuite named `name` in `file`.
std::string suite_counts(const std::string& file, const std::string& name) {
  std::string counts;
  for (const char* count : {"tests", "failures", "skipped"}) {
    if (!counts.empty()) counts += ' ';
    counts += xpath(file, "string(//testsuite[@name='" + name + "']/@" + count + ")");
  }
  return counts;
}

::testing::AssertionResult valid(const std::string& file) {
  const Shell r =
      shell(std::string("xmllint --noout --schema ") + quoted(CMKF_JUNIT_XSD) + " " + quoted(file));
  if (r.status == 0) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "xmllint (libxml2-utils, ci/install-deps): " << r.out;
}

io::Requirement requirement(const std::string& id, const std::string& check) {
  io::Requirement r;
  r.id = id;
  r.statement = "statement of " + id;
  r.method = "test";
  r.check = check;
  r.level = "system";
  r.applies_to = "all";
  return r;
}

io::CheckResult check(const std::string& id, const std::string& req, bool applicable, bool passed) {
  io::CheckResult c;
  c.id = id;
  c.requirement = req;
  c.applicable = applicable;
  c.passed = passed;
  c.statistic = 1.5;
  c.p_value = 0.25;
  c.p_adjusted = 0.5;
  c.window = "[600, 1800] s";
  c.note = applicable ? "" : "not applicable: the campaign is shorter than the window";
  return c;
}

// Two requirements: A has a pass, a failure and a skip, B a failure and a pass.
io::Evidence evidence() {
  io::Evidence ev;
  ev.pass = false;
  ev.alpha_family = 0.01;
  ev.requirements = {requirement("REQ-A", "nees_window"), requirement("REQ-B", "whiteness")};
  ev.tests = {check("REQ-A.w1", "REQ-A", true, true), check("REQ-A.w2", "REQ-A", true, false),
              check("REQ-A.w3", "REQ-A", false, true), check("REQ-B.x", "REQ-B", true, false),
              check("REQ-B.y", "REQ-B", true, true)};
  ev.tests[1].statistic = 12.25;
  ev.tests[1].dof = 40;
  ev.tests[1].lower = 2.5;
  ev.tests[1].upper = 7.75;
  ev.tests[1].p_value = 1.5e-7;
  ev.tests[1].p_adjusted = 6e-7;
  ev.tests[1].note = "runs 3 and 7 dominate";
  ev.message = "fail: 2 of 4 checks rejected";
  ev.runs = 20;
  ev.estimator = "cm";
  ev.model = "seed";
  ev.model_kind = "seed";
  return ev;
}

// The evidence above as a JUnit source without a label or seed.
JunitSource source() {
  JunitSource src;
  src.evidence = evidence();
  return src;
}

TEST_F(JunitTest, CountsAreTheEvidencesPerSuiteAndInTotal) {
  JunitSource src = source();
  src.seed = 42;
  const std::string f = save(junit_xml({src}));
  ASSERT_TRUE(valid(f));
  EXPECT_EQ(xcount(f, "/testsuites/testsuite"), 2);
  EXPECT_EQ(xcount(f, "//testcase"), 5);
  EXPECT_EQ(xcount(f, "//testcase/failure"), 2);
  EXPECT_EQ(xcount(f, "//testcase/skipped"), 1);
  EXPECT_EQ(xpath(f, "string(/testsuites/@tests)"), "5");
  EXPECT_EQ(xpath(f, "string(/testsuites/@failures)"), "2");
  EXPECT_EQ(suite_counts(f, "REQ-A"), "3 1 1");
  EXPECT_EQ(suite_counts(f, "REQ-B"), "2 1 0");
  // Each check once, under its requirement, in the evidence's order.
  EXPECT_EQ(xpath(f, "string(//testsuite[@name='REQ-A']/testcase[2]/@name)"), "REQ-A.w2");
  EXPECT_EQ(xpath(f, "string(//testcase[@name='REQ-B.x']/@classname)"), "REQ-B");
  EXPECT_EQ(xcount(f, "//testcase[@name='REQ-A.w2']/failure"), 1);
  EXPECT_EQ(xcount(f, "//testcase[@name='REQ-A.w3']/skipped"), 1);
  EXPECT_EQ(xcount(f, "//testcase[@name='REQ-A.w1']/*"), 0);
  EXPECT_EQ(xpath(f, "string(//testcase[@name='REQ-A.w3']/skipped/@message)"),
            "not applicable: the campaign is shorter than the window");
  EXPECT_EQ(xpath(f, "string(//testsuite[@name='REQ-B']//property[@name='seed']/@value)"), "42");
  EXPECT_EQ(xpath(f, "string(//testsuite[@name='REQ-B']//property[@name='verdict']/@value)"),
            "fail");
}

TEST_F(JunitTest, AFailureCarriesStatisticRegionPValuesAndNote) {
  JunitSource src = source();
  const std::string f = save(junit_xml({src}));
  ASSERT_TRUE(valid(f));
  const std::string m = xpath(f, "string(//testcase[@name='REQ-A.w2']/failure/@message)");
  for (const char* part : {"statistic 12.25", "(40 dof)", "region [2.5, 7.75]", "p = 1.5e-07",
                           "Holm-adjusted p = 6e-07", "family-wise alpha 0.01", "[600, 1800] s",
                           "runs 3 and 7 dominate"})
    EXPECT_NE(m.find(part), std::string::npos) << "'" << part << "' not in: " << m;
  EXPECT_EQ(xpath(f, "string(//testcase[@name='REQ-A.w2']/failure/@type)"), "nees_window");
  const std::string text = xpath(f, "string(//testcase[@name='REQ-A.w2']/failure)");
  EXPECT_NE(text.find("statement: statement of REQ-A\n"), std::string::npos) << text;
  EXPECT_NE(text.find("Holm-adjusted p: 6e-07\n"), std::string::npos) << text;
  // A one-sided region is open on the other side.
  src.evidence.tests[1].lower.reset();
  const std::string g = save(junit_xml({src}), "one_sided.xml");
  EXPECT_NE(xpath(g, "string(//failure/@message)").find("region [-inf, 7.75]"), std::string::npos);
}

TEST_F(JunitTest, HostileTextIsEscapedAndReadsBackIntact) {
  JunitSource src = source();
  const std::string markup = "a&b<c>d\"e'f]]>g&amp;";
  src.evidence.requirements[0].id = "REQ<&\"'>";
  for (auto& c : src.evidence.tests)
    if (c.requirement == "REQ-A") c.requirement = "REQ<&\"'>";
  src.evidence.tests[1].note = markup + "\ttab\nline\rcr";
  src.evidence.tests[2].note =
      std::string("ctl\x01\x1b end ") + "bad\xff\xc0\x80 utf8 " + "nonchar\xef\xbf\xbe ok \xc3\xa9";
  src.evidence.requirements[1].statement = "<![CDATA[ x ]]> <!-- y -->";
  const std::string xml = junit_xml({src});
  for (const char raw : {'\x01', '\x1b', '\xff'})
    EXPECT_EQ(xml.find(raw), std::string::npos) << "raw byte " << int(raw);
  const std::string f = save(xml);
  ASSERT_TRUE(valid(f));
  EXPECT_EQ(xcount(f, "//testcase"), 5);
  const std::string suite = "//testsuite[@name=concat('REQ<&', '\"', \"'>\")]";
  EXPECT_EQ(xpath(f, "string(" + suite + "/@tests)"), "3");
  EXPECT_EQ(xpath(f, "string(" + suite + "/testcase[2]/@classname)"), "REQ<&\"'>");
  const std::string m = xpath(f, "string(//testcase[@name='REQ-A.w2']/failure/@message)");
  // Tab, newline and carriage return survive attribute normalisation.
  EXPECT_NE(m.find(markup + "\ttab\nline\rcr"), std::string::npos) << m;
  const std::string s = xpath(f, "string(//testcase[@name='REQ-A.w3']/skipped/@message)");
  EXPECT_NE(s.find("ctl\\x01\\x1b end bad\\xff\\xc0\\x80 utf8 nonchar\\u{fffe} ok \xc3\xa9"),
            std::string::npos)
      << s;
  EXPECT_EQ(xpath(f, "string(//testsuite[@name='REQ-B']//property[@name='statement']/@value)"),
            "<![CDATA[ x ]]> <!-- y -->");
}

TEST_F(JunitTest, SeveralVerdictsAreOneFileWithASuitePerEstimatorAndRequirement) {
  JunitSource fixed, ml;
  fixed.label = "fixed";
  fixed.evidence = evidence();
  ml.label = "ml";
  ml.evidence = evidence();
  ml.evidence.tests[3].passed = true;  // ml: one failure fewer
  ml.evidence.tests.push_back(check("REQ-B.z", "REQ-B", false, true));
  const std::string f = save(junit_xml({fixed, ml}));
  ASSERT_TRUE(valid(f));
  EXPECT_EQ(xcount(f, "/testsuites/testsuite"), 4);
  EXPECT_EQ(xpath(f, "string(/testsuites/testsuite[1]/@name)"), "fixed/REQ-A");
  EXPECT_EQ(xpath(f, "string(/testsuites/testsuite[4]/@name)"), "ml/REQ-B");
  EXPECT_EQ(xpath(f, "string(/testsuites/@tests)"), "11");
  EXPECT_EQ(xpath(f, "string(/testsuites/@failures)"), "3");
  EXPECT_EQ(xcount(f, "//skipped"), 3);
  EXPECT_EQ(suite_counts(f, "ml/REQ-B"), "3 0 1");
  EXPECT_EQ(xpath(f, "string(//testsuite[@name='ml/REQ-B']/testcase[1]/@classname)"), "ml/REQ-B");
}

TEST_F(JunitTest, ACheckOfAnUnlistedRequirementStillHasASuite) {
  JunitSource src = source();
  src.evidence.tests.push_back(check("REQ-X.1", "REQ-X", true, false));
  src.evidence.requirements.push_back(requirement("REQ-EMPTY", "nis_window"));
  const std::string f = save(junit_xml({src}));
  ASSERT_TRUE(valid(f));
  EXPECT_EQ(xcount(f, "//testcase"), 6);
  EXPECT_EQ(suite_counts(f, "REQ-X"), "1 1 0");
  EXPECT_EQ(suite_counts(f, "REQ-EMPTY"), "0 0 0");
  EXPECT_EQ(xpath(f, "string(//testcase[@name='REQ-X.1']/failure/@type)"), "rejected");
}

TEST_F(JunitTest, WritesAtomicallyAndOverwritesAnEarlierFile) {
  JunitSource src = source();
  const std::string path = (dir_ / "out.xml").string();
  std::ofstream(path) << "stale";
  check_junit_path(path, dir_ / "campaign");
  EXPECT_EQ(listing(), std::vector<std::string>{"out.xml"});
  write_junit(path, {src});
  EXPECT_EQ(listing(), std::vector<std::string>{"out.xml"});
  std::stringstream got;
  got << std::ifstream(path).rdbuf();
  EXPECT_EQ(got.str(), junit_xml({src}));
  EXPECT_TRUE(valid(path));
}

// Each refusal is located at the path and leaves the folder as it was.
TEST_F(JunitTest, RefusesAPathThatCannotBeWrittenAndLeavesNothing) {
  fs::create_directories(dir_ / "sub");
  const auto refused = [&](const std::string& path, const fs::path& campaign,
                           const std::string& why) {
    const std::vector<std::string> before = listing();
    try {
      check_junit_path(path, campaign);
      ADD_FAILURE() << path << ": accepted";
    } catch (const io::InputError& e) {
      EXPECT_EQ(e.file(), path);
      EXPECT_EQ(e.line(), 0);
      EXPECT_NE(e.reason().find(why), std::string::npos) << e.what();
    }
    EXPECT_EQ(listing(), before) << path;
  };
  const fs::path camp = dir_ / "camp";
  refused((dir_ / "sub").string(), camp, "names a folder");
  refused((dir_ / "sub/").string(), camp, "names a folder");
  refused((dir_ / "missing" / "j.xml").string(), camp, "does not exist");
  refused((dir_ / "sub" / "x.xml" / "j.xml").string(), camp, "does not exist");
  std::ofstream(dir_ / "file") << "x";
  refused((dir_ / "file" / "j.xml").string(), camp, "is not a folder");
  refused("/proc/cmkf-junit.xml", camp, "cannot write");
  refused("/dev/null", camp, "other than a regular file");
  // Inside the campaign's folder, existing or not, and the folder itself.
  refused((camp / "j.xml").string(), camp, "inside the campaign folder");
  refused(camp.string(), camp, "inside the campaign folder");
  refused((dir_ / "sub" / ".." / "camp" / "j.xml").string(), dir_ / "camp/", "inside");
  refused((dir_ / "sub" / "j.xml").string(), dir_, "inside");
  // Beside it is fine, also with a shared prefix.
  check_junit_path((dir_ / "camp.xml").string(), camp);
  check_junit_path((dir_ / "sub" / ".." / "x.xml").string(), camp);
  EXPECT_EQ(listing(), (std::vector<std::string>{"file", "sub"}));
}

}  // namespace
}  // namespace cmkf::verification
