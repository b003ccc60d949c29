// Model files (docs/model-files.md): every kind of bad file is refused before any work with
// one io::InputError line at the offending key (FILE:LINE, or --set[i]:1 for an option).
#include <gtest/gtest.h>

#include "model_spec_test_helpers.hpp"

namespace {

using namespace cmkf::mc::testing;
// ---- bad files: one located line each ------------------------------------------------------

TEST(ModelFileErrors, ShapesTypesAndValues) {
  expect_edit_error("F = ", "F = [[1, 1], [0]]", "model.F[1] has 1 entries, expected 2");
  expect_edit_error("F = ", "F = [[1, 1]]", "model.F has 1 rows, expected 2");
  expect_edit_error("F = ", "F = \"identity\"", "model.F must be a 2x2 matrix");
  expect_edit_error("R = ", "R = [[nan]]", "model.R[0][0] must be finite");
  expect_edit_error("R = ", "R = [[inf]]", "must be finite");
  expect_edit_error("H = ", "H = [[1, \"0\"]]", "model.H[0][1] must be a number");
  expect_edit_error("Phi = ", "Phi = [[[1, 2], [2, 1]]]",
                    "model.Phi[0] must be positive "
                    "semidefinite");
  expect_edit_error("Phi = ", "Phi = [[[1, 0], [0, 1]], [[1, 0], [0, 0]]]",
                    "model.Phi must be an array of 1 matrices");
  expect_edit_error("R = ", "R = [[0.0]]", "model.R must be positive definite");
  expect_edit_error("R = ", "R = [[-1.0]]", "model.R must be positive definite");
  expect_edit_error("P0 = ", "P0 = [[1, 0.5], [0, 1]]", "model.P0 is not symmetric");
  expect_edit_error("x0 = ", "x0 = [0, 0, 0]", "model.x0 has 3 entries, expected 2");
  expect_edit_error("theta0 = ", "theta0 = [0.02, 0.01]",
                    "filter.theta0 has 2 entries, expected 1");
  expect_edit_error("theta0 = ", "theta0 = [0.0]", "filter.theta0[0] must be > 0");
  expect_edit_error("theta = ", "theta = [-0.01]", "truth.theta[0] must be >= 0");
}

// R against the measured signal's prior variance H (P0 + Q(theta0)) H^T (here 1 + 0.02 / 3):
// beyond a ratio of 1e12 the filter's covariance update and NEES are rounding
// (docs/model-files.md, "Conditioning"). R = [[1e-300]] used to be accepted, and the correct
// filter then failed its NEES requirement with NEES near 1e266.
TEST(ModelFileErrors, RFarBelowTheMeasuredSignalsScaleIsRefused) {
  expect_edit_error("R = ", "R = [[1e-300]]", "model.R's smallest eigenvalue 1e-300 is");
  expect_edit_error("R = ", "R = [[1e-13]]", "beyond 1e+12 the filter's covariance update");
  // A filter override, and through --set: located there, named filter.R.
  expect_error(kBase, "case.toml", {"filter.R=[[1e-13]]"}, "--set[1]", 1,
               "filter.R's smallest eigenvalue 1e-13 is");
  // The prior can be the large side: P0 = 1e13 on the measured position (still located at R).
  const std::string wide = edit("P0 = ", "P0 = [[1e13, 0], [0, 1e13]]");
  expect_error_at(wide, "R = ", "of H (P0 + Q(theta0)) H^T");
  // The filter's P0 must be positive definite (the filters refuse it otherwise, which used to
  // surface as <configuration>:0 when the campaign started); the truth's may be singular.
  expect_edit_error("P0 = ", "P0 = [[1, 0], [0, 1e-20]]",
                    "model.P0 must be positive definite, smallest eigenvalue is 1e-20");
  expect_error(kBase, "case.toml", {"filter.P0=[[1, 0], [0, 0]]"}, "--set[1]", 1,
               "filter.P0 must be positive definite");
  EXPECT_NO_THROW(
      (void)cmkf::mc::parse_scenario(kBase, "case.toml", {"truth.P0=[[1, 0], [0, 0]]"}));
  // Within the bound: accepted.
  EXPECT_NO_THROW((void)cmkf::mc::parse_scenario(edit("R = ", "R = [[1e-11]]"), "case.toml"));
  // The truth's own R is not run through a filter: a tiny one is accepted.
  EXPECT_NO_THROW((void)cmkf::mc::parse_scenario(kBase, "case.toml", {"truth.R=[[1e-300]]"}));
}

TEST(ModelFileErrors, KeysAndNames) {
  expect_edit_error("", "bogus = 1", "unknown key 'filter.bogus'");
  expect_edit_error("P0 = ", "P0x = [[1, 0], [0, 1]]", "unknown key 'model.P0x'");
  expect_edit_error("states = ", "states = [\"r\", \"r\"]", "model.states lists \"r\" twice");
  expect_edit_error("states = ", "states = [\"r x\", \"v\"]", "must be a name of letters");
  const std::string no_b = edit("inputs = ", "inputs = [\"u\"]");
  expect_error_at(no_b, "[model]", "model.B is required: the model has 1 input");
  expect_edit_error("estimator = ", "estimator = \"kalman\"", "filter.estimator must be one of");
  expect_edit_error("estimator = ", "estimator = [\"ml\", \"ml\"]", "lists \"ml\" twice");
  expect_edit_error("", "B = [[1], [0]]", "filter.B is given, but model.inputs is empty");
  const std::string both = edit("F = ", "F = [[1, 1], [0, 1]]\nA = [[0, 1], [0, 0]]");
  expect_error_at(both, "A = ", "give either model.F or model.A");
  // A required key missing: at the [model] table.
  const std::string no_h = edit("H = ", "");
  expect_error_at(no_h, "[model]", "model.H is required");
}

TEST(ModelFileErrors, MeasurementInterval) {
  const std::string zero = edit("inputs = ", "inputs = []\nmeasure_every = 0");
  expect_error_at(zero, "measure_every", "model.measure_every must be in [1, ");
  const std::string three = edit("inputs = ", "inputs = []\nmeasure_every = 3");
  expect_error_at(three, "measure_every", "not a whole number of measurement intervals");
  expect_error(kBase, "case.toml", {"model.measure_every=100"}, "--set[1]", 1,
               "at least 2 are needed");
  // One interval per component (recordings): the right length, whole numbers in range.
  const std::string two = edit("inputs = ", "inputs = []\nmeasure_every = [1, 2]");
  expect_error_at(two, "measure_every", "an array of 1 integers");
  const std::string zeros = edit("inputs = ", "inputs = []\nmeasure_every = [0]");
  expect_error_at(zeros, "measure_every", "model.measure_every[0] must be an integer in [1, ");
  const std::string half = edit("inputs = ", "inputs = []\nmeasure_every = [2.5]");
  expect_error_at(half, "measure_every", "model.measure_every[0] must be an integer");
  const auto spec = cmkf::mc::parse_model_spec(
      edit("inputs = ", "inputs = []\nmeasure_every = [2]"), "case.toml");
  EXPECT_EQ(spec.measure_every, 2);
  EXPECT_EQ(spec.component_every, std::vector<int>{2});
}

TEST(ModelFileErrors, InputTable) {
  const std::string base = edit("F = ", "F = [[1, 1], [0, 1]]\nB = [[0.5], [1]]");
  std::string text = base;
  text.replace(text.find("inputs = []"), 11, "inputs = [\"u\"]");
  ASSERT_NO_THROW((void)cmkf::mc::parse_scenario(text, "case.toml"));
  const std::string kind = text + "[model.input]\nkind = \"ramp\"\n";
  // [model.input] after [filter] is a sub-table of [model]: TOML allows it anywhere.
  expect_error_at(kind, "kind = ", "model.input.kind must be");
  const std::string sine = text + "[model.input]\nkind = \"sine\"\namplitude = [1.0]\n";
  expect_error_at(sine, "kind = \"sine\"", "model.input.period is required");
  const std::string period = sine + "period = [0.0]\n";
  expect_error_at(period, "period = ", "model.input.period[0] must be > 0");
  const std::string no_inputs = kBase + "[model.input]\nkind = \"constant\"\noffset = []\n";
  expect_error_at(no_inputs, "kind = ", "but model.inputs is empty");
}

TEST(ModelFileErrors, ObservabilityDetectabilityIdentifiability) {
  // Observing the velocity only: the position is unobservable with eigenvalue 1.
  expect_edit_error("H = ", "H = [[0, 1]]", "not detectable");
  // The same through --set: located at the option.
  expect_error(kBase, "case.toml", {"filter.H=[[0, 1]]"}, "--set[1]", 1, "not detectable");
  // Two identical bases: theta is not identifiable by either estimator.
  const std::string dup =
      edit("Phi = ",
           "Phi = [[[0.3333333333333333, 0.5], [0.5, 1]], "
           "[[0.3333333333333333, 0.5], [0.5, 1]]]")
          .replace(kBase.find("parameters = [\"q\"]"), 18, "parameters = [\"q\", \"p\"]");
  std::string dup2 = dup;
  dup2.replace(dup2.find("theta = [0.01]"), 14, "theta = [0.01, 0.01]");
  dup2.replace(dup2.find("theta0 = [0.02]"), 15, "theta0 = [0.02, 0.02]");
  expect_error_at(dup2, "Phi = ", "maximum likelihood (estimator \"ml\") cannot identify theta");
  expect_error(dup2, "case.toml", {"filter.estimator=\"cm\""}, "case.toml", line_of(dup2, "Phi = "),
               "rank 1 of 2");
  // An explosive model: no stationary transform for the Whittle information.
  expect_edit_error("F = ", "F = [[1.5, 1], [0, 1]]", "maximum likelihood (estimator \"ml\")");
}

TEST(ModelFileErrors, ParameterOnUnobservableDirectionsOnly) {
  const std::string text = R"(dt = 1.0
duration = 100.0
[model]
states = ["r", "v", "d"]
measurements = ["r"]
parameters = ["q", "qd"]
F = [[1, 1, 0], [0, 1, 0], [0, 0, 0.5]]
H = [[1, 0, 0]]
Phi = [
  [[0.3333333333333333, 0.5, 0], [0.5, 1, 0], [0, 0, 0]],
  [[0, 0, 0], [0, 0, 0], [0, 0, 1]],
]
R = [[1.0]]
x0 = [0, 0, 0]
P0 = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
[truth]
theta = [0.01, 0.1]
[filter]
theta0 = [0.02, 0.2]
estimator = "ml"
)";
  expect_error_at(text, "[[0, 0, 0], [0, 0, 0], [0, 0, 1]]",
                  "parameter qd (Phi[1]) acts only on unobservable directions");
  // "fixed" estimates nothing: accepted.
  EXPECT_NO_THROW(
      (void)cmkf::mc::parse_scenario(text, "case.toml", {"filter.estimator=\"fixed\""}));
}

TEST(ModelFileErrors, SeedPlanarNeedsTheSeedSizes) {
  const std::string text = edit("theta = ", "simulator = \"seed-planar\"");
  expect_error_at(text, "simulator = ", "needs the seed's sizes");
  const std::string bad_sim = edit("theta = ", "simulator = \"planar\"");
  expect_error_at(bad_sim, "simulator = ", "truth.simulator must be");
  const std::string path = model_path("seed-planar");
  const std::string seed = read_text(path);
  expect_error(seed, path, {"truth.seed.tau=[0.0, 1.0]"}, "--set[1]", 1,
               "truth.seed.tau[0] must be > 0");
  expect_error(seed, path, {"truth.theta=[1e-6, 1e-6]"}, "--set[1]", 1,
               "unknown key 'truth.theta'");
}

}  // namespace
