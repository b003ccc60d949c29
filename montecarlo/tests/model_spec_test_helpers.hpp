#pragma once
// Shared by the model-file tests (model_spec_test.cpp, model_file_errors_test.cpp): the shipped
// models' paths, a small valid model file to edit, located-error checks and spec equality.
#include <gtest/gtest.h>

#include <unistd.h>
#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cmkf/format/input_error.hpp"
#include "cmkf/montecarlo/model_spec.hpp"
#include "cmkf/montecarlo/scenario.hpp"

namespace cmkf::mc::testing {

using cmkf::MatrixX;
using cmkf::VectorX;
using cmkf::io::InputError;
using cmkf::mc::ModelSpec;
using cmkf::mc::Scenario;

inline const std::string kModels = CMKF_MODELS_DIR;

inline std::string model_path(const std::string& name) { return kModels + "/" + name + ".toml"; }

inline std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// 1-based line of the first line of `text` containing `marker` (0 when absent: a test bug).
inline long line_of(const std::string& text, const std::string& marker) {
  const auto at = text.find(marker);
  if (at == std::string::npos) return 0;
  return 1 +
         static_cast<long>(std::count(text.begin(), text.begin() + static_cast<long>(at), '\n'));
}

// A small valid model file: a random walk in velocity seen through position.
inline const std::string kBase = R"(dt = 1.0
duration = 100.0
[model]
states = ["r", "v"]
inputs = []
measurements = ["r"]
parameters = ["q"]
F = [[1, 1], [0, 1]]
H = [[1, 0]]
Phi = [[[0.3333333333333333, 0.5], [0.5, 1]]]
R = [[1.0]]
x0 = [0, 0]
P0 = [[1, 0], [0, 1]]
[truth]
theta = [0.01]
[filter]
theta0 = [0.02]
estimator = "ml"
)";

// kBase with the line holding `marker` replaced by `line` (or `line` appended when marker is
// empty).
inline std::string edit(const std::string& marker, const std::string& line) {
  if (marker.empty()) return kBase + line + "\n";
  const auto at = kBase.find(marker);
  EXPECT_NE(at, std::string::npos) << marker;
  const auto end = kBase.find('\n', at);
  return kBase.substr(0, at) + line + kBase.substr(end);
}

// Expects an io::InputError starting "WHERE:LINE: " and containing `fragment`, on one line.
inline void expect_error(const std::string& text, const std::string& source,
                         const std::vector<std::string>& sets, const std::string& where, long line,
                         const std::string& fragment) {
  ASSERT_GT(line, 0) << "test marker not found for " << fragment;
  const std::string prefix = where + ":" + std::to_string(line) + ": ";
  try {
    (void)cmkf::mc::parse_scenario(text, source, sets);
    ADD_FAILURE() << "accepted; expected " << prefix << "..." << fragment;
  } catch (const InputError& e) {
    const std::string what = e.what();
    if (std::getenv("CMKF_SHOW_ERRORS")) std::fprintf(stderr, "%s\n", what.c_str());
    EXPECT_EQ(what.rfind(prefix, 0), 0u) << what;
    EXPECT_NE(what.find(fragment), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
  }
}

// Error in `text` read as case.toml without --set, located at the line holding `marker`.
inline void expect_error_at(const std::string& text, const std::string& marker,
                            const std::string& fragment) {
  expect_error(text, "case.toml", {}, "case.toml", line_of(text, marker), fragment);
}

// Error in kBase edited at `marker`, located at the edited line.
inline void expect_edit_error(const std::string& marker, const std::string& line,
                              const std::string& fragment) {
  expect_error_at(edit(marker, line), line, fragment);
}

inline void expect_same(const MatrixX& a, const MatrixX& b, const char* what) {
  ASSERT_EQ(a.rows(), b.rows()) << what;
  ASSERT_EQ(a.cols(), b.cols()) << what;
  EXPECT_TRUE(a == b) << what << "\n" << a << "\n---\n" << b;
}

inline void expect_equal_specs(const ModelSpec& a, const ModelSpec& b) {
  EXPECT_EQ(a.source, b.source);
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.states, b.states);
  EXPECT_EQ(a.state_units, b.state_units);
  EXPECT_EQ(a.inputs, b.inputs);
  EXPECT_EQ(a.measurements, b.measurements);
  EXPECT_EQ(a.parameters, b.parameters);
  EXPECT_EQ(a.dt, b.dt);
  EXPECT_EQ(a.measure_every, b.measure_every);
  for (const auto& [x, y] : {std::pair{&a.truth, &b.truth}, std::pair{&a.filter, &b.filter}}) {
    expect_same(x->F, y->F, "F");
    expect_same(x->B, y->B, "B");
    expect_same(x->H, y->H, "H");
    expect_same(x->Q0, y->Q0, "Q0");
    expect_same(x->R, y->R, "R");
    expect_same(x->theta, y->theta, "theta");
    ASSERT_EQ(x->Phi.size(), y->Phi.size());
    for (std::size_t i = 0; i < x->Phi.size(); ++i) expect_same(x->Phi[i], y->Phi[i], "Phi");
  }
  expect_same(a.x0, b.x0, "x0");
  expect_same(a.P0, b.P0, "P0");
  expect_same(a.filter_x0, b.filter_x0, "filter_x0");
  expect_same(a.filter_P0, b.filter_P0, "filter_P0");
  EXPECT_EQ(a.input.kind, b.input.kind);
  EXPECT_EQ(a.input.inputs, b.input.inputs);
  EXPECT_EQ(a.input.offset, b.input.offset);
  EXPECT_EQ(a.input.amplitude, b.input.amplitude);
  EXPECT_EQ(a.input.period, b.input.period);
  EXPECT_EQ(a.input.phase, b.input.phase);
  EXPECT_EQ(a.input.file, b.input.file);
  expect_same(a.input.samples, b.input.samples, "samples");
  EXPECT_EQ(a.truth_source, b.truth_source);
  EXPECT_EQ(a.seed_truth.S_v, b.seed_truth.S_v);
  EXPECT_EQ(a.seed_truth.sigma_ss, b.seed_truth.sigma_ss);
  EXPECT_EQ(a.seed_truth.tau, b.seed_truth.tau);
  EXPECT_EQ(a.seed_truth.R_diag, b.seed_truth.R_diag);
  EXPECT_EQ(a.seed_truth.profile.radius, b.seed_truth.profile.radius);
  EXPECT_EQ(a.seed_truth.profile.period, b.seed_truth.profile.period);
  EXPECT_EQ(a.seed_truth.vrw_shape, b.seed_truth.vrw_shape);
  EXPECT_EQ(a.seed_truth.fix_delay, b.seed_truth.fix_delay);
  EXPECT_EQ(a.seed_truth.dt, b.seed_truth.dt);
  EXPECT_EQ(a.raw_extra, b.raw_extra);
  EXPECT_EQ(a.to_json(), b.to_json());
}

// Round trip through the JSON text campaign.json holds.
inline void expect_round_trip(const ModelSpec& spec) {
  const auto text = spec.to_json().dump();
  const ModelSpec back =
      cmkf::mc::model_spec_from_json(nlohmann::json::parse(text), "campaign.json");
  expect_equal_specs(spec, back);
}

// A fresh folder for files a test writes.
inline std::filesystem::path scratch_dir() {
  static std::atomic<int> counter{0};
  const auto d =
      std::filesystem::temp_directory_path() /
      ("cmkf_model_spec_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

inline void write_file(const std::filesystem::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

}  // namespace cmkf::mc::testing
