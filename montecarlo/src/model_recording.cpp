// A model file's recording (model_recording.hpp): validated in two streaming passes (the
// measurements, which fix t0 and the last step; then the inputs against them), replayed in a
// third that checks each file's bytes again. Every pass reads through io::CsvReader, whose
// memory does not grow with the file.
#include "cmkf/montecarlo/model_recording.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <utility>

#include "cmkf/format/csv_reader.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/format/input_paths.hpp"
#include "cmkf/montecarlo/recorded_data.hpp"
#include "cmkf/montecarlo/scenario.hpp"
#include "input_bounds.hpp"
#include "recording_io.hpp"

namespace cmkf::mc {

using detail::time_text;

namespace {

std::vector<std::string> header_of(const std::vector<std::string>& names) {
  std::vector<std::string> h{"t"};
  h.insert(h.end(), names.begin(), names.end());
  return h;
}

// The value bounds of one row (column 0 is t).
void check_bounds(const std::vector<double>& c, const std::vector<std::string>& header,
                  const std::string& path, long line) {
  if (std::abs(c[0]) > detail::kMaxTime)
    throw io::InputError(path, line,
                         fmt::format("t = {} is beyond +-{:g} s", c[0], detail::kMaxTime));
  for (std::size_t i = 1; i < c.size(); ++i)
    if (std::abs(c[i]) > detail::kMaxRecordedValue)
      throw io::InputError(path, line,
                           fmt::format("column '{}': {} is beyond +-{:g}, the bound that keeps "
                                       "the filter's arithmetic finite",
                                       header[i], c[i], detail::kMaxRecordedValue));
}

// The base step of time t: t0 + k dt to the tolerance, or an error at the row.
std::int64_t step_of(double t, double t0, double dt, const std::string& path, long line) {
  const double k = std::round((t - t0) / dt);
  if (!(k >= 0.0 && k <= static_cast<double>(kMaxSteps)) ||
      std::abs(t - (t0 + k * dt)) > kTimeTolerance * dt)
    throw io::InputError(path, line,
                         fmt::format("time {} is not on the model's base grid t0 + k dt (t0 = {}, "
                                     "dt = {}, tolerance {:.1e} dt)",
                                     time_text(t), time_text(t0), dt, kTimeTolerance));
  return static_cast<std::int64_t>(k);
}

}  // namespace

ModelRecording::ModelRecording(const ModelSpec& model, std::string measurements_path,
                               std::string inputs_path)
    : measurement_header_(header_of(model.measurements)),
      input_header_(header_of(model.inputs)),
      measurements_path_(std::move(measurements_path)),
      inputs_path_(std::move(inputs_path)) {
  layout_.dt = model.dt;
  layout_.measure_every = model.measure_every;
}

ModelRecording ModelRecording::open(const ModelSpec& model, const std::string& measurements_path,
                                    const std::string& inputs_path) {
  io::require_regular_file(measurements_path, "estimate");
  if (!inputs_path.empty()) io::require_regular_file(inputs_path, "estimate");
  if (model.inputs.empty() != inputs_path.empty())
    throw io::InputError("<command line>", 0,
                         model.inputs.empty()
                             ? fmt::format("--inputs: the model {} has no inputs", model.name)
                             : fmt::format("--inputs is required: the model {} has inputs {}",
                                           model.name, fmt::join(model.inputs, ",")));
  ModelRecording r(model, measurements_path, inputs_path);
  r.validate();
  return r;
}

ModelRecording ModelRecording::from_text(const ModelSpec& model, std::string measurements_text,
                                         const std::string& measurements_path,
                                         std::string inputs_text, const std::string& inputs_path) {
  ModelRecording r(model, measurements_path, model.inputs.empty() ? std::string() : inputs_path);
  r.measurements_text_ = std::move(measurements_text);
  r.inputs_text_ = std::move(inputs_text);
  r.in_memory_ = true;
  r.validate();
  return r;
}

void ModelRecording::validate() {
  ModelRecordingLayout& L = layout_;
  const std::size_t m = measurement_header_.size() - 1;
  const auto k = static_cast<std::int64_t>(L.measure_every);
  L.cells.assign(m, 0);
  // Pass 1: the measurements. Times increasing, on the base grid and on the epochs' grid.
  io::CsvReader meas = detail::recording_reader(in_memory_, measurements_text_, measurements_path_,
                                                measurement_header_);
  meas.allow_empty_cells();
  double previous = 0.0;
  std::int64_t previous_epoch = 0;
  long last_line = 1;
  while (meas.next()) {
    const std::vector<double>& c = meas.row();
    const long line = meas.line();
    last_line = line;
    const double t = c[0];
    if (std::isnan(t)) throw io::InputError(measurements_path_, line, "t is empty");
    std::size_t present = 0;
    for (std::size_t j = 0; j < m; ++j) {
      if (std::isnan(c[j + 1])) continue;
      ++present;
      ++L.cells[j];
    }
    if (present == 0)
      throw io::InputError(measurements_path_, line,
                           "the row measures no component (every cell after t is empty)");
    std::vector<double> values{t};
    for (std::size_t j = 0; j < m; ++j) values.push_back(std::isnan(c[j + 1]) ? 0.0 : c[j + 1]);
    check_bounds(values, measurement_header_, measurements_path_, line);
    if (L.rows == 0) {
      L.t0 = t;
      if (present != m)
        throw io::InputError(measurements_path_, line,
                             "the first row must measure every component (the filter starts "
                             "from the model's prior updated with it)");
    } else if (!(t > previous)) {
      throw io::InputError(measurements_path_, line,
                           fmt::format("time {} does not increase (previous row {})", time_text(t),
                                       time_text(previous)));
    }
    const std::int64_t step = step_of(t, L.t0, L.dt, measurements_path_, line);
    if (step % k != 0)
      throw io::InputError(measurements_path_, line,
                           fmt::format("time {} is step {} of the base grid, not a multiple of "
                                       "the model's measurement interval {} (measure_every)",
                                       time_text(t), step, k));
    const std::int64_t epoch = step / k;
    if (L.rows > 0 && epoch > previous_epoch + 1 && L.first_gap_line == 0) {
      L.first_gap_line = line;
      L.first_gap_t = L.t0 + static_cast<double>((previous_epoch + 1) * k) * L.dt;
    }
    if (L.rows > 0) L.missing_epochs += epoch - previous_epoch - 1;
    if (present != m) {
      ++L.partial_rows;
      if (L.first_partial_line == 0) L.first_partial_line = line;
    }
    previous_epoch = epoch;
    previous = t;
    L.steps = step;
    ++L.rows;
  }
  if (L.rows < 2)
    throw io::InputError(measurements_path_, last_line,
                         fmt::format("need at least 2 measurement rows, got {}", L.rows));
  L.epochs = L.steps / k + 1;
  L.measurements_sha256 = meas.sha256_hex();
  if (inputs_path_.empty()) return;
  // Pass 2: the inputs, one row per base step from t0, up to the last measurement's step (one
  // more allowed).
  io::CsvReader in =
      detail::recording_reader(in_memory_, inputs_text_, inputs_path_, input_header_);
  std::int64_t row = 0;
  long in_line = 1;
  while (in.next()) {
    const std::vector<double>& c = in.row();
    in_line = in.line();
    check_bounds(c, input_header_, inputs_path_, in_line);
    const double expected = L.t0 + static_cast<double>(row) * L.dt;
    if (std::abs(c[0] - expected) > kTimeTolerance * L.dt)
      throw io::InputError(inputs_path_, in_line,
                           fmt::format("time {} is not step {} of the base grid: expected {} "
                                       "(t0 = {} from {}, dt = {})",
                                       time_text(c[0]), row, time_text(expected), time_text(L.t0),
                                       measurements_path_, L.dt));
    if (row > L.steps)
      throw io::InputError(
          inputs_path_, in_line,
          fmt::format("a row beyond step {}: the last measurement (t = {}) "
                      "needs inputs up to step {} (one more row is allowed)",
                      L.steps, time_text(L.t0 + static_cast<double>(L.steps) * L.dt), L.steps - 1));
    ++row;
  }
  if (row < L.steps)
    throw io::InputError(
        inputs_path_, in_line,
        fmt::format("the inputs end at step {} (t = {}): the measurements need "
                    "a row for every step up to {} (t = {})",
                    row - 1, time_text(L.t0 + static_cast<double>(row - 1) * L.dt), L.steps - 1,
                    time_text(L.t0 + static_cast<double>(L.steps - 1) * L.dt)));
  L.inputs_sha256 = in.sha256_hex();
}

void ModelRecording::replay(const ModelRecordingVisitor& v) const {
  const ModelRecordingLayout& L = layout_;
  const std::size_t m = measurement_header_.size() - 1;
  const auto k = static_cast<std::int64_t>(L.measure_every);
  io::CsvReader meas = detail::recording_reader(in_memory_, measurements_text_, measurements_path_,
                                                measurement_header_);
  meas.allow_empty_cells();
  std::optional<io::CsvReader> in;
  if (!inputs_path_.empty())
    in.emplace(detail::recording_reader(in_memory_, inputs_text_, inputs_path_, input_header_));
  const auto nu = static_cast<Eigen::Index>(input_header_.size() - 1);
  VectorX z(static_cast<Eigen::Index>(m)), u = VectorX::Zero(nu);
  MeasurementRows rows;
  std::int64_t step = 0;  // inputs delivered
  std::int64_t epoch = -1;
  const auto advance_to = [&](std::int64_t target) {
    for (; step < target; ++step) {
      if (in) {
        if (!in->next())
          throw io::InputError(inputs_path_, 0, "the file changed while it was being read");
        for (Eigen::Index i = 0; i < nu; ++i) u(i) = in->row()[static_cast<std::size_t>(i) + 1];
      }
      v.input(u);
    }
  };
  while (meas.next()) {
    const std::vector<double>& c = meas.row();
    const double t = c[0];
    const auto e = static_cast<std::int64_t>(std::round((t - L.t0) / L.dt)) / k;
    rows.clear();
    for (std::size_t j = 0; j < m; ++j) {
      z(static_cast<Eigen::Index>(j)) = c[j + 1];
      if (!std::isnan(c[j + 1])) rows.push_back(static_cast<int>(j));
    }
    for (std::int64_t g = epoch + 1; g < e; ++g) {
      advance_to(g * k);
      v.missing(g, L.t0 + static_cast<double>(g * k) * L.dt);
    }
    advance_to(e * k);
    v.measurement(e, t, z, rows);
    epoch = e;
  }
  detail::expect_same_bytes(meas, L.measurements_sha256);
  if (in) {
    while (in->next()) {
    }
    detail::expect_same_bytes(*in, L.inputs_sha256);
  }
}

}  // namespace cmkf::mc
