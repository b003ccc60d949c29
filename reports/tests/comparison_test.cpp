// The paired estimator comparison on real, small campaigns run in-process (the campaign engine
// and `cmkf verify`, as `cmkf campaign --set 'filter.estimator=[...]'` runs them): the numbers in
// comparison.json and comparison.csv against a recomputation from each campaign's runs.csv and
// evidence.json, refusal of unpaired campaigns and of a campaign without evidence at FILE:LINE
// with nothing written, byte reproducibility, and the self-contained documents.
#include "cmkf/reports/comparison.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "cmkf/error.hpp"
#include "cmkf/format/campaign_format.hpp"
#include "cmkf/format/csv.hpp"
#include "cmkf/format/evidence_format.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/format/sha256.hpp"
#include "cmkf/montecarlo/campaign.hpp"
#include "cmkf/verification/evidence.hpp"
#include "test_dirs.hpp"

namespace {

namespace fs = std::filesystem;
using cmkf::io::InputError;
using cmkf::reports::write_comparison;
using nlohmann::json;

const std::vector<double> kCheckpoints = {60.0, 300.0, 600.0, 1200.0};
const std::vector<std::string> kOutputs = {"comparison.json",
                                           "comparison.csv",
                                           "comparison.md",
                                           "comparison.html",
                                           "figures/compare_theta_spread.svg",
                                           "figures/compare_efficiency.svg"};

std::string file_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// One small campaign (12 runs of 1200 s, so two 600 s consistency windows) and its evidence.
void verify_quietly(const fs::path& dir) {
  cmkf::verification::VerifyCommandOptions v;
  v.dir = dir.string();
  const cmkf::verification::VerifySummary verdict = cmkf::verification::run_verify(v);
  ASSERT_EQ(verdict.outcome,
            verdict.pass ? cmkf::io::Outcome::Done : cmkf::io::Outcome::VerdictFail);
  ASSERT_NE(verdict.message.find("verdict: "), std::string::npos) << verdict.message;
}

void run_campaign(const fs::path& out, const std::string& estimator, std::uint64_t seed,
                  std::vector<std::string> extra = {}) {
  cmkf::mc::CampaignOptions o;
  o.sets = {"duration=1200.0", "campaign.raw_runs=0",
            "campaign.checkpoints=[60.0,300.0,600.0,1200.0]",
            fmt::format("filter.estimator=\"{}\"", estimator)};
  o.sets.insert(o.sets.end(), extra.begin(), extra.end());
  o.runs = 12;
  o.seed = seed;
  o.threads = 2;
  o.out = out.string();
  ASSERT_EQ(cmkf::mc::run_campaign(o).outcome, cmkf::io::Outcome::Done);
  verify_quietly(out);
}

// Per test: the seed scenario with the cm, ml and fixed (at the true S_v) estimators on
// seed 5, and ml on seed 6 (not paired).
class ComparisonTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = cmkf::reports::testing::fresh_test_dir("cmkf_comparison_test");
    run_campaign(root_ / "cm", "cm", 5);
    run_campaign(root_ / "ml", "ml", 5);
    run_campaign(root_ / "fixed", "fixed", 5, {"filter.S_v0=[1e-6,1e-6]"});
    run_campaign(root_ / "ml_seed6", "ml", 6);
  }
  void TearDown() override {
    const char* keep = std::getenv("CMKF_KEEP_REPORT_TEST_OUTPUT");
    if (keep != nullptr && std::string(keep) == "1") {
      std::printf("kept %s\n", root_.c_str());
    } else {
      std::error_code ec;
      fs::remove_all(root_, ec);
    }
  }
  std::vector<fs::path> paired() const { return {root_ / "cm", root_ / "ml", root_ / "fixed"}; }
  struct Refusal {
    std::string what;
    long line = 0;
  };
  // Comparing `dirs` into root_/out must be refused with an InputError located in `file`, and
  // write nothing (`if_compared`: the failure otherwise). Returns the error's message
  // and line for the checks of each case.
  Refusal expect_refused(const std::vector<fs::path>& dirs, const fs::path& file,
                         const std::string& if_compared) const {
    const fs::path out = root_ / "out";
    Refusal r;
    try {
      write_comparison(out, dirs);
      ADD_FAILURE() << if_compared;
    } catch (const InputError& e) {
      r = {e.what(), e.line()};
      EXPECT_EQ(e.file(), file.string()) << r.what;
    }
    expect_nothing_written(out);
    return r;
  }
  // No comparison file (and no partial one) exists below `out`.
  static void expect_nothing_written(const fs::path& out) {
    if (!fs::exists(out)) return;
    for (const auto& e : fs::recursive_directory_iterator(out)) {
      const std::string name = e.path().filename().string();
      EXPECT_EQ(name.find("comparison"), std::string::npos) << e.path();
      EXPECT_EQ(name.find(".partial"), std::string::npos) << e.path();
      EXPECT_NE(e.path().extension(), ".svg") << e.path();
    }
  }
  fs::path root_;
};

