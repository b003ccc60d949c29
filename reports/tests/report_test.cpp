// The report generator on a small synthetic campaign directory: content (every requirement and
// test in the matrix, every referenced figure present, mismatches highlighted), self-containment
// (no external references), byte reproducibility, the manifest, and rejection of bad input at
// FILE:LINE with no partial output left behind.
#include "cmkf/reports/report.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cmkf/error.hpp"
#include "cmkf/format/file_records.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/format/output_dir.hpp"
#include "cmkf/format/sha256.hpp"
#include "cmkf/reports/svg_plot.hpp"
#include "cmkf/verification/evidence.hpp"
#include "figures.hpp"
#include "inputs.hpp"
#include "synthetic_campaign.hpp"
#include "test_dirs.hpp"

namespace {

// The synthetic campaigns' evidence is made in code, so their rendering is tested with the
// check of the evidence's records only; the evidence of a real campaign is recomputed
// (ReportIntegrity tests).
cmkf::reports::ReportResult render(const std::filesystem::path& dir,
                                   const cmkf::reports::ReportOptions& o = {}) {
  return cmkf::reports::detail::write_campaign_report(
      dir, o, cmkf::reports::detail::EvidenceCheck::kJudgedRecords);
}

// A synthetic campaign with the evidence `cmkf verify` computes from its data, for the tests of
// `cmkf report` itself (run_report recomputes the evidence).
void write_verified_campaign(const std::filesystem::path& dir) {
  cmkf::reports::testing::write_campaign(dir, cmkf::reports::testing::seed_campaign());
  cmkf::verification::VerifyCommandOptions v;
  v.dir = dir.string();
  (void)cmkf::verification::run_verify(v);
}

namespace fs = std::filesystem;
using cmkf::io::InputError;
using nlohmann::json;

using cmkf::reports::testing::model_campaign;
using cmkf::reports::testing::seed_campaign;
using cmkf::reports::testing::SyntheticCampaign;
using cmkf::reports::testing::write_campaign;

std::string read(const fs::path& p) { return cmkf::reports::testing::read_file(p); }
void write(const fs::path& p, const std::string& text) {
  cmkf::reports::testing::write_file(p, text);
}

std::size_t count(const std::string& hay, const std::string& needle) {
  std::size_t n = 0;
  for (auto pos = hay.find(needle); pos != std::string::npos; pos = hay.find(needle, pos + 1)) ++n;
  return n;
}

// The text of an HTML section from its <h2 id="..."> to the next <h2.
std::string section(const std::string& html, const std::string& id) {
  const auto start = html.find("<h2 id=\"" + id + "\"");
  if (start == std::string::npos) return {};
  const auto end = html.find("<h2", start + 1);
  return html.substr(start, end == std::string::npos ? std::string::npos : end - start);
}

class ReportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // A fresh, empty scratch directory per test.
    dir_ = cmkf::reports::testing::fresh_test_dir("cmkf_report_test");
    fs::create_directories(dir_);
  }
  // CMKF_KEEP_REPORT_TEST_OUTPUT=1 keeps the synthetic campaigns and their reports (e.g. to
  // look at them or to try ci/check-report on one).
  void TearDown() override {
    if (const char* keep = std::getenv("CMKF_KEEP_REPORT_TEST_OUTPUT"); keep && *keep == '1') {
      std::printf("kept %s\n", dir_.c_str());
      return;
    }
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  fs::path dir_;
};

