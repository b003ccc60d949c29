// `cmkf verify` on a recording's estimate folder (evidence.hpp verify_recording): a folder
// written as `cmkf estimate` writes it, with innovations drawn white and Gaussian (a consistent
// filter), passes; a wrong scale, correlation or heavy tails fail their requirement; the checks
// that need the truth are not applicable, never passed; a missing, altered or foreign file is
// refused; a recording shorter than every window verifies nothing and fails.
#include <gtest/gtest.h>

#include <unistd.h>
#include <functional>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>

#include "cmkf/format/campaign_format.hpp"
#include "cmkf/format/estimate_format.hpp"
#include "cmkf/format/file_records.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/format/sha256.hpp"
#include "cmkf/normal_stream.hpp"
#include "cmkf/verification/evidence.hpp"
#include "evidence_test_support.hpp"

namespace {

namespace fs = std::filesystem;
using cmkf::io::InputError;

struct Folder {
  fs::path dir = fs::temp_directory_path() / ("cmkf_recording_" + std::to_string(::getpid()));
  Folder() {
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  ~Folder() { fs::remove_all(dir); }
};

// How the synthetic innovations depart from white unit Gaussians.
struct Departure {
  double scale = 1.0;  // every w multiplied
  double ar = 0.0;     // w_t = ar w_{t-1} + sqrt(1 - ar^2) e_t
  bool heavy = false;  // e_t Student-t(5) scaled to unit variance
};

// estimate.json and the run.json tied to it, as `cmkf estimate` writes them (a test that edits
// estimate.json writes it through here to reach the checks behind the tie).
void write_estimate_json(const fs::path& dir, const nlohmann::json& j) {
  const std::string text = j.dump(2) + "\n";
  std::ofstream(dir / cmkf::io::files::kEstimateJson) << text;
  const nlohmann::json run = {{"format", cmkf::io::kEstimateRunFormat},
                              {"estimate_json_sha256", cmkf::io::sha256_hex(text)}};
  std::ofstream(dir / cmkf::io::files::kRunJson) << run.dump(2) << "\n";
}

// The folder of a 10 Hz recording of `duration` s (an update every 0.1 s after t0 = 100 s).
// `edited`: the updates (1-based) the innovation gate edited; `missing`: fixes missing.
void write_folder(const fs::path& dir, double duration, const Departure& how, std::uint64_t seed,
                  const nlohmann::json& halves = nullptr, const std::vector<int>& edited = {},
                  std::int64_t missing = 0, std::pair<int, int> gap = {0, 0}) {
  const std::vector<std::string> names{"r_x", "v_x", "r_y", "v_y"};
  cmkf::NormalStream rng({seed, 0, 0});
  std::ofstream innov(dir / cmkf::io::files::kInnovationsCsv);
  const auto header = cmkf::io::innovations_header(names);
  for (std::size_t i = 0; i < header.size(); ++i) innov << (i ? "," : "") << header[i];
  innov << "\n";
  std::vector<double> w(4, 0.0);
  const auto draw = [&] {
    if (!how.heavy) return rng.normal();
    double chi2 = 0.0;
    for (int k = 0; k < 5; ++k) {
      const double z = rng.normal();
      chi2 += z * z;
    }
    return rng.normal() / std::sqrt(chi2 / 5.0) * std::sqrt(3.0 / 5.0);
  };
  const auto steps = static_cast<int>(std::lround(duration / 0.1));
  for (int k = 1; k <= steps; ++k) {
    double nis = 0.0;
    for (double& x : w) {
      x = how.ar * x + std::sqrt(1.0 - how.ar * how.ar) * draw();
      nis += (how.scale * x) * (how.scale * x);
    }
    if (k >= gap.first && k < gap.second) continue;  // updates a gap took
    innov << fmt::format("{},{}", 100.0 + 0.1 * k, nis);
    for (double x : w) innov << "," << how.scale * x;
    for (int rep = 0; rep < 2; ++rep)
      for (double x : w) innov << "," << (rep ? 1.0 : how.scale * x);  // nu = w, sd 1
    innov << (std::find(edited.begin(), edited.end(), k) != edited.end() ? ",1\n" : ",0\n");
  }
  innov.close();
  std::ofstream(dir / cmkf::io::files::kHistoryCsv) << "t,S_vx\n100,1e-6\n";
  nlohmann::json j;
  j["format"] = cmkf::io::kEstimateFormat;
  j["estimator"] = halves.is_null() ? "fixed" : "ml";
  j["halves"] = halves;
  j["t0"] = 100.0;
  j["duration"] = duration;
  j["measurements"] = std::lround(duration / 0.1) - (gap.second - gap.first);
  j["measurement_names"] = names;
  j["missing_fixes"] = missing;
  j["gate"] = edited.empty() ? nlohmann::json() : nlohmann::json{{"probability", 1e-4}};
  j["edited_fixes"] = edited.size();
  j["edited_t"] = nlohmann::json::array();
  for (int k : edited) j["edited_t"].push_back(100.0 + 0.1 * k);
  j["files"] = cmkf::io::file_records_json(
      {cmkf::io::record_file(dir, std::string(cmkf::io::files::kHistoryCsv)),
       cmkf::io::record_file(dir, std::string(cmkf::io::files::kInnovationsCsv))});
  write_estimate_json(dir, j);
}

const cmkf::io::CheckResult& check(const cmkf::io::Evidence& ev, const std::string& id) {
  const auto it =
      std::find_if(ev.tests.begin(), ev.tests.end(), [&](const auto& c) { return c.id == id; });
  if (it == ev.tests.end()) throw std::runtime_error("no check " + id);
  return *it;
}

using cmkf::io::requirement_failed;

TEST(RecordingVerify, AConsistentFilterPassesAndTruthChecksAreNotApplicable) {
  Folder f;
  write_folder(f.dir, 3600.0, {}, 1);
  const auto ev = cmkf::verification::verify_recording(f.dir);
  EXPECT_TRUE(ev.pass) << ev.message;
  EXPECT_EQ(ev.runs, 1);
  EXPECT_EQ(ev.model_kind, "recording");
  std::size_t applicable = 0;
  for (const auto& c : ev.tests) applicable += c.applicable ? 1 : 0;
  // NIS in two windows, per component 5 lags and Ljung-Box, per component Jarque-Bera.
  EXPECT_EQ(applicable, 2u + 4u * 6u + 4u);
  const auto& nees = check(ev, "REQ-NEES-01");
  EXPECT_FALSE(nees.applicable);
  EXPECT_NE(nees.note.find("needs the truth"), std::string::npos);
  EXPECT_TRUE(check(ev, "REQ-WHITE-01.v_y.ljung_box").applicable);
}

TEST(RecordingVerify, EachDepartureFailsItsRequirement) {
  Folder f;
  write_folder(f.dir, 3600.0, {.scale = 1.05}, 2);  // NIS 10% high
  auto ev = cmkf::verification::verify_recording(f.dir);
  EXPECT_FALSE(ev.pass);
  EXPECT_TRUE(requirement_failed(ev, "REQ-NIS-01")) << ev.message;
  write_folder(f.dir, 3600.0, {.ar = 0.1}, 3);  // correlated at lag 1
  ev = cmkf::verification::verify_recording(f.dir);
  EXPECT_TRUE(requirement_failed(ev, "REQ-WHITE-01")) << ev.message;
  EXPECT_FALSE(check(ev, "REQ-WHITE-01.r_x.ljung_box").passed);
  write_folder(f.dir, 3600.0, {.heavy = true}, 4);  // the same variance, heavy tails
  ev = cmkf::verification::verify_recording(f.dir);
  EXPECT_TRUE(requirement_failed(ev, "REQ-GAUSS-01")) << ev.message;
  EXPECT_FALSE(requirement_failed(ev, "REQ-WHITE-01")) << ev.message;
}

// The halves' estimates: stable within their standard errors passes, a jump of 5 of them
// fails REQ-SV-05; a fixed filter has no such check.
TEST(RecordingVerify, TheHalvesEstimatesMustAgree) {
  Folder f;
  const auto halves = [](double second) {
    return nlohmann::json{{"split_t", 1800.0},
                          {"first", {{"S_v", {1e-6, 1e-6}}, {"S_v_sd", {2e-8, 2e-8}}}},
                          {"second", {{"S_v", {second, 1e-6}}, {"S_v_sd", {2e-8, 2e-8}}}}};
  };
  write_folder(f.dir, 3600.0, {}, 7, halves(1.02e-6));
  auto ev = cmkf::verification::verify_recording(f.dir);
  EXPECT_TRUE(check(ev, "REQ-SV-05.S_v_x").applicable);
  EXPECT_FALSE(requirement_failed(ev, "REQ-SV-05")) << ev.message;
  write_folder(f.dir, 3600.0, {}, 7, halves(1e-6 + 5.0 * std::sqrt(2.0) * 2e-8));
  ev = cmkf::verification::verify_recording(f.dir);
  EXPECT_TRUE(requirement_failed(ev, "REQ-SV-05")) << ev.message;
  EXPECT_TRUE(check(ev, "REQ-SV-05.S_v_y").passed);
  write_folder(f.dir, 3600.0, {}, 7);
  ev = cmkf::verification::verify_recording(f.dir);
  EXPECT_FALSE(check(ev, "REQ-SV-05").applicable);
}

TEST(RecordingVerify, MissingAlteredOrForeignFilesAreRefused) {
  Folder f;
  write_folder(f.dir, 1200.0, {}, 5);
  {  // one digit changed after the estimate recorded the file
    std::fstream io(f.dir / cmkf::io::files::kInnovationsCsv, std::ios::in | std::ios::out);
    io.seekp(200);
    io.put(io.peek() == '1' ? '2' : '1');
  }
  EXPECT_THROW((void)cmkf::verification::verify_recording(f.dir), InputError);
  write_folder(f.dir, 1200.0, {}, 5);
  fs::remove(f.dir / cmkf::io::files::kInnovationsCsv);
  try {
    (void)cmkf::verification::verify_recording(f.dir);
    FAIL() << "verified without innovations.csv";
  } catch (const InputError& e) {
    EXPECT_NE(e.file().find("innovations.csv"), std::string::npos) << e.what();
  }
  write_folder(f.dir, 1200.0, {}, 5);
  write_estimate_json(f.dir, {{"estimator", "cm"}});
  EXPECT_THROW((void)cmkf::verification::verify_recording(f.dir), InputError);
  // A duration edited upward: the innovations no longer cover it (windows would fall empty).
  write_folder(f.dir, 1200.0, {}, 5);
  {
    const auto path = f.dir / cmkf::io::files::kEstimateJson;
    nlohmann::json j = nlohmann::json::parse(std::ifstream(path));
    j["duration"] = 3600.0;
    write_estimate_json(f.dir, j);
  }
  EXPECT_THROW((void)cmkf::verification::verify_recording(f.dir), InputError);
  // The halves' entry removed: an altered estimate.json, not a stability check skipped.
  write_folder(f.dir, 1200.0, {}, 5);
  {
    const auto path = f.dir / cmkf::io::files::kEstimateJson;
    nlohmann::json j = nlohmann::json::parse(std::ifstream(path));
    j.erase("halves");
    write_estimate_json(f.dir, j);
  }
  EXPECT_THROW((void)cmkf::verification::verify_recording(f.dir), InputError);
  // Any edit of estimate.json that run.json does not record is refused there: estimate.json
  // holds every other record (docs/robustness.md, "The rule").
  write_folder(f.dir, 1200.0, {}, 5);
  {
    const auto path = f.dir / cmkf::io::files::kEstimateJson;
    nlohmann::json j = nlohmann::json::parse(std::ifstream(path));
    j["estimator"] = "cm";
    std::ofstream(path) << j.dump(2) << "\n";
  }
  try {
    (void)cmkf::verification::verify_recording(f.dir);
    FAIL() << "verified an estimate.json that run.json does not record";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("run.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("belongs to another estimate.json"), std::string::npos);
  }
  std::filesystem::remove(f.dir / cmkf::io::files::kRunJson);
  EXPECT_THROW((void)cmkf::verification::verify_recording(f.dir), InputError);
}

// Missing and edited fixes are counted in the evidence; the edited ones are those
// innovations.csv marks, and estimate.json must say the same (docs/math.md, "Missing and
// edited measurements").
// estimate.json of format 2 named covariance matching "seed": still verified, its estimator read
// as "cm" (format/include/cmkf/format/estimator_name.hpp); format 3 keeps every name as written.
TEST(RecordingVerify, Format2IsReadWithTheCurrentEstimatorName) {
  Folder f;
  const nlohmann::json same{{"S_v", {1e-6, 1e-6}}, {"S_v_sd", {2e-8, 2e-8}}};
  write_folder(f.dir, 1200.0, {}, 5, {{"split_t", 600.0}, {"first", same}, {"second", same}});
  nlohmann::json j = nlohmann::json::parse(std::ifstream(f.dir / cmkf::io::files::kEstimateJson));
  j["format"] = std::string(cmkf::io::kEstimateFormatOldEstimatorName);
  j["estimator"] = "seed";
  write_estimate_json(f.dir, j);
  EXPECT_EQ(cmkf::verification::verify_recording(f.dir).estimator, "cm");
  j["format"] = std::string(cmkf::io::kEstimateFormat);
  write_estimate_json(f.dir, j);
  EXPECT_EQ(cmkf::verification::verify_recording(f.dir).estimator, "seed");
  j["format"] = "cmkf-estimate-1";
  write_estimate_json(f.dir, j);
  EXPECT_THROW((void)cmkf::verification::verify_recording(f.dir), InputError);
}

TEST(RecordingVerify, EditedAndMissingFixesAreCountedAndCrossChecked) {
  Folder f;
  write_folder(f.dir, 1200.0, {}, 8, nullptr, {2000, 7000}, 3);
  const auto ev = cmkf::verification::verify_recording(f.dir);
  EXPECT_EQ(ev.editing.missing_fixes, 3);
  EXPECT_DOUBLE_EQ(ev.editing.gate_probability, 1e-4);
  ASSERT_EQ(ev.editing.edited_t.size(), 2u);
  EXPECT_NEAR(ev.editing.edited_t[0], 200.0, 1e-9);  // s after the first fix
  EXPECT_NE(ev.message.find("3 fixes missing from the recording, 2 edited by the gate"),
            std::string::npos)
      << ev.message;
  const auto j = ev.to_json();
  EXPECT_EQ(j.at("editing").at("edited_fixes"), 2);
  EXPECT_EQ(cmkf::io::evidence_from_json(j, "evidence.json").editing.edited_t, ev.editing.edited_t);
  const auto edit_json = [&](const std::function<void(nlohmann::json&)>& change) {
    const auto path = f.dir / cmkf::io::files::kEstimateJson;
    nlohmann::json e = nlohmann::json::parse(std::ifstream(path));
    change(e);
    write_estimate_json(f.dir, e);
  };
  // estimate.json counting one edited fix fewer than innovations.csv marks.
  edit_json([](nlohmann::json& e) {
    e["edited_fixes"] = 1;
    e["edited_t"].erase(1);
  });
  EXPECT_THROW((void)cmkf::verification::verify_recording(f.dir), InputError);
  // Edited fixes without a gate.
  write_folder(f.dir, 1200.0, {}, 8, nullptr, {2000, 7000}, 3);
  edit_json([](nlohmann::json& e) { e["gate"] = nullptr; });
  EXPECT_THROW((void)cmkf::verification::verify_recording(f.dir), InputError);
  // The editing keys removed.
  write_folder(f.dir, 1200.0, {}, 8, nullptr, {2000, 7000}, 3);
  edit_json([](nlohmann::json& e) { e.erase("missing_fixes"); });
  EXPECT_THROW((void)cmkf::verification::verify_recording(f.dir), InputError);
}

// A gap that leaves a window with too few updates fails the window's checks: missing fixes
// never make a check not applicable (which would let the rest of the family pass).
TEST(RecordingVerify, AGapThatEmptiesAWindowFailsItsChecks) {
  Folder f;
  // Updates 6000 .. 11999 missing: the window (600, 1200] s keeps only its last update.
  write_folder(f.dir, 1200.0, {}, 9, nullptr, {}, 6000, {6000, 12000});
  // Windows in seconds: the whiteness window is (600, 1200] s.
  const auto ev =
      cmkf::verification::verify_recording(f.dir, cmkf::verification::testing::seconds_options());
  EXPECT_FALSE(ev.pass);
  const auto& c = check(ev, "REQ-WHITE-01.r_x");
  EXPECT_TRUE(c.applicable);
  EXPECT_FALSE(c.passed);
  EXPECT_NE(c.note.find("cannot be verified in this window"), std::string::npos) << c.note;
}

TEST(RecordingVerify, ARecordingShorterThanEveryWindowVerifiesNothingAndFails) {
  Folder f;
  write_folder(f.dir, 300.0, {}, 6);
  // A requirements file in seconds whose windows all start at 600 s.
  const auto ev =
      cmkf::verification::verify_recording(f.dir, cmkf::verification::testing::seconds_options());
  EXPECT_FALSE(ev.pass);
  for (const auto& c : ev.tests) EXPECT_FALSE(c.applicable) << c.id;
  EXPECT_NE(ev.message.find("nothing was verified"), std::string::npos) << ev.message;
}

// The built-in windows are fractions of the record: a 5-minute recording is verified by its
// NIS, whiteness and Gaussianity in [50, 150] and [150, 300] s.
TEST(RecordingVerify, AShortRecordingIsVerifiedInWindowsOfItsLength) {
  Folder f;
  write_folder(f.dir, 300.0, {}, 6);
  const auto ev = cmkf::verification::verify_recording(f.dir);
  EXPECT_TRUE(ev.pass) << ev.message;
  EXPECT_TRUE(check(ev, "REQ-NIS-01.w50-150").applicable);
  EXPECT_TRUE(check(ev, "REQ-NIS-01.w150-300").applicable);
  EXPECT_TRUE(check(ev, "REQ-WHITE-01.r_x.lag1").applicable);
  EXPECT_TRUE(check(ev, "REQ-GAUSS-01.r_x").applicable);
  int evaluated = 0;
  for (const auto& c : ev.tests) evaluated += c.applicable;
  EXPECT_GE(evaluated, 10);
}

}  // namespace