double number(const json& j) {
  return j.is_null() ? std::numeric_limits<double>::quiet_NaN() : j.get<double>();
}

void expect_close(double got, double want, const std::string& what) {
  if (std::isnan(want)) {
    EXPECT_TRUE(std::isnan(got)) << what << ": " << got;
    return;
  }
  EXPECT_NEAR(got, want, 1e-12 * std::abs(want) + 1e-300) << what;
}

TEST_F(ComparisonTest, NumbersEqualRecomputationFromRunsAndEvidence) {
  const fs::path out = root_;
  const auto r = write_comparison(out, paired());
  EXPECT_EQ(r.estimators, (std::vector<std::string>{"cm", "ml", "fixed"}));
  const json cmp = json::parse(file_text(r.json));
  EXPECT_EQ(cmp["format"], "cmkf-comparison-3");
  EXPECT_EQ(cmp["seed"], 5);
  EXPECT_TRUE(cmp["seed"].is_number_integer());  // as recorded, not through a double
  EXPECT_EQ(cmp["runs"], 12);
  EXPECT_EQ(cmp["checkpoints"].get<std::vector<double>>(), kCheckpoints);
  ASSERT_EQ(cmp["estimators"].size(), 3U);

  for (const auto& est : cmp["estimators"]) {
    const std::string name = est["name"];
    SCOPED_TRACE(name);
    EXPECT_EQ(est["dir"], name);  // relative to the output directory
    const fs::path dir = root_ / name;
    const cmkf::io::CampaignInfo info =
        cmkf::io::read_campaign_info((dir / "campaign.json").string());
    const cmkf::io::Evidence evidence = cmkf::io::read_evidence((dir / "evidence.json").string());
    EXPECT_EQ(info.seed, 5U);
    EXPECT_EQ(est["verdict"], evidence.pass ? "pass" : "fail");
    EXPECT_EQ(est["failed_requirements"].get<std::vector<std::string>>(),
              evidence.failed_requirements);
    if (evidence.consistency.consistent_from)
      EXPECT_EQ(number(est["consistent_from"]), *evidence.consistency.consistent_from);
    else
      EXPECT_TRUE(est["consistent_from"].is_null());
    EXPECT_EQ(number(est["consistency_window"]), evidence.consistency.window_length);
    const auto runs = cmkf::io::read_csv_any((dir / "runs.csv").string());
    ASSERT_EQ(runs.rows.size(), 12U);
    // Runs lost, recomputed: refused raw estimates per run, and divergence at the last
    // checkpoint (a raw estimate not finite, not positive or beyond a factor 10 of the truth).
    {
      const std::size_t ci = cmkf::io::column(runs, "inadmissible_steps");
      std::int64_t with = 0, divergent = 0;
      double sum = 0.0;
      for (std::size_t row = 0; row < runs.rows.size(); ++row) {
        sum += runs.rows[row][ci];
        with += runs.rows[row][ci] > 0.0 ? 1 : 0;
        bool off = false;
        for (std::size_t a = 0; a < info.layout.parameters.size(); ++a) {
          const double truth = info.truth.theta(static_cast<Eigen::Index>(a));
          const double v = runs.rows[row][cmkf::io::column(
              runs,
              cmkf::io::col::theta_raw_at(info.layout.parameters[a], info.checkpoints.back()))];
          off = off || !std::isfinite(v) || v <= 0.0 || v > 10.0 * truth || v < truth / 10.0;
        }
        divergent += off ? 1 : 0;
      }
      EXPECT_EQ(est["runs_with_refused_estimates"].get<std::int64_t>(), with);
      EXPECT_DOUBLE_EQ(number(est["refused_steps_per_run"]), sum / 12.0);
      EXPECT_EQ(est["divergent_runs"].get<std::int64_t>(), divergent);
      if (name == "fixed") {
        EXPECT_EQ(with, 0);
        EXPECT_EQ(divergent, 0);
      }
    }

    ASSERT_EQ(est["parameters"].size(), info.layout.parameters.size());
    for (std::size_t a = 0; a < info.layout.parameters.size(); ++a) {
      const json& ax = est["parameters"][a];
      const std::string param = ax["parameter"];
      EXPECT_EQ(param, info.layout.parameters[a]);
      const cmkf::io::ParameterConvergence* conv = nullptr;
      for (const auto& c : evidence.convergence)
        if (c.parameter == param) conv = &c;
      ASSERT_NE(conv, nullptr) << param;
      const double truth = info.truth.theta[static_cast<Eigen::Index>(a)];
      EXPECT_EQ(number(ax["truth"]), truth);
      for (std::size_t k = 0; k < kCheckpoints.size(); ++k) {
        const json& p = ax["checkpoints"][k];
        SCOPED_TRACE(fmt::format("parameter {} t {}", param, kCheckpoints[k]));
        EXPECT_EQ(p["t"].get<double>(), kCheckpoints[k]);
        // The runs' raw estimates at this checkpoint.
        const std::size_t col =
            cmkf::io::column(runs, cmkf::io::col::theta_raw_at(param, kCheckpoints[k]));
        std::vector<double> v;
        for (const auto& row : runs.rows) v.push_back(row[col]);
        long double sum = 0.0L;
        for (const double e : v) sum += e;
        const double mean = static_cast<double>(sum / v.size());
        long double ss = 0.0L;
        for (const double e : v) ss += (e - static_cast<long double>(mean)) * (e - mean);
        double sd = std::sqrt(static_cast<double>(ss / (v.size() - 1)));
        const bool constant = std::all_of(v.begin(), v.end(), [&](double e) { return e == v[0]; });
        if (constant) sd = 0.0;
        EXPECT_EQ(constant, name == "fixed");
        const double crb = conv->crb_sd[k];
        const double n = static_cast<double>(v.size());
        expect_close(number(p["runs"]), n, "runs");
        expect_close(number(p["mean"]), mean, "mean");
        expect_close(number(p["sd"]), sd, "sd");
        expect_close(number(p["rel_bias"]), mean / truth - 1.0, "rel_bias");
        expect_close(number(p["rel_bias_se"]), sd / std::sqrt(n) / truth, "rel_bias_se");
        expect_close(number(p["mc_rel_sd"]), sd / truth, "mc_rel_sd");
        expect_close(number(p["crb_sd"]), crb, "crb_sd");
        expect_close(number(p["crb_rel_sd"]), crb / truth, "crb_rel_sd");
        expect_close(number(p["predicted_sd"]), conv->predicted_sd[k], "predicted_sd");
        expect_close(number(p["predicted_rel_sd"]), conv->predicted_sd[k] / truth,
                     "predicted_rel_sd");
        if (constant) {
          // The fixed estimator does not move: no efficiency and no ratio to the bound.
          EXPECT_TRUE(p["efficiency"].is_null());
          EXPECT_TRUE(p["sd_over_crb"].is_null());
        } else {
          ASSERT_GT(crb, 0.0);
          expect_close(number(p["efficiency"]), crb * crb / (sd * sd), "efficiency");
          expect_close(number(p["sd_over_crb"]), sd / crb, "sd_over_crb");
          // cmkf verify recorded the same numbers.
          EXPECT_NEAR(number(p["mean"]), conv->mean[k], 1e-12 * mean);
          EXPECT_NEAR(number(p["sd"]), conv->mc_sd[k], 1e-9 * sd);
          EXPECT_NEAR(number(p["efficiency"]), conv->efficiency[k], 1e-9 * number(p["efficiency"]));
          // The intervals contain the estimates.
          EXPECT_LT(number(p["mc_rel_sd_interval"][0]), sd / truth);
          EXPECT_GT(number(p["mc_rel_sd_interval"][1]), sd / truth);
          EXPECT_LT(number(p["efficiency_interval"][0]), number(p["efficiency"]));
          EXPECT_GT(number(p["efficiency_interval"][1]), number(p["efficiency"]));
        }
      }
    }
  }
  // Every input is listed with its hash, relative to the output directory.
  std::set<std::string> inputs;
  for (const auto& f : cmp["inputs"]) inputs.insert(f["file"].get<std::string>());
  for (const char* name : {"cm", "ml", "fixed"})
    for (const char* file : {"campaign.json", "runs.csv", "ensemble.csv", "evidence.json"})
      EXPECT_TRUE(inputs.count(fmt::format("{}/{}", name, file))) << name << "/" << file;
  EXPECT_TRUE(r.warnings.empty()) << r.warnings.front();
}

