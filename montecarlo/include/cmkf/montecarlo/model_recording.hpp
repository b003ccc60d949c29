#pragma once
/// @file model_recording.hpp
/// A recording of a model file's system (docs/model-files.md, "Recordings"), the files
/// `cmkf simulate --scenario MODEL.toml` writes and `cmkf estimate --scenario MODEL.toml` reads:
///
///   measurements.csv  t,<measurements>  one row per measurement epoch; an empty cell is a
///                     component not measured at that epoch (a row needs at least one; the first
///                     row is complete: the filter starts with it)
///   inputs.csv        t,<inputs>        one row per base step k = 0, 1, ...: u_k, the input over
///                     [t_k, t_k + dt); absent when the model has no inputs
///
/// with t_k = t0 + k dt, t0 the first measurement's time and dt the model file's. Every time is
/// on that grid to kTimeTolerance dt; a measurement's step is a multiple of the model's
/// measurement interval k (measure_every, or the greatest common divisor of the per-component
/// intervals): epochs e = 0, 1, ... of that grid without a row are missing. The inputs cover
/// every step up to the last measurement's (one more row is allowed). The model's x0, P0 are the
/// prior at t0; z_k = H x_k + eta_k, x_{k+1} = F x_k + B u_k + xi_k.
///
/// Validated completely in streaming passes before any value is used, and replayed in a further
/// pass that checks the bytes are those validated: memory does not grow with the rows.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "cmkf/montecarlo/model_spec.hpp"
#include "cmkf/types.hpp"

namespace cmkf::mc {

inline constexpr std::string_view kMeasurementsCsv = "measurements.csv";
inline constexpr std::string_view kInputsCsv = "inputs.csv";

/// What validation found.
struct ModelRecordingLayout {
  double dt = 0.0;                  ///< the model's base step, s
  int measure_every = 1;            ///< k: the epochs' grid is every k-th base step
  double t0 = 0.0;                  ///< the first measurement's time, s
  std::int64_t rows = 0;            ///< measurement rows (all used)
  std::int64_t steps = 0;           ///< base steps up to the last measurement, E k
  std::int64_t epochs = 0;          ///< epochs of the grid 0 .. E: rows + missing_epochs
  std::int64_t missing_epochs = 0;  ///< epochs of the grid without a row
  std::int64_t partial_rows = 0;    ///< rows with at least one empty cell
  std::vector<std::int64_t> cells;  ///< per component: the rows that measure it
  long first_gap_line = 0;          ///< the row after the first missing epoch (0: none)
  double first_gap_t = 0.0;         ///< the first missing epoch's time, s
  long first_partial_line = 0;      ///< the first partial row's line (0: none)
  std::string measurements_sha256, inputs_sha256;  ///< of the files' bytes (inputs: "" if none)
};

/// What a replay delivers, in time order: measurement(0, t0, z_0, all rows), then for each
/// epoch e = 1 .. E the k inputs u of its interval, then measurement(e, t_e, z_e, rows) or
/// missing(e, t_e). z has every component; those not in `rows` are NaN.
struct ModelRecordingVisitor {
  std::function<void(std::int64_t e, double t, const VectorX& z, const MeasurementRows& rows)>
      measurement;
  std::function<void(const VectorX& u)> input;
  std::function<void(std::int64_t e, double t)> missing;
};

class ModelRecording {
 public:
  /// Validates the files against the model (its names, dt and measurement grid).
  /// inputs_path empty: none (the model must have no inputs).
  /// @throws io::InputError at the offending file and line.
  static ModelRecording open(const ModelSpec& model, const std::string& measurements_path,
                             const std::string& inputs_path);
  /// The same from the files' text (tests, fuzzing); the paths name them in messages.
  static ModelRecording from_text(const ModelSpec& model, std::string measurements_text,
                                  const std::string& measurements_path, std::string inputs_text,
                                  const std::string& inputs_path);

  const ModelRecordingLayout& layout() const { return layout_; }
  const std::string& measurements_path() const { return measurements_path_; }
  const std::string& inputs_path() const { return inputs_path_; }

  /// Reads the files again and delivers their rows. @throws io::InputError if a file's bytes
  /// differ from the validated ones.
  void replay(const ModelRecordingVisitor& v) const;

 private:
  ModelRecording(const ModelSpec& model, std::string measurements_path, std::string inputs_path);
  void validate();

  std::vector<std::string> measurement_header_, input_header_;
  std::string measurements_path_, inputs_path_;
  std::string measurements_text_, inputs_text_;  // held only for from_text
  bool in_memory_ = false;
  ModelRecordingLayout layout_;
};

}  // namespace cmkf::mc
