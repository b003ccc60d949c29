// A model file's recording (cmkf/montecarlo/model_recording.hpp; docs/model-files.md,
// "Recordings"): what the reader refuses, each at its file and line, and the commands on it —
// `cmkf simulate` of a model file, `cmkf estimate` with partial measurements, and
// `cmkf verify` passing the correct filter and failing a wrong one.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "campaign_test_support.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/lifting.hpp"
#include "cmkf/montecarlo/commands.hpp"
#include "cmkf/montecarlo/model_recording.hpp"
#include "cmkf/verification/evidence.hpp"
#include "estimate_uncertainty.hpp"
#include "model_spec_test_helpers.hpp"
#include "pattern_information.hpp"

namespace {

namespace fs = std::filesystem;
using cmkf::mc::ModelRecording;
using cmkf::mc::testing::model_path;
using cmkf::mc::testing::read_text;

// gnss-10hz: dt = 0.01 s, a measurement (r, v) every 10 steps, one input a_m.
const cmkf::mc::ModelSpec& gnss() {
  static const cmkf::mc::ModelSpec s =
      cmkf::mc::parse_model_spec(read_text(model_path("gnss-10hz")), model_path("gnss-10hz"));
  return s;
}

// Measurement rows at steps 0, 10, ..., 10 (rows - 1), and the inputs for steps 0 .. steps - 1.
std::string measurements(int rows) {
  std::string s = "t,r,v\n";
  for (int i = 0; i < rows; ++i) s += fmt::format("{},0.5,0.01\n", 0.1 * i);
  return s;
}
std::string inputs(int steps) {
  std::string s = "t,a_m\n";
  for (int k = 0; k < steps; ++k) s += fmt::format("{},0.2\n", 0.01 * k);
  return s;
}

void expect_error(const std::string& meas, const std::string& in, const std::string& where,
                  const std::string& fragment) {
  try {
    (void)ModelRecording::from_text(gnss(), meas, "measurements.csv", in, "inputs.csv");
    FAIL() << "accepted; expected " << where << ": " << fragment;
  } catch (const cmkf::io::InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(where + ": "), std::string::npos) << what;
    EXPECT_NE(what.find(fragment), std::string::npos) << what;
  }
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

TEST(ModelRecording, ReadsPartialRowsAndMissingEpochs) {
  // Row 3 (t = 0.2) has only v, the epoch t = 0.3 has no row.
  std::string m = replaced(measurements(6), "0.2,0.5,0.01", "0.2,,0.01");
  m = replaced(m, "0.30000000000000004,0.5,0.01\n", "");
  const auto rec = ModelRecording::from_text(gnss(), m, "measurements.csv", inputs(50), "in.csv");
  const auto& L = rec.layout();
  EXPECT_EQ(L.rows, 5);
  EXPECT_EQ(L.epochs, 6);
  EXPECT_EQ(L.missing_epochs, 1);
  EXPECT_EQ(L.partial_rows, 1);
  EXPECT_EQ(L.steps, 50);
  EXPECT_EQ(L.cells, (std::vector<std::int64_t>{4, 5}));
  std::vector<std::size_t> present;
  int inputs_seen = 0, missing = 0;
  rec.replay({[&](std::int64_t, double, const cmkf::VectorX& z, const cmkf::MeasurementRows& r) {
                present.push_back(r.size());
                if (r.size() == 1) EXPECT_TRUE(std::isnan(z(0)));
              },
              [&](const cmkf::VectorX& u) {
                EXPECT_EQ(u(0), 0.2);
                ++inputs_seen;
              },
              [&](std::int64_t e, double t) {
                EXPECT_EQ(e, 3);
                EXPECT_NEAR(t, 0.3, 1e-12);
                ++missing;
              }});
  EXPECT_EQ(present, (std::vector<std::size_t>{2, 2, 1, 2, 2}));
  EXPECT_EQ(inputs_seen, 50);
  EXPECT_EQ(missing, 1);
  // One more input row (step 50) is allowed.
  EXPECT_NO_THROW(
      ModelRecording::from_text(gnss(), m, "measurements.csv", inputs(51), "inputs.csv"));
}

TEST(ModelRecording, RefusesWhatIsNotTheModelsRecording) {
  const std::string m = measurements(6), in = inputs(50);
  expect_error(replaced(m, "t,r,v", "t,v,r"), in, "measurements.csv:1", "header");
  expect_error(replaced(m, "t,r,v", "t,r_x,v_x,r_y,v_y"), in, "measurements.csv:1", "header");
  expect_error(m, replaced(in, "t,a_m", "t,u"), "inputs.csv:1", "header");
  expect_error(replaced(m, "0.2,0.5,0.01", "0.205,0.5,0.01"), in, "measurements.csv:4",
               "not on the model's base grid");
  expect_error(replaced(m, "0.2,0.5,0.01", "0.25,0.5,0.01"), in, "measurements.csv:4",
               "not a multiple of the model's measurement interval 10");
  expect_error(replaced(m, "0.2,0.5,0.01", "0.1,0.5,0.01"), in, "measurements.csv:4",
               "does not increase");
  expect_error(replaced(m, "0.2,0.5,0.01", "0.2,,"), in, "measurements.csv:4",
               "measures no component");
  expect_error(replaced(m, "0,0.5,0.01", "0,,0.01"), in, "measurements.csv:2",
               "first row must measure every component");
  expect_error(replaced(m, "0.2,0.5,0.01", "0.2,nan,0.01"), in, "measurements.csv:4", "not finite");
  expect_error(replaced(m, "0.2,0.5,0.01", "0.2,abc,0.01"), in, "measurements.csv:4",
               "not a number");
  expect_error(replaced(m, "0.2,0.5,0.01", "0.2,1e200,0.01"), in, "measurements.csv:4", "beyond");
  expect_error(measurements(1), in, "measurements.csv:2", "at least 2 measurement rows");
  expect_error(m, inputs(49), "inputs.csv:50", "the inputs end at step 48");
  expect_error(m, inputs(52), "inputs.csv:53", "a row beyond step 50");
  expect_error(m, replaced(in, "0.05,0.2", "0.051,0.2"), "inputs.csv:7", "not step 5");
  expect_error(m, replaced(in, "0.05,0.2", "0.05,"), "inputs.csv:7", "not a number");
}

TEST(ModelRecording, InputsFileMustMatchWhetherTheModelHasInputs) {
  cmkf::mc::testing::TempDir dir{"cmkf_mrec", ""};
  const auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return (dir / name).string();
  };
  const std::string m = write("m.csv", measurements(6));
  try {
    (void)ModelRecording::open(gnss(), m, "");
    FAIL() << "accepted a recording without the model's inputs";
  } catch (const cmkf::io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--inputs is required"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)ModelRecording::open(gnss(), m, (dir / "absent.csv").string()),
               cmkf::io::InputError);
}

