// Model files (docs/model-files.md): every shipped model loads and round-trips through JSON,
// --set reaches every key, and the detectability analysis they rely on.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "cmkf/detectability.hpp"
#include "cmkf/format/estimator_name.hpp"
#include "cmkf/seed_model.hpp"
#include "model_spec_test_helpers.hpp"

namespace {

using namespace cmkf::mc::testing;
// ---- the shipped models ---------------------------------------------------------------------

TEST(ModelFiles, SeedPlanarIsTheSeedModel) {
  const Scenario s = cmkf::mc::load_scenario(model_path("seed-planar"));
  ASSERT_TRUE(s.model);
  const ModelSpec& m = *s.model;
  EXPECT_EQ(m.name, "seed-planar");
  EXPECT_EQ(s.dt, 0.1);
  EXPECT_EQ(s.steps(), 36000);
  EXPECT_EQ(s.filter.estimator, "cm");
  EXPECT_EQ(m.truth_source, cmkf::mc::TruthSource::SeedPlanar);
  const auto layout = m.layout();
  EXPECT_EQ(layout.states, (std::vector<std::string>{"r_x", "v_x", "b_x", "r_y", "v_y", "b_y"}));
  EXPECT_EQ(layout.measurements, (std::vector<std::string>{"r_x", "v_x", "r_y", "v_y"}));
  EXPECT_EQ(layout.parameters, (std::vector<std::string>{"S_v_x", "S_v_y"}));
  EXPECT_TRUE(layout.raw_extra.empty());

  // The filter: seed::make_model of the built-in defaults, to 1e-15 of each matrix's scale.
  const cmkf::seed::FilterParameters defaults;
  const cmkf::DynamicModel ref = cmkf::to_dynamic(cmkf::seed::make_model(defaults));
  auto close = [](const MatrixX& a, const MatrixX& b, const char* what) {
    ASSERT_EQ(a.rows(), b.rows()) << what;
    ASSERT_EQ(a.cols(), b.cols()) << what;
    const double scale = std::max(1e-300, b.cwiseAbs().maxCoeff());
    EXPECT_LE((a - b).cwiseAbs().maxCoeff(), 1e-15 * scale) << what;
  };
  close(m.filter.F, ref.F(), "F");
  close(m.filter.B, ref.B(), "B");
  close(m.filter.H, ref.H(), "H");
  close(m.filter.Q0, ref.Q0(), "Q0");
  close(m.filter.R, ref.R(), "R");
  ASSERT_EQ(m.filter.Phi.size(), 2u);
  close(m.filter.Phi[0], ref.Phi()[0], "Phi[0]");
  close(m.filter.Phi[1], ref.Phi()[1], "Phi[1]");
  EXPECT_EQ(m.filter.theta, Eigen::Vector2d(2e-6, 2e-6));

  // The truth: the seed simulator's parameters, and its LTI form with the corrected Q_a
  // (docs/math.md).
  const cmkf::seed::TruthParameters builtin = cmkf::mc::load_scenario("seed").truth;
  EXPECT_EQ(m.seed_truth.S_v, builtin.S_v);
  EXPECT_EQ(m.seed_truth.sigma_ss, builtin.sigma_ss);
  EXPECT_EQ(m.seed_truth.tau, builtin.tau);
  EXPECT_EQ(m.seed_truth.R_diag, builtin.R_diag);
  EXPECT_EQ(m.seed_truth.profile.radius, builtin.profile.radius);
  EXPECT_EQ(m.seed_truth.profile.period, builtin.profile.period);
  EXPECT_EQ(m.seed_truth.dt, 0.1);
  EXPECT_EQ(m.truth.theta, Eigen::Vector2d(1e-6, 1e-6));
  close(m.truth.F, ref.F(), "truth F");
  close(m.truth.Phi[0], ref.Phi()[0], "truth Phi[0]");

  // --set reaches the simulator's keys; the truth's LTI form follows.
  const Scenario t = cmkf::mc::load_scenario(
      model_path("seed-planar"), {"truth.seed.tau=[100.0, 200.0]", "truth.seed.S_v=[3e-6, 4e-6]",
                                  "truth.seed.vrw_shape=\"student_t4\""});
  EXPECT_EQ(t.model->seed_truth.tau, (std::array<double, 2>{100.0, 200.0}));
  EXPECT_EQ(t.model->seed_truth.vrw_shape, cmkf::seed::NoiseShape::StudentT4);
  EXPECT_EQ(t.model->truth.theta, Eigen::Vector2d(3e-6, 4e-6));
  EXPECT_DOUBLE_EQ(t.model->truth.F(2, 2), std::exp(-0.1 / 100.0));
  EXPECT_DOUBLE_EQ(t.model->truth.F(5, 5), std::exp(-0.1 / 200.0));
  EXPECT_EQ(t.model->filter.F, m.filter.F);  // the filter keeps its own model
}

TEST(ModelFiles, Accel3AxisGravity) {
  const Scenario s = cmkf::mc::load_scenario(model_path("accel-3axis-gravity"));
  ASSERT_TRUE(s.model);
  const ModelSpec& m = *s.model;
  EXPECT_EQ(m.states.size(), 9u);
  EXPECT_EQ(m.parameters, (std::vector<std::string>{"q_x", "q_y", "q_z"}));
  EXPECT_EQ(m.input.kind, cmkf::mc::InputSequence::Kind::Constant);
  EXPECT_EQ(m.input.at(0, s.dt), (VectorX::Constant(1, -9.80665)));
  EXPECT_EQ(m.input.at(5000, s.dt), (VectorX::Constant(1, -9.80665)));
  // F = expm(A dt): per axis [1 T tau^2(e - 1 + x); 0 1 tau(1 - e); 0 0 e], x = T/tau,
  // e = exp(-x); e - 1 + x = x^2/2 - x^3/6 + x^4/24 - ... summed as a series (no cancellation).
  const double T = 0.1, tau = 600.0, x = T / tau, e = std::exp(-x);
  double series = 0.0, term = 1.0;  // term = (-x)^k / k!
  for (int k = 1; k < 12; ++k) {
    term *= -x / k;
    if (k >= 2) series += term;
  }
  for (int a = 0; a < 3; ++a) {
    const int o = 3 * a;
    EXPECT_NEAR(m.filter.F(o, o), 1.0, 1e-15);
    EXPECT_NEAR(m.filter.F(o, o + 1), T, 1e-15);
    EXPECT_NEAR(m.filter.F(o, o + 2), tau * tau * series, 1e-15);
    EXPECT_NEAR(m.filter.F(o + 1, o + 2), -tau * std::expm1(-x), 1e-15);
    EXPECT_NEAR(m.filter.F(o + 2, o + 2), e, 1e-15);
  }
  EXPECT_EQ(m.truth.F, m.filter.F);
  expect_round_trip(m);
}

TEST(ModelFiles, Gnss10Hz) {
  const Scenario s = cmkf::mc::load_scenario(model_path("gnss-10hz"));
  ASSERT_TRUE(s.model);
  const ModelSpec& m = *s.model;
  EXPECT_EQ(m.measure_every, 10);
  EXPECT_EQ(s.dt, 0.01);
  EXPECT_EQ(s.steps(), 180000);
  EXPECT_EQ(m.input.kind, cmkf::mc::InputSequence::Kind::Sine);
  // u(t) = sin(2 pi t / 30): a quarter period, 7.5 s, is step 750.
  EXPECT_NEAR(m.input.at(750, s.dt)(0), 1.0, 1e-15);
  EXPECT_NEAR(m.input.at(1500, s.dt)(0), 0.0, 1e-14);
  expect_round_trip(m);
  // The same model with covariance matching: the lifted design identifies both parameters.
  EXPECT_NO_THROW((void)cmkf::mc::load_scenario(model_path("gnss-10hz"),
                                                {"filter.estimator=[\"cm\", \"ml\", \"fixed\"]"}));
}

TEST(ModelFiles, DetectableModelIsAcceptedByMlAndFixedOnly) {
  const std::string path = model_path("detectable-unobserved-mode");
  const Scenario s = cmkf::mc::load_scenario(path);
  ASSERT_TRUE(s.model);
  EXPECT_EQ(s.filter.estimator, "ml");
  EXPECT_TRUE(s.model->inputs.empty());
  EXPECT_EQ(s.model->input.at(3, s.dt).size(), 0);
  expect_round_trip(*s.model);
  EXPECT_NO_THROW((void)cmkf::mc::load_scenario(path, {"filter.estimator=\"fixed\""}));
  // Covariance matching refuses it at the option that chose it, naming the stable mode.
  expect_error(read_text(path), path, {"filter.estimator=\"cm\""}, "--set[1]", 1,
               "the unobservable mode (eigenvalue 0.9 of F on the unobservable subspace) is "
               "strictly stable");
  // With the mode on the unit circle the model is not detectable: refused for every estimator.
  const std::string text = read_text(path);
  expect_error(text, path, {"model.F=[[1, 1, 0], [0, 1, 0], [0, 0, 1.0]]"}, path,
               line_of(text, "H = "), "not detectable");
  // The library's report agrees.
  const auto& f = s.model->filter;
  const auto det = cmkf::analyze_detectability(f.F, f.H, f.Phi);
  EXPECT_FALSE(det.observable);
  EXPECT_TRUE(det.detectable);
  ASSERT_EQ(det.unobservable_eigenvalues.size(), 1);
  EXPECT_NEAR(det.unobservable_eigenvalues(0).real(), 0.9, 1e-12);
  EXPECT_EQ(det.parameter_reaches_measurements, std::vector<bool>{true});
}

TEST(ModelFiles, FullQFromLagZeroIsRefusedWithItsRank) {
  const std::string path = model_path("unidentifiable-full-q");
  const std::string text = read_text(path);
  expect_error(text, path, {}, path, line_of(text, "Phi = "),
               "the design matrix has rank 4 of 6 unknowns");
  // Maximum likelihood uses every lag; its information is singular too (one direction).
  expect_error(text, path, {"filter.estimator=\"ml\""}, path, line_of(text, "Phi = "),
               "the Whittle Fisher information at filter.theta0 has rank 5 of 6");
  // "fixed" estimates nothing: the model itself is valid.
  EXPECT_NO_THROW((void)cmkf::mc::load_scenario(path, {"filter.estimator=\"fixed\""}));
}

TEST(ModelFiles, SeedPlanarAcceptsEveryEstimator) {
  const Scenario s = cmkf::mc::load_scenario(model_path("seed-planar"),
                                             {"filter.estimator=[\"cm\", \"ml\", \"fixed\"]"});
  EXPECT_EQ(s.filter.estimators, (std::vector<std::string>{"cm", "ml", "fixed"}));
  // A model file reads covariance matching's old name "seed" as "cm", with one note.
  const Scenario old =
      cmkf::mc::load_scenario(model_path("seed-planar"), {"filter.estimator=[\"seed\", \"ml\"]"});
  EXPECT_EQ(old.filter.estimators, (std::vector<std::string>{"cm", "ml"}));
  EXPECT_EQ(old.notes, std::vector<std::string>{cmkf::io::old_estimator_name_note()});
  EXPECT_TRUE(s.notes.empty());
}

TEST(ModelFiles, TheUserFilterExampleIsAModelFile) {
  const Scenario s =
      cmkf::mc::load_scenario(std::string(CMKF_EXAMPLES_DIR) + "/user-filter/tracking.toml");
  ASSERT_TRUE(s.model);
  EXPECT_EQ(s.model->states.size(), 4u);
  EXPECT_EQ(s.model->input.kind, cmkf::mc::InputSequence::Kind::Zero);
  expect_round_trip(*s.model);
}

TEST(ModelFiles, EveryShippedModelIsTested) {
  // A new model in models/ needs its own test above.
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(kModels))
    if (e.path().extension() == ".toml") names.push_back(e.path().stem().string());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"accel-3axis-gravity", "detectable-unobserved-mode",
                                             "gnss-10hz", "seed-planar", "unidentifiable-full-q"}));
}

