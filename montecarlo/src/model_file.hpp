#pragma once
// A model file's tables read into a ModelSpec (model_file.cpp) and then validated
// (model_validation.cpp); both run inside parse_scenario (scenario.cpp), the validation once
// every key of the file was read. docs/model-files.md documents every key.
#include <string>
#include <vector>

#include "cmkf/montecarlo/model_spec.hpp"
#include "cmkf/montecarlo/scenario.hpp"
#include "toml_reader.hpp"

namespace cmkf::mc::detail {

/// Where one side's (truth or filter) keys were given: the [truth]/[filter] override when
/// present, else the [model] key; null for a default (Q0 = 0) or a computed side (the seed
/// simulator's truth).
struct SideNodes {
  const toml::node* F = nullptr;  ///< F, or A (F = expm(A dt))
  const toml::node* B = nullptr;
  const toml::node* H = nullptr;
  const toml::node* Q0 = nullptr;
  const toml::node* R = nullptr;
  const toml::node* Phi = nullptr;       ///< the Phi key
  std::vector<const toml::node*> Phi_i;  ///< each basis
  const toml::node* x0 = nullptr;
  const toml::node* P0 = nullptr;
  const toml::node* theta = nullptr;  ///< truth.theta / filter.theta0
};

/// A model file read (types, shapes, ranges checked), before the whole-model checks.
struct ParsedModel {
  ModelSpec spec;
  SideNodes base;           ///< the [model] keys
  SideNodes truth, filter;  ///< what each side uses (an override or the [model] key)
  const toml::node* model_table = nullptr;  ///< [model]: where keys given nowhere are reported
  const toml::node* truth_simulator = nullptr;
  const toml::node* measure_every = nullptr;
  const toml::node* duration = nullptr;
  const toml::node* input_kind = nullptr;
  const toml::node* input_file = nullptr;
  const toml::node* estimator = nullptr;  ///< filter.estimator (null: the default "cm")
  std::string input_path;                 ///< input.file resolved against the file's folder
};

/// Reads [model], [truth] and [filter] (dt and duration already in `s`); fills
/// s.filter.estimator(s). @throws io::InputError at the offending key.
ParsedModel read_model_file(TableReader& top, const toml::table& root, Scenario& s);

/// The checks that need the whole file: symmetric PSD Q0/Phi_i/P0 and PD R, the measurement
/// interval against the duration, the input file, and per estimator observability or
/// detectability and identifiability. Loads the input file's samples into m.spec.
/// @throws io::InputError at the offending key.
void validate_model(ParsedModel& m, const Scenario& s);

/// Fails at `n`, or at `fallback` when n is null.
[[noreturn]] void fail_at_node(const toml::node* n, const toml::node& fallback,
                               const std::string& source, const std::string& what);

/// A cmkf::Error's message without its "(in function: `condition` failed)" suffix.
std::string error_text(const std::exception& e);

}  // namespace cmkf::mc::detail
