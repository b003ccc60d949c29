// The independent implementation's reference recording (shared/data/seed-scenario-30min, copied
// into tests/data): covariance matching ("cm") must reproduce its published final S_v, and the
// simulator's noise-free truth (position, velocity) must reproduce its truth.csv.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "cmkf/montecarlo/commands.hpp"
#include "cmkf/format/csv.hpp"
#include "cmkf/simulator.hpp"

namespace {

namespace fs = std::filesystem;
const std::string kDir = CMKF_REFERENCE_DATA_DIR;

TEST(ReferenceData, SeedEstimatorReproducesPublishedSv) {
  const fs::path out = fs::temp_directory_path() / ("cmkf_ref_" + std::to_string(::getpid()));
  cmkf::mc::EstimateOptions o;
  o.imu = kDir + "/imu.csv";
  o.fixes = kDir + "/fixes.csv";
  o.sets = {"filter.estimator=\"cm\""};
  o.out = out.string();
  ASSERT_EQ(cmkf::mc::run_estimate(o).outcome, cmkf::io::Outcome::Done);
  std::ifstream in(out / "estimate.json");
  const auto j = nlohmann::json::parse(in);
  fs::remove_all(out);
  // README of the recording: lag-0 matching over all 36 entries, T^3/4, 17 999 samples,
  // second moment about zero.
  const double expected[2] = {1.9855618700e-06, 1.1377736647e-06};
  EXPECT_EQ(j["samples"].get<long>(), 17999);
  EXPECT_EQ(j["estimator"].get<std::string>(), "cm");
  for (int a = 0; a < 2; ++a) {
    const double got = j["S_v_latest"][a].get<double>();
    const double rel = std::abs(got - expected[a]) / expected[a];
    std::cout << "  axis " << a << ": " << got << " vs " << expected[a] << " (relative " << rel
              << ")\n";
    EXPECT_LT(rel, 1e-3);  // the acceptance bound
    EXPECT_LT(rel, 1e-8);  // what the same algorithm should give (printed to 11 digits)
  }
}

TEST(ReferenceData, SimulatorTruthMatchesRecordingPositionAndVelocity) {
  const auto ref =
      cmkf::io::read_csv(kDir + "/truth.csv", {"t", "r_x", "v_x", "b_x", "r_y", "v_y", "b_y"});
  cmkf::seed::TruthSimulator sim({}, 0, 0);  // r, v do not depend on the noise
  double worst = 0.0;
  for (std::size_t k = 0; k < ref.rows.size(); ++k) {
    const auto& row = ref.rows[k];
    ASSERT_NEAR(sim.time(), row[0], 1e-9);
    for (int i : {0, 1, 3, 4}) {
      const double d = std::abs(sim.state()(i) - row[static_cast<std::size_t>(i) + 1]);
      worst = std::max(worst, d / (1.0 + std::abs(row[static_cast<std::size_t>(i) + 1])));
    }
    if (k + 1 < ref.rows.size()) sim.advance();
  }
  // The recording prints 12 significant digits; 1e-10 leaves room for rounding over 18 000 steps.
  EXPECT_LT(worst, 1e-10);
}

}  // namespace