// ---- detectability (cmkf/detectability.hpp) -------------------------------------------------

TEST(Detectability, UnobservableRotationAndRandomWalk) {
  // x1 observed random walk; (x2, x3) an unobserved damped rotation 0.3 +- 0.4i.
  MatrixX F = MatrixX::Zero(3, 3);
  F(0, 0) = 1.0;
  F(1, 1) = 0.3;
  F(1, 2) = -0.4;
  F(2, 1) = 0.4;
  F(2, 2) = 0.3;
  MatrixX H = MatrixX::Zero(1, 3);
  H(0, 0) = 1.0;
  MatrixX on_x1 = MatrixX::Zero(3, 3), on_x2 = MatrixX::Zero(3, 3), mixed = MatrixX::Ones(3, 3);
  on_x1(0, 0) = 1.0;
  on_x2(1, 1) = 1.0;
  const auto r = cmkf::analyze_detectability(F, H, {on_x1, on_x2, mixed});
  EXPECT_FALSE(r.observable);
  EXPECT_TRUE(r.detectable);
  EXPECT_EQ(r.observability.unobservable_directions, 2);
  ASSERT_EQ(r.unobservable_eigenvalues.size(), 2);
  for (Eigen::Index i = 0; i < 2; ++i)
    EXPECT_NEAR(std::abs(r.unobservable_eigenvalues(i)), 0.5, 1e-12);
  EXPECT_EQ(r.parameter_reaches_measurements, (std::vector<bool>{true, false, true}));
  EXPECT_NE(r.message.find("0.3+0.4i"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("are strictly stable"), std::string::npos) << r.message;
  // Undamped, the rotation sits on the unit circle: not detectable.
  F(1, 1) = F(2, 2) = 0.6;
  F(1, 2) = -0.8;
  F(2, 1) = 0.8;
  const auto u = cmkf::analyze_detectability(F, H, {on_x1});
  EXPECT_FALSE(u.detectable);
  EXPECT_NE(u.message.find("not all strictly stable"), std::string::npos) << u.message;
  // Observable: detectable, every parameter reaches z.
  F(0, 1) = 1.0;
  F(1, 0) = 0.5;
  const auto o = cmkf::analyze_detectability(F, H, {on_x2});
  EXPECT_TRUE(o.observable);
  EXPECT_TRUE(o.detectable);
  EXPECT_EQ(o.unobservable_eigenvalues.size(), 0);
  EXPECT_EQ(o.parameter_reaches_measurements, std::vector<bool>{true});
}

// ---- round trip, --set, JSON of the scenario ----------------------------------------------

TEST(ModelSpec, RoundTripOfEveryAcceptedShippedModel) {
  for (const char* name :
       {"seed-planar", "accel-3axis-gravity", "gnss-10hz", "detectable-unobserved-mode"}) {
    SCOPED_TRACE(name);
    expect_round_trip(cmkf::mc::parse_model_spec(read_text(model_path(name)), model_path(name)));
  }
}

TEST(ModelSpec, SetReachesMatricesAndEveryTable) {
  const Scenario s =
      cmkf::mc::parse_scenario(kBase, "case.toml",
                               {"filter.R=[[0.02]]", "truth.theta=[0.1]", "model.measure_every=10",
                                "filter.x0=[1, 2]", "duration=200.0", "campaign.runs=3"});
  ASSERT_TRUE(s.model);
  EXPECT_EQ(s.model->filter.R(0, 0), 0.02);
  EXPECT_EQ(s.model->truth.R(0, 0), 1.0);  // the override is the filter's only (mismatch)
  EXPECT_EQ(s.model->truth.theta(0), 0.1);
  EXPECT_EQ(s.model->measure_every, 10);
  EXPECT_EQ(s.model->filter_x0, Eigen::Vector2d(1, 2));
  EXPECT_EQ(s.model->x0, Eigen::Vector2d(0, 0));
  EXPECT_EQ(s.campaign.runs, 3);
  EXPECT_EQ(s.steps(), 200);
  // A model matrix replaced for both sides.
  const Scenario t = cmkf::mc::parse_scenario(kBase, "case.toml", {"model.R=[[4.0]]"});
  EXPECT_EQ(t.model->truth.R(0, 0), 4.0);
  EXPECT_EQ(t.model->filter.R(0, 0), 4.0);
  expect_round_trip(*s.model);
}

TEST(ModelSpec, ScenarioJsonHoldsTheModel) {
  const Scenario s =
      cmkf::mc::parse_scenario(kBase, "case.toml", {"filter.estimator=[\"ml\", \"fixed\"]"});
  const auto j = cmkf::mc::to_json(s);
  EXPECT_EQ(j.at("dt"), 1.0);
  EXPECT_EQ(j.at("duration"), 100.0);
  EXPECT_EQ(j.at("filter").at("estimator"), nlohmann::json({"ml", "fixed"}));
  EXPECT_EQ(j.at("model"), s.model->to_json());
  EXPECT_FALSE(j.contains("truth"));
  // The seed scenario's JSON is unchanged (no model).
  EXPECT_FALSE(cmkf::mc::to_json(cmkf::mc::load_scenario("seed")).contains("model"));
  EXPECT_FALSE(cmkf::mc::load_scenario("seed").model);
  EXPECT_NO_THROW(cmkf::mc::require_seed_form(cmkf::mc::load_scenario("seed"), "cmkf simulate"));
  try {
    cmkf::mc::require_seed_form(s, "cmkf simulate");
    ADD_FAILURE() << "a model file passed require_seed_form";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("case.toml:0: cmkf simulate needs a seed-form", 0), 0u)
        << e.what();
  }
}