TEST_F(ReportTest, WritesEveryOutputAndEveryFigureIsInlineAndOnDisk) {
  write_campaign(dir_, seed_campaign());
  const auto r = render(dir_);
  EXPECT_EQ(r.verdict, "pass");
  const std::string html = read(r.html);
  const std::string md = read(r.markdown);
  ASSERT_FALSE(html.empty());
  ASSERT_FALSE(md.empty());
  // Every figure of the seed scenario.
  for (const char* id : {"fig2-position", "fig3-velocity", "fig4-bias", "fig5-acceleration",
                         "fig6-qa-error", "nees", "nis", "nees_comp", "window-averages",
                         "whiteness", "theta", "theta_rate", "theta_exceedance", "power"}) {
    EXPECT_NE(std::find(r.figures.begin(), r.figures.end(), id), r.figures.end()) << id;
  }
  for (const auto& id : r.figures) {
    const fs::path svg = dir_ / "figures" / (id + ".svg");
    ASSERT_TRUE(fs::exists(svg)) << svg;
    const std::string svg_text = read(svg);
    EXPECT_EQ(svg_text.rfind("<svg xmlns=\"http://www.w3.org/2000/svg\"", 0), 0U) << id;
    // Inline: the same SVG bytes inside the <figure> of that id.
    EXPECT_EQ(count(html, "<figure id=\"fig-" + id + "\">"), 1U) << id;
    EXPECT_NE(html.find(svg_text), std::string::npos) << id;
    // Embedded once as an image in the Markdown (the matrix may link it again).
    const std::regex image("!\\[Figure [0-9]+\\. [^\\]]*\\]\\(figures/" + id + "\\.svg\\)");
    EXPECT_EQ(
        std::distance(std::sregex_iterator(md.begin(), md.end(), image), std::sregex_iterator()), 1)
        << id;
  }
  // Figures 2-6 of the seed, with 3 raw runs in Fig. 6 (one polyline each).
  const std::string fig6 = read(dir_ / "figures/fig6-qa-error.svg");
  EXPECT_GE(count(fig6, "<polyline"), 3U);
  // No stray partial files.
  for (const auto& e : fs::recursive_directory_iterator(dir_))
    EXPECT_EQ(e.path().filename().string().find(".partial"), std::string::npos) << e.path();
  // Figures are printable without splitting.
  EXPECT_NE(html.find("figure{margin:18px 0;break-inside:avoid"), std::string::npos);
}

TEST_F(ReportTest, MatrixHasEveryRequirementAndTestLinkedToItsFigure) {
  write_campaign(dir_, seed_campaign());
  const auto r = render(dir_);
  const std::string html = read(r.html);
  const std::string md = read(r.markdown);
  const std::string matrix = section(html, "traceability");
  ASSERT_FALSE(matrix.empty());
  const json ev = json::parse(read(dir_ / "evidence.json"));
  for (const auto& q : ev["requirements"]) {
    const std::string id = q["id"];
    EXPECT_NE(matrix.find("<td id=\"req-" + id + "\""), std::string::npos) << id;
    EXPECT_NE(matrix.find(cmkf::reports::xml_escape(q["statement"].get<std::string>())),
              std::string::npos)
        << id;
    EXPECT_NE(md.find("<a id=\"req-" + id + "\"></a>"), std::string::npos) << id;
  }
  for (const auto& t : ev["tests"]) {
    const std::string id = t["id"];
    EXPECT_NE(matrix.find("<td id=\"test-" + id + "\"><code>" + id + "</code>"), std::string::npos)
        << id;
    EXPECT_NE(md.find("<a id=\"test-" + id + "\"></a>`" + id + "`"), std::string::npos) << id;
    // The row links to the figure named in evidence.json.
    // The seed's names for the parameter figures (sv_*) link to the generic ids.
    const std::string fig = cmkf::reports::detail::resolve_figure_id(t["figure"]);
    const auto row_start = matrix.find("<td id=\"test-" + id + "\"");
    const auto row_end = matrix.find("</tr>", row_start);
    const std::string row = matrix.substr(row_start, row_end - row_start);
    if (!fig.empty()) {
      EXPECT_NE(row.find("href=\"#fig-" + fig + "\""), std::string::npos) << row;
    }
    // A test that could not be run is neither a pass nor a fail.
    const bool applicable = !t.contains("applicable") || t["applicable"].get<bool>();
    const std::string result =
        applicable ? "<td class=\"pass\">PASS</td>" : "<td class=\"na\">NOT APPLICABLE</td>";
    EXPECT_NE(row.find(result), std::string::npos) << row;
  }
  EXPECT_TRUE(r.warnings.empty() ||
              std::none_of(r.warnings.begin(), r.warnings.end(), [](const std::string& w) {
                return w.find("evidence.json") != std::string::npos;
              }));
}