TEST_F(ComparisonTest, CsvHasOneRowPerEstimatorParameterAndCheckpointWithTheJsonNumbers) {
  const auto r = write_comparison(root_ / "out", paired());
  const json cmp = json::parse(file_text(r.json));
  std::ifstream in(r.csv);
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  const std::string header = line;
  EXPECT_EQ(
      header.rfind("estimator,parameter,t,runs,truth,mean,sd,rel_bias,rel_bias_se,mc_rel_sd,", 0),
      0U);
  std::vector<std::vector<std::string>> rows;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::size_t start = 0;
    for (std::size_t pos; (pos = line.find(',', start)) != std::string::npos; start = pos + 1)
      cells.push_back(line.substr(start, pos - start));
    cells.push_back(line.substr(start));
    rows.push_back(cells);
  }
  ASSERT_EQ(rows.size(), 3U * 2U * kCheckpoints.size());
  std::size_t i = 0;
  for (const auto& est : cmp["estimators"])
    for (const auto& ax : est["parameters"])
      for (const auto& p : ax["checkpoints"]) {
        const auto& row = rows[i++];
        ASSERT_EQ(row.size(), 20U);
        EXPECT_EQ(row[0], est["name"]);
        EXPECT_EQ(row[1], ax["parameter"]);
        EXPECT_EQ(std::stod(row[2]), p["t"].get<double>());
        EXPECT_EQ(std::stod(row[5]), p["mean"].get<double>());  // round-trip decimals
        if (p["efficiency"].is_null())
          EXPECT_EQ(row[15], "");  // undefined: an empty cell
        else
          EXPECT_EQ(std::stod(row[15]), p["efficiency"].get<double>());
      }
}