// The commands: a simulated recording of gnss-10hz with 30% of the cells empty, estimated by
// "ml" and verified; the same data with R x 2 in the filter fail; covariance matching is refused
// at the first partial row.
TEST(ModelRecording, SimulateEstimateVerifyWithPartialMeasurements) {
  cmkf::mc::testing::TempDir dir{"cmkf_mrec_cmd", ""};
  cmkf::mc::SimulateOptions so;
  so.scenario = model_path("gnss-10hz");
  so.seed = 20261225;
  so.drop = 0.3;
  so.out = (dir / "sim").string();
  (void)cmkf::mc::run_simulate(so);
  ASSERT_TRUE(fs::exists(dir / "sim" / "measurements.csv"));
  ASSERT_TRUE(fs::exists(dir / "sim" / "inputs.csv"));
  ASSERT_TRUE(fs::exists(dir / "sim" / "truth.csv"));
  const auto estimate = [&](const std::string& name, std::vector<std::string> sets) {
    cmkf::mc::EstimateOptions eo;
    eo.config = model_path("gnss-10hz");
    eo.measurements = (dir / "sim" / "measurements.csv").string();
    eo.inputs = (dir / "sim" / "inputs.csv").string();
    eo.sets = std::move(sets);
    eo.out = (dir / name).string();
    (void)cmkf::mc::run_estimate(eo);
    return nlohmann::json::parse(read_text((dir / name / "estimate.json").string()));
  };
  const auto j = estimate("ml", {});
  EXPECT_GT(j["partial_rows"].get<int>(), 1000);
  const std::vector<double> truth{1e-4, 1e-6};
  for (std::size_t i = 0; i < 2; ++i) {
    const double th = j["theta"][i], sd = j["theta_sd"][i];
    EXPECT_LT(std::abs(th - truth[i]), 4.0 * sd) << j["parameters"][i];
  }
  const auto ev = cmkf::verification::verify_recording(dir / "ml");
  EXPECT_EQ(cmkf::io::verdict_label(ev), "PASS") << ev.message;
  std::size_t evaluated = 0;
  for (const auto& t : ev.tests) evaluated += t.applicable && !t.not_verified ? 1 : 0;
  EXPECT_GE(evaluated, 10u);
  (void)estimate("r2", {"filter.R=[[0.02, 0], [0, 0.0002]]"});
  const auto bad = cmkf::verification::verify_recording(dir / "r2");
  EXPECT_EQ(cmkf::io::verdict_label(bad), "FAIL") << bad.message;
  try {
    (void)estimate("cm", {"filter.estimator=\"cm\""});
    FAIL() << "covariance matching accepted partial measurements";
  } catch (const cmkf::io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("measurements.csv:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("only some components"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "cm"));
}

// The information of a complete record's own pattern at theta (pattern_information.hpp) is the
// Cramer-Rao bound of the same length (the Whittle bound, computed independently in the
// frequency domain); with 30% of the cells dropped it is smaller where the cells carried it.
TEST(ModelRecording, PatternInformationOfACompleteRecordIsTheCramerRaoBound) {
  cmkf::mc::testing::TempDir dir{"cmkf_mrec_info", ""};
  const auto& spec = gnss();
  const cmkf::VectorX theta = spec.truth.theta;
  std::vector<cmkf::VectorX> sd;
  for (const double drop : {0.0, 0.3}) {
    cmkf::mc::SimulateOptions so;
    so.scenario = model_path("gnss-10hz");
    so.seed = 78;
    so.drop = drop;
    so.out = (dir / fmt::format("sim{}", drop)).string();
    (void)cmkf::mc::run_simulate(so);
    const auto rec =
        ModelRecording::open(spec, so.out + "/measurements.csv", so.out + "/inputs.csv");
    const auto got = cmkf::mc::detail::pattern_sd(
        rec, spec.filter_model(), spec.measure_every, {},
        {{theta, spec.filter_x0, spec.filter_P0, 0, rec.layout().epochs - 1}}, {});
    ASSERT_TRUE(got[0].has_value());
    sd.push_back(*got[0]);
    if (drop == 0.0) {
      const auto lifted = cmkf::lift_model(spec.filter_model(), spec.measure_every);
      const auto u = cmkf::mc::detail::estimate_uncertainty(
          lifted, "ml", theta, 0.0, static_cast<double>(rec.layout().rows - 1));
      ASSERT_TRUE(u.crb_sd.has_value());
      // S_v within 5% (measured over seeds 77-82: 0.990-1.022). q_b's information comes from
      // a slow bias walk seen over 6 time constants, so the Gauss-Newton information of one
      // record varies with the record (0.85-1.13 over the same seeds): within 25%.
      EXPECT_NEAR(sd[0](0) / (*u.crb_sd)(0), 1.0, 0.05) << spec.parameters[0];
      EXPECT_NEAR(sd[0](1) / (*u.crb_sd)(1), 1.0, 0.25) << spec.parameters[1];
    }
  }
  // S_v (white acceleration) is seen in every epoch's innovations: 30% fewer cells, a wider sd.
  // q_b (a slow bias walk) is seen over minutes, hardly changed by dropping cells.
  EXPECT_GT(sd[1](0), 1.05 * sd[0](0));
  EXPECT_GT(sd[1](1), 0.98 * sd[0](1));
}

}  // namespace