TEST_F(ReportTest, EveryLinkResolves) {
  write_campaign(dir_, seed_campaign());
  const auto r = render(dir_);
  const std::string html = read(r.html);
  const std::string md = read(r.markdown);
  std::set<std::string> ids;
  const std::regex id_re("\\sid=\"([^\"]+)\"");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), id_re);
       it != std::sregex_iterator(); ++it)
    ids.insert((*it)[1]);
  const std::regex href_re("href=\"([^\"]*)\"");
  std::size_t links = 0;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), href_re);
       it != std::sregex_iterator(); ++it) {
    const std::string target = (*it)[1];
    ASSERT_FALSE(target.empty());
    ASSERT_EQ(target[0], '#') << "non-local link " << target;
    EXPECT_TRUE(ids.count(target.substr(1))) << "dangling link " << target;
    ++links;
  }
  EXPECT_GT(links, 10U);
  // Markdown: figure links point at files that exist, anchors at <a id> that exist.
  const std::regex md_link("\\]\\(([^)]+)\\)");
  for (auto it = std::sregex_iterator(md.begin(), md.end(), md_link); it != std::sregex_iterator();
       ++it) {
    const std::string target = (*it)[1];
    if (target[0] == '#') {
      EXPECT_NE(md.find("<a id=\"" + target.substr(1) + "\"></a>"), std::string::npos) << target;
    } else {
      EXPECT_TRUE(fs::exists(dir_ / target)) << target;
    }
  }
  // Duplicate ids would make anchors ambiguous.
  std::multiset<std::string> all;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), id_re);
       it != std::sregex_iterator(); ++it)
    all.insert((*it)[1]);
  for (const auto& id : ids) EXPECT_EQ(all.count(id), 1U) << id;
}

TEST_F(ReportTest, NoExternalReferences) {
  SyntheticCampaign s = seed_campaign();
  s.statement_suffix = " <script>alert(1)</script> http://example.com";
  write_campaign(dir_, s);
  const auto r = render(dir_);
  for (const fs::path& p : {r.html, r.markdown}) {
    std::string text = read(p);
    // The only URL allowed is the SVG namespace name (an identifier, never fetched).
    const std::string ns = "http://www.w3.org/2000/svg";
    for (auto pos = text.find(ns); pos != std::string::npos; pos = text.find(ns))
      text.erase(pos, ns.size());
    // The evidence's own text is escaped, so "http://example.com" may appear only as text:
    // check for anything that would make a browser fetch.
    EXPECT_EQ(text.find("<script"), std::string::npos) << p;
    EXPECT_EQ(text.find("<link"), std::string::npos) << p;
    EXPECT_EQ(text.find("<img"), std::string::npos) << p;
    EXPECT_EQ(text.find("<iframe"), std::string::npos) << p;
    EXPECT_EQ(text.find("src="), std::string::npos) << p;
    EXPECT_EQ(text.find("@import"), std::string::npos) << p;
    EXPECT_EQ(text.find("href=\"http"), std::string::npos) << p;
    EXPECT_EQ(text.find("https://"), std::string::npos) << p;
    const std::regex url_fn("url\\((?!#)");
    EXPECT_FALSE(std::regex_search(text, url_fn)) << p;
    if (p == r.html) {
      EXPECT_EQ(count(text, "http://"), 1U) << "only the escaped statement's text";
      EXPECT_NE(text.find("&lt;script&gt;alert(1)&lt;/script&gt;"), std::string::npos);
    }
  }
}

TEST_F(ReportTest, ByteReproducibleAcrossRunsAndDirectories) {
  write_campaign(dir_ / "a", seed_campaign());
  write_campaign(dir_ / "b", seed_campaign());
  const auto r1 = render(dir_ / "a");
  const std::string html1 = read(r1.html), md1 = read(r1.markdown), man1 = read(r1.manifest);
  const auto r2 = render(dir_ / "a");  // again, over its own outputs
  EXPECT_EQ(read(r2.html), html1);
  EXPECT_EQ(read(r2.markdown), md1);
  EXPECT_EQ(read(r2.manifest), man1);
  const auto r3 = render(dir_ / "b");  // another directory name
  EXPECT_EQ(read(r3.html), html1);
  EXPECT_EQ(read(r3.markdown), md1);
  EXPECT_EQ(read(r3.manifest), man1);
  for (const auto& id : r1.figures)
    EXPECT_EQ(read(dir_ / "a/figures" / (id + ".svg")), read(dir_ / "b/figures" / (id + ".svg")))
        << id;
}

TEST_F(ReportTest, ManifestHashesVerify) {
  write_campaign(dir_, seed_campaign());
  const auto r = render(dir_);
  std::istringstream in(read(r.manifest));
  std::string line;
  std::set<std::string> listed;
  std::string previous;
  while (std::getline(in, line)) {
    ASSERT_GT(line.size(), 66U) << line;
    const std::string hash = line.substr(0, 64);
    ASSERT_EQ(line.substr(64, 2), "  ") << line;  // sha256sum text-mode separator
    const std::string path = line.substr(66);
    EXPECT_LT(previous, path) << "sorted, no duplicates";
    previous = path;
    EXPECT_EQ(cmkf::io::sha256_file_hex(dir_ / path), hash) << path;
    listed.insert(path);
  }
  for (const char* p :
       {"campaign.json", "run.json", "ensemble.csv", "runs.csv", "blocks.csv", "evidence.json",
        "power/power.json", "raw/run_0000.csv", "raw/run_0002.csv", "report.html", "report.md"})
    EXPECT_TRUE(listed.count(p)) << p;
  for (const auto& id : r.figures) EXPECT_TRUE(listed.count("figures/" + id + ".svg")) << id;
  EXPECT_FALSE(listed.count("manifest.sha256"));
  // The report itself shows the input hashes.
  EXPECT_NE(read(r.html).find(cmkf::io::sha256_file_hex(dir_ / "evidence.json")),
            std::string::npos);
}