TEST_F(ComparisonTest, UnpairedCampaignsAreRefusedAtTheDifferingFile) {
  const fs::path file = root_ / "ml_seed6" / "campaign.json";
  const Refusal seeds = expect_refused({root_ / "ml", root_ / "ml_seed6"}, file,
                                       "campaigns with different seeds were compared");
  EXPECT_EQ(seeds.what.find('\n'), std::string::npos) << seeds.what;  // one line
  EXPECT_NE(seeds.what.find(": seed: 6 here but 5 in "), std::string::npos) << seeds.what;
  EXPECT_NE(seeds.what.find("paired"), std::string::npos) << seeds.what;
  {  // The line is that of the top-level seed in the differing file.
    std::ifstream in(file);
    std::string line;
    long seed_line = 0;
    for (long n = 1; std::getline(in, line); ++n)
      if (line.rfind("  \"seed\": 6", 0) == 0) seed_line = n;
    ASSERT_GT(seed_line, 0);
    EXPECT_EQ(seeds.line, seed_line) << seeds.what;
  }

  // A different truth, located at the differing value.
  fs::copy(root_ / "ml", root_ / "ml_truth", fs::copy_options::recursive);
  json c = json::parse(file_text(root_ / "ml_truth" / "campaign.json"));
  c["model"]["truth"]["theta"][1] = 2e-6;
  std::ofstream(root_ / "ml_truth" / "campaign.json") << c.dump(2) << "\n";
  {  // run.json tied to the edited bytes, as a campaign with that truth would have written it
    json run = json::parse(file_text(root_ / "ml_truth" / "run.json"));
    run["campaign_json_sha256"] = cmkf::io::sha256_hex(c.dump(2) + "\n");
    std::ofstream(root_ / "ml_truth" / "run.json") << run.dump(2) << "\n";
  }
  verify_quietly(root_ / "ml_truth");  // its evidence judged the edited truth
  const Refusal truths =
      expect_refused({root_ / "cm", root_ / "ml_truth"}, root_ / "ml_truth" / "campaign.json",
                     "campaigns with different truths were compared");
  EXPECT_NE(truths.what.find(": model.truth.theta[1]: 2e-06 here but 1e-06 in "), std::string::npos)
      << truths.what;
  EXPECT_GT(truths.line, 0) << truths.what;
}

