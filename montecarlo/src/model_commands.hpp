#pragma once
// `cmkf simulate` and `cmkf estimate` on a model file (model_commands.cpp): the recording
// format the model defines (cmkf/montecarlo/model_recording.hpp), run_simulate and run_estimate
// (commands.hpp) dispatching here when the scenario has a [model] table.
#include "cmkf/format/command_summary.hpp"
#include "cmkf/montecarlo/commands.hpp"
#include "cmkf/montecarlo/scenario.hpp"

namespace cmkf::mc::detail {

/// Writes DIR/measurements.csv, inputs.csv (a model with inputs), truth.csv and simulation.json
/// for run (o.seed, o.run) of the model `s` (duration applied). @pre s.model non-null.
io::CommandSummary simulate_model(const Scenario& s, const SimulateOptions& o);

/// Runs the model file's [filter] over o.measurements (and o.inputs) and writes the estimate
/// folder (estimate.json, history.csv, innovations.csv, run.json). @pre s.model non-null.
io::CommandSummary estimate_model(const Scenario& s, const EstimateOptions& o);

}  // namespace cmkf::mc::detail