TEST_F(ReportTest, FailingVerdictBannerAndPlainLanguageSummary) {
  SyntheticCampaign s = seed_campaign();
  s.fail = true;
  write_campaign(dir_, s);
  const auto r = render(dir_);
  EXPECT_EQ(r.verdict, "fail");
  const std::string html = read(r.html);
  EXPECT_NE(html.find("class=\"banner fail\""), std::string::npos);
  EXPECT_NE(html.find("VERDICT: FAIL — 1 of 4 requirements not met"), std::string::npos);
  EXPECT_NE(html.find("Failed requirements: <a href=\"#req-R-NEES\">R-NEES</a>"),
            std::string::npos);
  EXPECT_NE(html.find("designed false-alarm probability 0.01"), std::string::npos);
  const std::string summary = section(html, "summary");
  // The failed test is explained (statistic above its region = overconfident) and the early
  // NEES excursion (t < 200 s of 600 s) is described as such.
  EXPECT_NE(summary.find("T-NEES-window measured 9.5, outside the accepted range [5.5, 6.5]"),
            std::string::npos)
      << summary;
  EXPECT_NE(summary.find("overconfident"), std::string::npos);
  EXPECT_NE(summary.find("overconfident during roughly its first 3 min"), std::string::npos)
      << summary;
  EXPECT_NE(section(html, "traceability").find("<td class=\"fail\">FAIL</td>"), std::string::npos);
}

TEST_F(ReportTest, ConfigurationShowsMismatchesAndProvenance) {
  write_campaign(dir_, seed_campaign());
  const auto r = render(dir_);
  const std::string conf = section(read(r.html), "configuration");
  // R_diag differs between truth and filter: the row is highlighted; sigma_ss is not.
  const auto rrow = conf.find("<code>R_diag</code>");
  ASSERT_NE(rrow, std::string::npos);
  const std::string r_row = conf.substr(rrow, conf.find("</tr>", rrow) - rrow);
  EXPECT_NE(r_row.find("class=\"mismatch\""), std::string::npos) << r_row;
  const auto srow = conf.find("<code>sigma_ss</code>");
  ASSERT_NE(srow, std::string::npos);
  EXPECT_EQ(conf.substr(srow, conf.find("</tr>", srow) - srow).find("mismatch"), std::string::npos);
  for (const char* s :
       {"0123456789abcdef0123456789abcdef01234567", "GNU 12.2.0", "-O2", "Release", "ci-runner",
        "3.4.0", "not sharded", "future_key", "kept", "2026-01-02T03:04:05Z"})
    EXPECT_NE(conf.find(s), std::string::npos) << s;
  // The reproducing command, shell-quoted.
  EXPECT_NE(conf.find("<pre>cmkf campaign --scenario seed --seed 7 --runs 20 --out &apos;out "
                      "dir&apos;</pre>"),
            std::string::npos)
      << conf;
}

TEST_F(ReportTest, OptionalInputsMissingAreNotedNotFatal) {
  SyntheticCampaign s = seed_campaign();
  s.raw_runs = 0;
  s.power = false;
  s.blocks = false;
  write_campaign(dir_, s);
  fs::remove_all(dir_ / "raw");
  const auto r = render(dir_);
  for (const char* id : {"fig2-position", "fig6-qa-error", "power", "window-averages"})
    EXPECT_EQ(std::find(r.figures.begin(), r.figures.end(), id), r.figures.end()) << id;
  const std::string html = read(r.html);
  EXPECT_NE(html.find("Figs. 2-6 are omitted"), std::string::npos);
  EXPECT_NE(html.find("no blocks.csv"), std::string::npos);
  // The test that names a figure this report lacks is flagged, not dropped.
  EXPECT_NE(html.find("&apos;window-averages&apos; (not in this report)"), std::string::npos);
  EXPECT_TRUE(std::any_of(r.warnings.begin(), r.warnings.end(), [](const std::string& w) {
    return w.find("window-averages") != std::string::npos;
  }));
}