TEST_F(ComparisonTest, MissingEvidenceIsRefusedAndNothingIsWritten) {
  fs::copy(root_ / "ml", root_ / "ml_unverified", fs::copy_options::recursive);
  fs::remove(root_ / "ml_unverified" / "evidence.json");
  const Refusal r = expect_refused({root_ / "cm", root_ / "ml_unverified"},
                                   root_ / "ml_unverified" / "evidence.json",
                                   "a campaign without evidence.json was compared");
  EXPECT_NE(r.what.find("cannot open"), std::string::npos) << r.what;
}

TEST_F(ComparisonTest, EditedEvidenceIsRefusedAndNothingIsWritten) {
  // The comparison shows what `cmkf verify` computes from the checked data: an evidence.json
  // that records another mean than its runs.csv gives is refused, naming the difference.
  fs::copy(root_ / "ml", root_ / "ml_stale", fs::copy_options::recursive);
  json ev = json::parse(file_text(root_ / "ml_stale" / "evidence.json"));
  ev["convergence"]["parameters"][1]["mean"][2] = 3e-6;
  std::ofstream(root_ / "ml_stale" / "evidence.json") << ev.dump(2) << "\n";
  const Refusal r =
      expect_refused({root_ / "cm", root_ / "ml_stale"}, root_ / "ml_stale" / "evidence.json",
                     "an edited evidence.json was compared");
  EXPECT_NE(r.what.find("/convergence/parameters/1/mean/2"), std::string::npos) << r.what;
}