TEST(ModelSpec, InputFileIsReadRelativeToTheModelFile) {
  const auto dir = scratch_dir();
  std::string csv = "t,u\n";
  for (int k = 0; k < 100; ++k) csv += fmt::format("{},{}\n", k * 0.5, 0.25 * k);
  write_file(dir / "u.csv", csv);
  const std::string text = R"(dt = 0.5
duration = 50.0
[model]
states = ["r", "v"]
inputs = ["u"]
measurements = ["r"]
parameters = ["q"]
F = [[1, 0.5], [0, 1]]
B = [[0.125], [0.5]]
H = [[1, 0]]
Phi = [[[0.041666666666666664, 0.125], [0.125, 0.5]]]
R = [[1.0]]
x0 = [0, 0]
P0 = [[1, 0], [0, 1]]
[model.input]
kind = "file"
file = "u.csv"
[truth]
theta = [0.01]
[filter]
theta0 = [0.02]
estimator = "cm"
)";
  const auto src = (dir / "m.toml").string();
  const ModelSpec m = cmkf::mc::parse_model_spec(text, src);
  ASSERT_EQ(m.input.samples.rows(), 100);
  EXPECT_EQ(m.input.at(7, 0.5)(0), 1.75);
  expect_round_trip(m);
  // Too few rows for a longer duration: at the file key.
  expect_error(text, src, {"duration=60.0"}, src, line_of(text, "file = "), "has 100 rows");
  // A missing file: at the file key.
  expect_error(text, src, {"model.input.file=\"none.csv\""}, "--set[1]", 1, "cannot read");
  // A wrong header: at the CSV's first line.
  write_file(dir / "bad_header.csv", "t,w\n0,1\n");
  expect_error(text, src, {"model.input.file=\"bad_header.csv\""},
               (dir / "bad_header.csv").string(), 1, "");
  // A row at the wrong time: at that row's line.
  std::string skew = "t,u\n";
  for (int k = 0; k < 100; ++k) skew += fmt::format("{},{}\n", k == 42 ? 21.25 : k * 0.5, 0.0);
  write_file(dir / "skew.csv", skew);
  expect_error(text, src, {"model.input.file=\"skew.csv\""}, (dir / "skew.csv").string(), 44,
               "expected step 42");
  std::filesystem::remove_all(dir);
}

TEST(ModelSpec, FromJsonRefusesMalformedDocuments) {
  const ModelSpec m = cmkf::mc::parse_model_spec(kBase, "case.toml");
  auto j = m.to_json();
  j["filter"]["R"] = nlohmann::json::array({nlohmann::json::array({1.0, 2.0})});
  EXPECT_THROW((void)cmkf::mc::model_spec_from_json(j, "campaign.json"), InputError);
  j = m.to_json();
  j.erase("states");
  EXPECT_THROW((void)cmkf::mc::model_spec_from_json(j, "campaign.json"), InputError);
  j = m.to_json();
  j["filter"]["R"] = nlohmann::json::array({nlohmann::json::array({-1.0})});
  EXPECT_THROW((void)cmkf::mc::model_spec_from_json(j, "campaign.json"), InputError);
}

}  // namespace