TEST_F(ReportTest, StaleOutputsOfAnEarlierReportAreRemoved) {
  write_campaign(dir_, seed_campaign());
  (void)render(dir_);
  ASSERT_TRUE(fs::exists(dir_ / "figures/power.svg"));
  write(dir_ / "report.pdf", "%PDF old");
  fs::remove_all(dir_ / "power");
  const auto r = render(dir_);
  EXPECT_FALSE(fs::exists(dir_ / "figures/power.svg"));
  EXPECT_FALSE(fs::exists(dir_ / "report.pdf"));
  EXPECT_EQ(read(r.manifest).find("power"), std::string::npos);
}

// Expects write_report to throw an io::InputError at `file`:`line` whose message contains `what`,
// and to leave no report behind.
void expect_rejected(const fs::path& dir, const std::string& file, long line,
                     const std::string& what) {
  try {
    (void)render(dir);
    ADD_FAILURE() << "no error; expected " << file << ":" << line << ": " << what;
  } catch (const InputError& e) {
    EXPECT_EQ(fs::path(e.file()).filename().string(), fs::path(file).filename().string())
        << e.what();
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).rfind(e.file() + ":" + std::to_string(line) + ": ", 0), 0U)
        << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "report.html"));
  EXPECT_FALSE(fs::exists(dir / "manifest.sha256"));
  if (fs::exists(dir)) {
    for (const auto& e : fs::recursive_directory_iterator(dir)) {
      EXPECT_EQ(e.path().filename().string().find(".partial"), std::string::npos) << e.path();
    }
  }
}

// Replaces the first occurrence of `from` in DIR/file.
void patch(const fs::path& dir, const std::string& file, const std::string& from,
           const std::string& to) {
  std::string text = read(dir / file);
  const auto pos = text.find(from);
  ASSERT_NE(pos, std::string::npos) << from;
  text.replace(pos, from.size(), to);
  write(dir / file, text);
  // A data file is resealed, so that the check behind the integrity records is reached.
  if (file.rfind("campaign.json", 0) != 0 && file.rfind("evidence", 0) != 0 &&
      file.rfind("power", 0) != 0) {
    cmkf::io::seal_campaign_files(dir);
    cmkf::reports::testing::rejudge(dir);
  }
}

// Line (1-based) of the first occurrence of `needle` in DIR/file.
long line_of(const fs::path& dir, const std::string& file, const std::string& needle) {
  const std::string text = read(dir / file);
  const auto pos = text.find(needle);
  EXPECT_NE(pos, std::string::npos) << needle;
  return 1 +
         static_cast<long>(std::count(text.begin(), text.begin() + static_cast<long>(pos), '\n'));
}

// An edit of DIR/file and where it must be rejected: the file (compared by name) and the line,
// `line` or, when `line_text` is given, the line where that text stands in the edited file.
struct PatchCase {
  std::string file, from, to;
  std::string rejected_file;
  long line = 0;
  std::string what;
  std::string line_text = {};
};