TEST_F(ComparisonTest, SameInputsGiveTheSameBytes) {
  // Twice into one directory, and into another directory at the same depth: the campaigns are
  // recorded relative to the output directory, so the bytes do not depend on where it is.
  const auto first = write_comparison(root_ / "a", paired());
  std::vector<std::string> bytes;
  for (const auto& f : kOutputs) bytes.push_back(file_text(root_ / "a" / f));
  write_comparison(root_ / "a", paired());
  write_comparison(root_ / "b", paired());
  for (std::size_t i = 0; i < kOutputs.size(); ++i) {
    EXPECT_FALSE(bytes[i].empty()) << kOutputs[i];
    EXPECT_EQ(file_text(root_ / "a" / kOutputs[i]), bytes[i]) << kOutputs[i];
    EXPECT_EQ(file_text(root_ / "b" / kOutputs[i]), bytes[i]) << kOutputs[i];
  }
  EXPECT_EQ(first.figures,
            (std::vector<std::string>{"compare_theta_spread", "compare_efficiency"}));
}

TEST_F(ComparisonTest, DocumentsAreSelfContainedAndShowEveryEstimator) {
  const auto r = write_comparison(root_, paired());
  const std::string html = file_text(r.html);
  const std::string md = file_text(r.markdown);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  // The only URL is the SVG namespace.
  for (std::size_t pos = html.find("http"); pos != std::string::npos;
       pos = html.find("http", pos + 1))
    EXPECT_EQ(html.compare(pos, 26, "http://www.w3.org/2000/svg"), 0) << html.substr(pos, 60);
  for (const auto& id : r.figures) {
    const std::string svg = file_text(root_ / "figures" / (id + ".svg"));
    ASSERT_FALSE(svg.empty()) << id;
    EXPECT_NE(html.find(svg), std::string::npos) << id;  // inline, same bytes
    EXPECT_NE(md.find("](figures/" + id + ".svg)"), std::string::npos) << id;
  }
  for (const char* name : {"cm", "ml", "fixed"}) {
    EXPECT_NE(html.find(fmt::format("<h2 id=\"est-{}\">Estimator {}</h2>", name, name)),
              std::string::npos)
        << name;
    EXPECT_NE(md.find(fmt::format("## Estimator {}", name)), std::string::npos) << name;
  }
  EXPECT_NE(md.find("| Estimator | Verdict | Failed requirements | Relative bias | Relative sd | "
                    "sd / CRB | Efficiency | NEES/NIS consistent from |"),
            std::string::npos);
  EXPECT_NE(md.find("seed 5, 12 runs"), std::string::npos);
  // The fixed estimator's zero spread is said, not drawn on the log axes.
  EXPECT_NE(md.find("fixed: no positive spread"), std::string::npos);
  const std::string spread = file_text(root_ / "figures/compare_theta_spread.svg");
  EXPECT_NE(spread.find("Cramér-Rao bound"), std::string::npos);
  EXPECT_EQ(spread.find("fixed: Monte Carlo"), std::string::npos);
}

TEST_F(ComparisonTest, RunCompareWritesAndRefusesBadArguments) {
  cmkf::reports::CompareCommandOptions o;
  o.out = (root_ / "cli").string();
  o.dirs = {(root_ / "cm").string(), (root_ / "ml").string()};
  EXPECT_EQ(cmkf::reports::run_compare(o).outcome, cmkf::io::Outcome::Done);
  EXPECT_TRUE(fs::exists(root_ / "cli" / "comparison.html"));

  o.dirs = {(root_ / "cm").string()};
  EXPECT_THROW(
      {
        try {
          cmkf::reports::run_compare(o);
        } catch (const InputError& e) {
          EXPECT_EQ(e.file(), "<command line>");
          throw;
        }
      },
      InputError);
  o.dirs = {(root_ / "cm").string(), (root_ / "cm" / ".").string()};
  EXPECT_THROW(cmkf::reports::run_compare(o), InputError);

  cmkf::reports::ComparisonOptions bad;
  bad.confidence = 1.5;
  EXPECT_THROW(write_comparison(root_ / "cli", {root_ / "cm", root_ / "ml"}, bad), cmkf::Error);
}

}  // namespace