TEST_F(ReportTest, BadInputIsRejectedAtFileAndLine) {
  const fs::path d = dir_ / "c";
  auto fresh = [&] {
    fs::remove_all(d);
    write_campaign(d, seed_campaign());
  };
  fresh();
  fs::remove(d / "evidence.json");
  expect_rejected(d, "evidence.json", 0, "cannot open file");

  fresh();
  expect_rejected(dir_ / "nonexistent", "nonexistent", 0, "not a directory");

  fresh();  // a raw file the campaign recorded is gone: no silent "Figs. 2-6 omitted"
  fs::remove(d / "raw" / "run_0001.csv");
  expect_rejected(d, "run_0001.csv", 0, "missing: campaign.json records this data file");

  fresh();  // a non-numeric cell on data line 3 of ensemble.csv
  {
    std::string text = read(d / "ensemble.csv");
    std::size_t pos = 0;
    for (int k = 0; k < 3; ++k) pos = text.find('\n', pos) + 1;  // start of line 4
    const auto comma = text.find(',', pos);
    text.replace(pos, comma - pos, "x7");
    write(d / "ensemble.csv", text);
  }
  expect_rejected(d, "ensemble.csv", 0, "after the campaign wrote it");
  cmkf::io::seal_campaign_files(d);
  cmkf::reports::testing::rejudge(d);
  expect_rejected(d, "ensemble.csv", 4, "is not a number");

  // run.json (the execution's record) belongs to its campaign.json: missing, it is refused.
  fresh();
  fs::remove(d / "run.json");
  expect_rejected(d, "run.json", 0, "cannot open file");

  // One edit each, on a fresh campaign. campaign.json and evidence.json are validated by the
  // format module (campaign_format.hpp, evidence_format.hpp), which locates its errors at the
  // file (line 0) and names the key; campaign.json edited after the campaign wrote it no longer
  // matches its run.json.
  const PatchCase kPatches[] = {
      {"ensemble.csv", "nees_mean", "nees_average", "ensemble.csv", 1,
       "missing column 'nees_mean'"},
      {"runs.csv", "rho_v_y_5", "rho_v_y_6", "runs.csv", 1, "missing column 'rho_v_y_5'"},
      {"raw/run_0001.csv", "theta_S_v_y", "theta_S_v_z", "run_0001.csv", 1,
       "missing column 'theta_S_v_y'"},
      {"campaign.json", std::string(cmkf::io::kCampaignFormat), "cmkf-campaign-9", "campaign.json",
       0, "cmkf-campaign-9"},
      {"campaign.json", "\"measure_every\": 1", "\"measure_every\": 0", "campaign.json", 0,
       "measure_every"},
      {"campaign.json", "\"seed\": 7", "\"seed\":  7", "run.json", 0,
       "belongs to another campaign.json", "campaign_json_sha256"},
      {"evidence.json", "\"passed\": true", "\"passed\": \"yes\"", "evidence.json", 0, "passed"},
      {"evidence.json", "\"verdict\": \"pass\"", "\"verdict\": \"maybe\"", "evidence.json", 0,
       "verdict"},
      // A syntax error: the line of the offending token.
      {"evidence.json", "\"alpha_family\": 0.01,", "\"alpha_family\": 0.01,,", "evidence.json", 0,
       "invalid JSON", ",,"},
      {"evidence.json", "\"requirement\": \"R-NIS\",", "", "evidence.json", 0, "requirement"},
      {"power/power.json", "\"magnitude\": 1.0", "\"magnitude\": \"big\"", "power/power.json", 0,
       "classes[0].magnitude: expected a number", "\"big\""},
  };
  for (const PatchCase& c : kPatches) {
    SCOPED_TRACE(c.file + ": " + c.from + " -> " + c.to);
    fresh();
    patch(d, c.file, c.from, c.to);
    expect_rejected(d, c.rejected_file,
                    c.line_text.empty() ? c.line : line_of(d, c.rejected_file, c.line_text),
                    c.what);
  }
}

// A model file's campaign (3 states, 1 measured component, 2 noise parameters, a measurement
// every 2nd step): the figures are drawn over the model's own names and sizes, and nothing of
// the seed scenario appears.
TEST_F(ReportTest, ModelCampaignDrawsItsOwnStatesParametersAndMeasurements) {
  const SyntheticCampaign s = model_campaign();
  write_campaign(dir_, s);
  const auto r = render(dir_);
  EXPECT_EQ(r.verdict, "pass");
  const auto has = [&](const char* id) {
    return std::find(r.figures.begin(), r.figures.end(), id) != r.figures.end();
  };
  for (const char* id : {"state-errors", "nees", "nis", "nees_comp", "window-averages", "whiteness",
                         "theta", "theta_rate", "theta_exceedance", "power"})
    EXPECT_TRUE(has(id)) << id;
  for (const char* id :
       {"fig2-position", "fig3-velocity", "fig4-bias", "fig5-acceleration", "fig6-qa-error"})
    EXPECT_FALSE(has(id)) << id;

  const auto svg = [&](const std::string& id) { return read(dir_ / "figures" / (id + ".svg")); };
  // One panel per state, titled with the state's name.
  for (const auto& st : s.layout.states) {
    EXPECT_NE(svg("nees_comp").find(">" + st + "</text>"), std::string::npos) << st;
    EXPECT_NE(svg("state-errors").find(">" + st + "</text>"), std::string::npos) << st;
  }
  EXPECT_EQ(count(svg("nees_comp"), "id=\"nees_comp-panel-"), s.layout.states.size());
  // One panel per parameter.
  for (const auto& p : s.layout.parameters)
    for (const char* id : {"theta", "theta_rate", "theta_exceedance"})
      EXPECT_NE(svg(id).find(">" + p + "</text>"), std::string::npos) << id << " " << p;
  // Whiteness over the one measured component and its 3 lags.
  EXPECT_NE(svg("whiteness").find("innovation pos_fix"), std::string::npos);
  // Chi-square regions with n = 3 (NEES) and m = 1 (NIS) degrees of freedom.
  EXPECT_NE(svg("nees").find("expected value 3"), std::string::npos);
  EXPECT_NE(svg("nis").find("expected value 1"), std::string::npos);

  // The tests name the generic figure ids and link to them.
  const std::string html = read(r.html);
  const std::string matrix = section(html, "traceability");
  EXPECT_NE(matrix.find("href=\"#fig-theta_exceedance\""), std::string::npos);
  EXPECT_NE(matrix.find("href=\"#fig-theta_rate\""), std::string::npos);
  EXPECT_TRUE(std::none_of(r.warnings.begin(), r.warnings.end(), [](const std::string& w) {
    return w.find("figure") != std::string::npos;
  }));
  // Nothing of the seed scenario.
  for (const char* seed_only :
       {"acc_err", "Fig. 2", "Fig. 6", "qa_form", "S_v", "Q_a", "accelerometer"})
    EXPECT_EQ(html.find(seed_only), std::string::npos) << seed_only;
  // The model's names in the estimates table and the summary.
  const std::string est = section(html, "estimates");
  EXPECT_NE(est.find("<code>q_acc</code>"), std::string::npos);
  EXPECT_NE(est.find("<code>q_drift</code>"), std::string::npos);
  EXPECT_NE(section(html, "summary").find("model &apos;tracker&apos;"), std::string::npos)
      << section(html, "summary");
}

TEST_F(ReportTest, ModelCampaignIdentifiesTheModelAndHighlightsTheMatricesThatDiffer) {
  write_campaign(dir_, model_campaign());
  const auto r = render(dir_);
  const std::string conf = section(read(r.html), "configuration");
  for (const char* s : {"model file &apos;tracker&apos;", "3 (pos, vel, drift)", "1 (pos_fix)",
                        "2 (q_acc, q_drift)", "every 2 steps (0.2 s)"})
    EXPECT_NE(conf.find(s), std::string::npos) << s;
  const auto row = [&](const std::string& name) {
    const auto at = conf.find("<code>" + name + "</code>");
    EXPECT_NE(at, std::string::npos) << name;
    return at == std::string::npos ? std::string() : conf.substr(at, conf.find("</tr>", at) - at);
  };
  // The filter's R differs from the truth's: highlighted; F is the same: not.
  EXPECT_NE(row("R").find("class=\"mismatch\""), std::string::npos) << row("R");
  EXPECT_EQ(row("F").find("mismatch"), std::string::npos) << row("F");
  EXPECT_NE(row("F").find("same as the truth"), std::string::npos) << row("F");
  // theta0 differs from the true theta by design (the filter estimates it): explained, not
  // flagged.
  EXPECT_EQ(row("θ").find("mismatch"), std::string::npos) << row("θ");
  EXPECT_NE(row("θ").find("initial guess"), std::string::npos) << row("θ");
  // The seed scenario's named-parameter table is not shown.
  EXPECT_EQ(conf.find("Scenario and filter parameters"), std::string::npos);
  // The markdown marks the mismatch too.
  EXPECT_NE(read(r.markdown).find("≠"), std::string::npos);
}

TEST_F(ReportTest, ModelWithoutNoiseParametersOmitsTheParameterFigures) {
  SyntheticCampaign s = model_campaign();
  s.layout.parameters.clear();
  s.theta_true.clear();
  s.theta0.clear();
  s.adaptive = false;
  s.estimator = "fixed";
  write_campaign(dir_, s);
  const auto r = render(dir_);
  for (const char* id : {"theta", "theta_rate", "theta_exceedance"})
    EXPECT_EQ(std::find(r.figures.begin(), r.figures.end(), id), r.figures.end()) << id;
  const std::string html = read(r.html);
  EXPECT_NE(html.find("the model has no noise parameters"), std::string::npos);
  EXPECT_NE(html.find("nothing is estimated"), std::string::npos);
}

TEST_F(ReportTest, RunReportPdfWithoutChromiumIsBadInputAfterWritingHtml) {
  write_verified_campaign(dir_);
  cmkf::reports::ReportCommandOptions o;
  o.dir = dir_.string();
  o.pdf = true;
  o.chromium = (dir_ / "no-such-chromium").string();
  const cmkf::io::CommandSummary refused = cmkf::reports::run_report(o);
  EXPECT_EQ(refused.outcome, cmkf::io::Outcome::BadInput);
  EXPECT_NE(refused.error.find("no-such-chromium:0: --pdf needs Chromium"), std::string::npos)
      << refused.error;
  EXPECT_NE(refused.message.find("report.html"), std::string::npos) << refused.message;
  EXPECT_TRUE(fs::exists(dir_ / "report.html"));
  EXPECT_FALSE(fs::exists(dir_ / "report.pdf"));
  o.pdf = false;
  EXPECT_EQ(cmkf::reports::run_report(o).outcome, cmkf::io::Outcome::Done);
  o.dir.clear();
  EXPECT_THROW((void)cmkf::reports::run_report(o), InputError);
}

// A stop while Chromium prints (after report.html is committed, so the stop thread returns:
// io::stop_on_signal) ends Chromium's process group and removes the partial PDF; the command
// ends Stopped and says what was not made. In a process of its own, since the stop state is
// the process's; the "Chromium" is a script that would wait a minute.
TEST_F(ReportTest, AStopWhilePrintingThePdfEndsChromiumAndLeavesNoPartialFile) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        write_verified_campaign(dir_);
        const fs::path fake = dir_ / "fake-chromium";
        const fs::path pid_file = dir_ / "fake.pid";
        std::ofstream(fake) << "#!/bin/sh\necho $$ > '" << pid_file.string() << ".tmp' && mv '"
                            << pid_file.string() << ".tmp' '" << pid_file.string()
                            << "'\nexec sleep 60\n";
        fs::permissions(fake, fs::perms::owner_all);
        std::thread stopper([&] {
          while (!fs::exists(pid_file)) std::this_thread::sleep_for(std::chrono::milliseconds(5));
          cmkf::io::stop_on_signal("cmkf: interrupted: test");  // returns: a commit was made
        });
        cmkf::reports::ReportCommandOptions o;
        o.dir = dir_.string();
        o.pdf = true;
        o.chromium = fake.string();
        o.pdf_timeout_s = 120.0;
        const cmkf::io::CommandSummary s = cmkf::reports::run_report(o);
        stopper.join();
        long pid = 0;
        std::ifstream(pid_file) >> pid;
        const bool gone = pid > 0 && ::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH;
        const bool ok = s.outcome == cmkf::io::Outcome::Stopped && cmkf::io::stop_pending() &&
                        gone && fs::exists(dir_ / "report.html") &&
                        !fs::exists(dir_ / "report.pdf") &&
                        !fs::exists(dir_ / ".report.pdf.partial");
        std::fprintf(stderr, "outcome %d (%s), chromium gone %d\n", static_cast<int>(s.outcome),
                     s.error.c_str(), gone ? 1 : 0);
        std::exit(ok ? 0 : 1);
      },
      ::testing::ExitedWithCode(0), "outcome .*report.pdf was not made .*report.html is complete");
}

TEST(ReportOptions, BandAlphaOutsideTheUnitIntervalIsRejected) {
  cmkf::reports::ReportOptions o;
  o.band_alpha = 1.5;
  EXPECT_THROW((void)render("/nonexistent", o), cmkf::Error);
}

// ||Q_a_hat - Q_a||_F against the explicit 6x6 matrix difference (docs/math.md, "The seed model
// and the Q_a correction").
TEST(QaErrorNorm, EqualsFrobeniusNormOfTheBlockDiagonalDifference) {
  for (const bool paper : {false, true}) {
    const double T = 0.1, sx = 1e-6, sy = 2e-6, hx = 1.7e-6, hy = 1.1e-6;
    double q[6][6] = {};
    for (int a = 0; a < 2; ++a) {
      const double d = a == 0 ? hx - sx : hy - sy;
      const int o = 3 * a;
      q[o][o] = d * (paper ? T * T * T / 3.0 : T * T * T / 4.0);
      q[o][o + 1] = q[o + 1][o] = d * T * T / 2.0;
      q[o + 1][o + 1] = d * T;
    }
    double f2 = 0.0;
    for (auto& row : q)
      for (double v : row) f2 += v * v;
    const double expected = std::sqrt(f2);
    const double got = cmkf::reports::detail::qa_error_norm(hx, hy, sx, sy, T, paper);
    // Both sides are a handful of correctly rounded operations: a few ulps apart.
    EXPECT_NEAR(got, expected, 8 * std::numeric_limits<double>::epsilon() * expected)
        << "paper=" << paper << " expected " << expected << " got " << got << " diff "
        << got - expected;
  }
}

}  // namespace
