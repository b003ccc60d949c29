// `cmkf simulate` and `cmkf estimate` on a model file (model_commands.hpp; docs/cli.md,
// "Recordings of a model file"). The simulation draws run r of the campaign's truth (so a
// recording is exactly that run's data); the estimate runs the model's [filter] — the library's
// MultirateAdaptiveFilter of filter.estimator — over the recording with partial measurements
// (docs/math.md, "Partial measurements") and writes the estimate folder `cmkf verify` and
// `cmkf report` read.
#include "model_commands.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <Eigen/Cholesky>
#include <boost/math/distributions/chi_squared.hpp>
#include <cmath>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <utility>

#include "cmkf/format/campaign_format.hpp"
#include "cmkf/format/csv.hpp"
#include "cmkf/format/estimate_format.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/format/output_dir.hpp"
#include "cmkf/format/sha256.hpp"
#include "cmkf/montecarlo/model_recording.hpp"
#include "cmkf/montecarlo/model_spec.hpp"
#include "cmkf/multirate_filter.hpp"
#include "cmkf/random.hpp"
#include "estimate_uncertainty.hpp"
#include "model_truth.hpp"
#include "pattern_information.hpp"
#include "provenance.hpp"
#include "recording_io.hpp"
#include "scenario_tables.hpp"

namespace cmkf::mc::detail {

namespace {

// `cmkf simulate --drop`'s stream of (seed, run); the truth uses streams 0, 1 and 2.
constexpr std::uint64_t kCellDropStream = 3;

std::string join_header(const std::vector<std::string>& names) {
  return fmt::format("t,{}\n", fmt::join(names, ","));
}

}  // namespace

io::CommandSummary simulate_model(const Scenario& s, const SimulateOptions& o) {
  const ModelSpec& spec = *s.model;
  if (o.fix_every != 1 || o.drop_fixes != 0.0)
    throw io::InputError("<command line>", 0,
                         "--fix-every and --drop-fixes are the seed recording's options; a model "
                         "file measures at its measure_every and drops cells with --drop P");
  if (!(o.drop >= 0.0 && o.drop < 1.0))
    throw io::InputError("<command line>", 0, fmt::format("--drop {} must lie in [0, 1)", o.drop));
  const std::int64_t K = s.steps();
  const int k = spec.measure_every;
  Truth truth(spec, s.dt, K);
  Truth::Run run;
  truth.begin(run, o.seed, o.run);
  // The dropped cells' own stream: the truth and the measurements are those of the recording
  // without drops (and of campaign run `o.run`).
  RandomStream drops({o.seed, o.run, kCellDropStream});
  io::OutputDir out(o.out);
  auto& meas = out.open(std::string(kMeasurementsCsv));
  auto& truth_csv = out.open("truth.csv");
  std::ostream* inputs = spec.inputs.empty() ? nullptr : &out.open(std::string(kInputsCsv));
  meas << join_header(spec.measurements);
  truth_csv << join_header(spec.states);
  if (inputs) *inputs << join_header(spec.inputs);
  std::int64_t dropped_cells = 0, dropped_rows = 0;
  std::string line;
  const auto row = [&line](double t, const VectorX& v) {
    line = time_text(t);
    for (Eigen::Index i = 0; i < v.size(); ++i) {
      line += ',';
      line += io::format_double(v(i));
    }
    line += '\n';
    return line;
  };
  // One draw per cell of every row but the first and the last (which keep every component: the
  // filter starts from the first, and the last sets the record's end), whatever P is: the
  // pattern depends on (seed, run) only.
  std::int64_t step_now = 0;
  const auto write_measurement = [&](double t, bool droppable) {
    line = time_text(t);
    bool any = false;
    std::int64_t dropped = 0;
    for (Eigen::Index j = 0; j < run.z.size(); ++j) {
      line += ',';
      // A component with its own interval is measured only at the steps it divides.
      if (!spec.component_every.empty() &&
          step_now % spec.component_every[static_cast<std::size_t>(j)] != 0)
        continue;
      if (droppable && drops.uniform() < o.drop) {
        ++dropped;
        continue;
      }
      line += io::format_double(run.z(j));
      any = true;
    }
    dropped_cells += dropped;
    if (!any) {
      ++dropped_rows;  // a row needs a component: the epoch is missing
      return;
    }
    meas << line << '\n';
  };
  truth_csv << row(0.0, run.x);
  write_measurement(0.0, false);
  for (std::int64_t step = 0; step < K; ++step) {
    const bool measured = (step + 1) % k == 0;
    truth.advance(run, measured, false);
    const double t = static_cast<double>(step + 1) * s.dt;
    if (inputs) *inputs << row(static_cast<double>(step) * s.dt, run.u);
    truth_csv << row(t, run.x);
    step_now = step + 1;
    if (measured) write_measurement(t, step + 1 < K);
  }
  nlohmann::json j;
  j["format"] = io::kModelSimulationFormat;
  j["command"] = "simulate";
  j["seed"] = o.seed;
  j["run"] = o.run;
  j["steps"] = K;
  j["measure_every"] = k;
  j["drop"] = o.drop;
  j["dropped_cells"] = dropped_cells;
  j["dropped_rows"] = dropped_rows;
  return finish_simulation(out, std::move(j), s);
}

namespace {

// The filter that runs over the recording: the built-in MultirateAdaptiveFilter of
// filter.estimator on the model's [filter] side, or a user's (EstimateOptions::filter_factory),
// started at the prior like a campaign run (model_kernel.cpp's context).
struct RecordingFilters {
  const ModelSpec& spec;
  FilterFactory factory;
  std::shared_ptr<const MultirateAdaptiveFilter> builtin;  // null for a user's filter

  std::unique_ptr<FilterUnderTest> start(const VectorX& x0, const MatrixX& P0) const {
    auto f = factory();
    CMKF_ENSURE(f != nullptr, "the filter factory returned no filter");
    FilterContext c;
    c.dt = spec.dt;
    c.measure_every = spec.measure_every;
    c.x0 = x0;
    c.P0 = P0;
    c.theta0 = spec.filter.theta;
    f->start(c);
    // history.csv writes the model's states: a filter with others cannot be recorded here (a
    // campaign refuses it at its first step likewise).
    const auto n = static_cast<Eigen::Index>(spec.states.size());
    CMKF_ENSURE(
        f->state().size() == n && f->covariance().rows() == n && f->covariance().cols() == n,
        "filter \"{}\": state {} and covariance {}x{}, the model has {} states", f->name(),
        f->state().size(), f->covariance().rows(), f->covariance().cols(), n);
    return f;
  }
};

// What the estimate folder records of a filter's noise parameters: the built-in filter's
// estimate, or a user's parameters() (its updates counted as samples, admissible when finite).
struct ParameterView {
  VectorX theta, latest;
  std::int64_t samples = 0, inadmissible = 0;
  bool admissible = false;
  const NoiseEstimate* estimate = nullptr;  // the built-in filter's
};
ParameterView parameters_of(const FilterUnderTest& f, std::int64_t updates) {
  ParameterView v;
  if (const auto* m = dynamic_cast<const MultirateAdaptiveFilter*>(&f)) {
    v.estimate = &m->estimate();
    v.theta = v.estimate->theta;
    v.latest = v.estimate->theta_latest;
    v.samples = v.estimate->samples;
    v.inadmissible = v.estimate->inadmissible_steps;
    v.admissible = v.estimate->admissible;
    return v;
  }
  v.theta = f.parameters();
  v.latest = f.parameters_raw();
  v.samples = updates;
  v.inadmissible = f.inadmissible_steps();
  v.admissible = v.theta.size() > 0 && v.theta.allFinite();
  return v;
}

// One epoch's innovation as innovations.csv writes it: nu over the components measured, its
// covariance S and w = L^-1 nu (S = L L^T).
struct EpochInnovation {
  VectorX nu, w;
  MatrixX S;
  double nis = 0.0;
};
EpochInnovation whitened(VectorX nu, MatrixX S) {
  EpochInnovation e;
  const Eigen::LLT<MatrixX> llt(S);
  CMKF_ENSURE(llt.info() == Eigen::Success, "innovation covariance S is not positive definite");
  e.w = llt.matrixL().solve(nu);
  e.nis = e.w.squaredNorm();
  e.nu = std::move(nu);
  e.S = std::move(S);
  return e;
}
// The innovation of the built-in filter's prediction (x, P) for the components `rows` of z:
// what the gate judges before the update (and what an edited epoch records).
EpochInnovation predicted_innovation(const DynamicModel& model, const VectorX& x, const MatrixX& P,
                                     const VectorX& z, const MeasurementRows& rows) {
  const MatrixX Hs = model.H()(rows, Eigen::all);
  return whitened(z(rows) - Hs * x, Hs * P * Hs.transpose() + model.R()(rows, rows));
}
// The filter's own innovation of the update it just made (FilterUnderTest::innovation(), as a
// campaign records it: a user's filter, linear or not, reports its own nu and S).
EpochInnovation own_innovation(const FilterUnderTest& f, std::size_t measured) {
  const auto r = static_cast<Eigen::Index>(measured);
  CMKF_ENSURE(f.innovation().size() == r && f.innovation_covariance().rows() == r &&
                  f.innovation_covariance().cols() == r,
              "filter \"{}\": innovation {} and its covariance {}x{} after an update of {} "
              "components",
              f.name(), f.innovation().size(), f.innovation_covariance().rows(),
              f.innovation_covariance().cols(), r);
  return whitened(f.innovation(), f.innovation_covariance());
}

std::vector<double> to_vector(const VectorX& v) { return {v.begin(), v.end()}; }

nlohmann::json optional_vector(const std::optional<VectorX>& v) {
  return v ? nlohmann::json(to_vector(*v)) : nlohmann::json();
}

}  // namespace

io::CommandSummary estimate_model(const Scenario& s, const EstimateOptions& o) {
  const std::string start_time = utc_now();
  const ModelSpec& spec = *s.model;
  if (!o.imu.empty() || !o.fixes.empty())
    throw io::InputError("<command line>", 0,
                         "--imu and --fixes are the seed recording's files; a model file's "
                         "recording is --measurements FILE [--inputs FILE]");
  if (o.measurements.empty())
    throw io::InputError("<command line>", 0,
                         "--measurements FILE is required with a model file (--scenario)");
  if (o.filter_factory && o.filter_name.empty())
    throw io::InputError("<configuration>", 0, "a user's filter needs a filter_name");
  // The recording is validated completely before anything is configured or run.
  const ModelRecording rec = ModelRecording::open(spec, o.measurements, o.inputs);
  const ModelRecordingLayout& L = rec.layout();
  const DynamicModel model = spec.filter_model();
  RecordingFilters filters{spec, o.filter_factory, nullptr};
  if (!o.filter_factory) {
    filters.builtin = std::make_shared<const MultirateAdaptiveFilter>(
        model, spec.measure_every, s.filter.estimator, spec.filter.theta, spec.filter_P0,
        multirate_options(s.filter));
    filters.factory = [b = filters.builtin] {
      return std::make_unique<MultirateAdaptiveFilter>(*b);
    };
  }
  const std::string estimator = o.filter_factory ? o.filter_name : s.filter.estimator;
  const auto probe = filters.factory();
  CMKF_ENSURE(probe != nullptr, "the filter factory returned no filter");
  const auto can = [&](bool ok, const std::string& file, long line, const std::string& what) {
    if (!ok)
      throw io::InputError(file, line,
                           fmt::format("{}: filter \"{}\" cannot run on it (docs/"
                                       "model-files.md, \"Recordings\", lists the estimators that "
                                       "can: \"ml\" and \"fixed\" take any pattern)",
                                       what, estimator));
  };
  can(L.partial_rows == 0 || probe->handles_partial_measurements(), o.measurements,
      L.first_partial_line, "this row measures only some components");
  can(L.missing_epochs == 0 || probe->handles_missing_measurements(), o.measurements,
      L.first_gap_line,
      fmt::format("the epoch at t = {} has no row (the grid is every {} steps)",
                  time_text(L.first_gap_t), L.measure_every));
  const int m = static_cast<int>(spec.measurements.size());
  const int n = static_cast<int>(spec.states.size());
  const int p = static_cast<int>(spec.parameters.size());
  // The gate: a consistent filter's NIS over the components present is chi2(their number), so
  // P is the rate at which it edits epochs of a correct filter.
  std::vector<double> gate_threshold;
  if (o.gate) {
    if (!(*o.gate > 0.0 && *o.gate < 1.0))
      throw io::InputError("<command line>", 0,
                           fmt::format("--gate {} must lie strictly between 0 and 1", *o.gate));
    can(probe->handles_missing_measurements(), "<command line>", 0,
        "--gate edits epochs, which the filter must then skip");
    // The gate judges the prediction before the update, which only the built-in filter's model
    // gives: a user's filter reports its innovation after its update.
    if (o.filter_factory)
      throw io::InputError("<command line>", 0,
                           "--gate judges the innovation of the prediction, which a user's filter "
                           "does not report (its innovation() is that of its update)");
    for (int d = 1; d <= m; ++d)
      gate_threshold.push_back(boost::math::quantile(
          boost::math::complement(boost::math::chi_squared(static_cast<double>(d)), *o.gate)));
  }

  io::OutputDir out(o.out);
  io::RecordedWriter hist(out.open(std::string(io::files::kHistoryCsv)),
                          std::string(io::files::kHistoryCsv));
  io::RecordedWriter innov(out.open(std::string(io::files::kInnovationsCsv)),
                           std::string(io::files::kInnovationsCsv));
  {
    std::vector<std::string> h{"t"};
    h.insert(h.end(), spec.parameters.begin(), spec.parameters.end());
    h.push_back("admissible");
    h.insert(h.end(), spec.states.begin(), spec.states.end());
    for (const auto& x : spec.states) h.push_back("sd_" + x);
    h.push_back("nis");
    for (const auto& x : spec.parameters) h.push_back("sd_" + x);
    hist.write(fmt::format("{}\n", fmt::join(h, ",")));
    innov.write(fmt::format("{}\n", fmt::join(io::innovations_header(spec.measurements), ",")));
  }
  // The estimator's theory of its spread (the built-in filter's; none for a user's).
  std::optional<UncertaintyTrack> track;
  if (filters.builtin) track.emplace(filters.builtin->lifted_model(), estimator, spec.filter.theta);
  const auto running_sd = [&](const ParameterView& v) -> std::optional<VectorX> {
    if (!track || !v.estimate) return std::nullopt;
    return track->sd(*v.estimate);
  };
  std::int64_t updates = 0;
  std::string line;
  const auto cell = [&line](double v) {
    line += ',';
    if (std::isfinite(v)) line += io::format_double(v);
  };
  const auto write_row = [&](const FilterUnderTest& f, double t, double nis) {
    const ParameterView v = parameters_of(f, updates);
    const auto sd = running_sd(v);
    line = time_text(t);
    for (int i = 0; i < p; ++i) cell(i < v.theta.size() ? v.theta(i) : NAN);
    line += v.admissible ? ",1" : ",0";
    for (int i = 0; i < n; ++i) cell(f.state()(i));
    for (int i = 0; i < n; ++i) cell(std::sqrt(f.covariance()(i, i)));
    cell(nis);
    for (int i = 0; i < p; ++i) cell(sd ? (*sd)(i) : NAN);
    line += '\n';
    hist.write(line);
  };
  const auto write_innovation = [&](double t, const EpochInnovation& inn,
                                    const MeasurementRows& rows, bool edited) {
    std::vector<double> w(static_cast<std::size_t>(m), NAN), nu = w, sd = w;
    for (std::size_t r = 0; r < rows.size(); ++r) {
      const auto j = static_cast<std::size_t>(rows[r]);
      const auto i = static_cast<Eigen::Index>(r);
      w[j] = inn.w(i);
      nu[j] = inn.nu(i);
      sd[j] = std::sqrt(inn.S(i, i));
    }
    line = time_text(t);
    cell(inn.nis);
    for (double v : w) cell(v);
    for (double v : nu) cell(v);
    for (double v : sd) cell(v);
    line += edited ? ",1\n" : ",0\n";
    innov.write(line);
  };

  // The standard error: with every component at every epoch, the estimator's asymptotic theory
  // at the estimate ("ml": the Cramer-Rao bound of this record length), as for the seed's
  // recordings; with partial or missing epochs that bound (of complete data) is too narrow: the
  // running sd here, and for "ml" the information of the record's own pattern at the estimate
  // once the record is through (pattern_information.hpp).
  const bool complete = L.partial_rows == 0 && L.missing_epochs == 0;
  struct Spread {
    std::optional<VectorX> sd, crb_sd;
    std::string note;
  };
  const auto spread = [&](const ParameterView& v, double measurements) {
    Spread r;
    if (!filters.builtin || !v.estimate) {
      r.note = "a user's filter: the suite has no theory of its estimator's spread";
      return r;
    }
    const auto u = estimate_uncertainty(filters.builtin->lifted_model(), estimator, v.theta,
                                        static_cast<double>(v.samples), measurements);
    r.sd = complete ? u.sd : running_sd(v);
    r.crb_sd = u.crb_sd;
    r.note = u.note;
    return r;
  };

  // The record's halves (`cmkf verify`'s stability check): the first half's estimate is the
  // whole filter's at the split, the second's a filter started afresh at theta0 from the whole
  // filter's prediction there, fed only what follows. The split is the first complete row at or
  // after the middle epoch.
  const std::int64_t split = (L.epochs - 1) / 2;
  std::unique_ptr<FilterUnderTest> filter = filters.start(spec.filter_x0, spec.filter_P0);
  std::unique_ptr<FilterUnderTest> second;
  std::int64_t first_half_updates = 0, second_edited = 0, split_epoch = -1;
  std::vector<double> edited_t;
  std::set<std::int64_t> edited_epochs;
  VectorX split_x;  // the whole filter's prediction at the split: the second half's prior
  MatrixX split_P;
  nlohmann::json halves;
  const auto half = [&](const FilterUnderTest& f, std::int64_t measurements, std::int64_t edited) {
    const ParameterView v = parameters_of(f, measurements);
    return nlohmann::json{
        {"theta", to_vector(v.theta)},
        {"theta_sd", optional_vector(spread(v, static_cast<double>(measurements)).sd)},
        {"samples", v.samples},
        {"edited_fixes", edited}};
  };
  // One epoch's update of filter f, or its edit by the gate (judged on the prediction); returns
  // the innovation it records: the prediction's for an edited epoch, else the filter's own.
  struct Epoch {
    EpochInnovation innovation;
    bool edited = false;
  };
  const auto update = [&](FilterUnderTest& f, const VectorX& z, const MeasurementRows& rows) {
    if (!gate_threshold.empty()) {
      EpochInnovation inn = predicted_innovation(model, f.state(), f.covariance(), z, rows);
      if (inn.nis > gate_threshold[rows.size() - 1]) {
        f.skip();
        return Epoch{std::move(inn), true};
      }
    }
    if (static_cast<int>(rows.size()) == m) {
      f.update(z);
    } else {
      f.update_rows(z, rows);
    }
    return Epoch{own_innovation(f, rows.size()), false};
  };
  rec.replay({[&](std::int64_t e, double t, const VectorX& z, const MeasurementRows& rows) {
                if (e == 0) {
                  filter->update(z);
                  write_row(*filter, t, NAN);
                  return;
                }
                const bool starts_second =
                    !second && split >= 1 && e >= split && static_cast<int>(rows.size()) == m;
                const VectorX x_prior = starts_second ? filter->state() : VectorX();
                const MatrixX P_prior = starts_second ? filter->covariance() : MatrixX();
                const Epoch epoch = update(*filter, z, rows);
                const bool edited = epoch.edited;
                ++updates;
                if (edited) {
                  edited_t.push_back(t);
                  edited_epochs.insert(e);
                }
                write_row(*filter, t, epoch.innovation.nis);
                write_innovation(t, epoch.innovation, rows, edited);
                if (second && update(*second, z, rows).edited) ++second_edited;
                if (starts_second) {
                  first_half_updates = updates;
                  halves["split_t"] = t - L.t0;
                  halves["first"] =
                      half(*filter, updates, static_cast<std::int64_t>(edited_t.size()));
                  second = filters.start(x_prior, P_prior);
                  second->update(z);
                  split_epoch = e;
                  split_x = x_prior;
                  split_P = P_prior;
                }
              },
              [&](const VectorX& u) {
                filter->predict(u);
                if (second) second->predict(u);
              },
              [&](std::int64_t, double) {
                filter->skip();
                if (second) second->skip();
              }});
  if (second) halves["second"] = half(*second, updates - first_half_updates, second_edited);
  const ParameterView v = parameters_of(*filter, updates);
  // With partial or missing epochs, "ml"'s standard errors from the information of the record's
  // own pattern at each estimate (pattern_information.hpp): the whole record and each half.
  std::optional<VectorX> pattern_whole;
  if (!complete && filters.builtin && estimator == "ml") {
    std::vector<PatternStretch> stretches{
        {v.theta, spec.filter_x0, spec.filter_P0, 0, L.epochs - 1}};
    if (second) {
      const auto first = halves["first"]["theta"].get<std::vector<double>>();
      stretches.push_back({Eigen::Map<const VectorX>(first.data(), std::ssize(first)),
                           spec.filter_x0, spec.filter_P0, 0, split_epoch});
      stretches.push_back(
          {parameters_of(*second, 0).theta, split_x, split_P, split_epoch, L.epochs - 1});
    }
    const auto sds = pattern_sd(rec, model, spec.measure_every, multirate_options(s.filter),
                                stretches, edited_epochs);
    pattern_whole = sds[0];
    if (second) {
      halves["first"]["theta_sd"] = optional_vector(sds[1]);
      halves["second"]["theta_sd"] = optional_vector(sds[2]);
    }
  }
  nlohmann::json j;
  j["format"] = io::kModelEstimateFormat;
  j["estimator"] = estimator;
  j["model"] = spec.name;
  j["parameters"] = spec.parameters;
  // Whether the filter estimates its noise (`cmkf verify`'s stability check applies).
  j["adaptive"] = o.filter_factory ? v.theta.size() > 0 : estimator != "fixed";
  j["samples"] = v.samples;
  j["theta"] = to_vector(v.theta);
  j["theta_latest"] = to_vector(v.latest);
  j["admissible"] = v.admissible;
  j["inadmissible_steps"] = v.inadmissible;
  const auto used = updates - static_cast<std::int64_t>(edited_t.size());
  Spread sp = spread(v, static_cast<double>(used));
  if (pattern_whole) sp.sd = pattern_whole;
  j["theta_sd"] = optional_vector(sp.sd);
  j["theta_ci95"] = nlohmann::json();
  if (sp.sd) {
    j["theta_ci95"] = nlohmann::json::array();
    for (int i = 0; i < p; ++i)
      j["theta_ci95"].push_back({v.theta(i) - kZ95 * (*sp.sd)(i), v.theta(i) + kZ95 * (*sp.sd)(i)});
  }
  j["theta_crb_sd"] = optional_vector(sp.crb_sd);
  std::string note = sp.note;
  if (!complete && sp.crb_sd)
    note += std::string(note.empty() ? "" : "; ") +
            "theta_crb_sd is the bound of complete measurements at every epoch: the record has "
            "partial or missing epochs";
  if (!note.empty()) j["uncertainty_note"] = note;
  j["halves"] = halves;
  j["measurements"] = updates;
  j["missing_fixes"] = L.missing_epochs;
  j["partial_rows"] = L.partial_rows;
  j["component_rows"] = L.cells;
  j["gate"] = o.gate ? nlohmann::json{{"probability", *o.gate}} : nlohmann::json();
  j["edited_fixes"] = edited_t.size();
  j["edited_t"] = edited_t;
  j["dt"] = L.dt;
  j["measure_every"] = L.measure_every;
  j["steps"] = L.steps;
  j["measurements_file"] = o.measurements;
  j["measurements_sha256"] = L.measurements_sha256;
  j["inputs_file"] = o.inputs.empty() ? nlohmann::json() : nlohmann::json(o.inputs);
  j["inputs_sha256"] = o.inputs.empty() ? nlohmann::json() : nlohmann::json(L.inputs_sha256);
  j["t0"] = L.t0;
  j["duration"] = L.dt * static_cast<double>(L.steps);
  j["measurement_names"] = spec.measurements;
  j["state_names"] = spec.states;
  j["files"] = io::file_records_json({hist.record(), innov.record()});
  j["config"] = to_json(s);
  j["final_state"] = to_vector(filter->state());
  j["final_sd"] = to_vector(filter->covariance().diagonal().cwiseSqrt());
  const std::string estimate_text = j.dump(2) + "\n";
  const nlohmann::json run = {
      {"format", io::kEstimateRunFormat}, {"host", host_name()},
      {"start_time", start_time},         {"end_time", utc_now()},
      {"command", shell_join(o.command)}, {"estimate_json_sha256", io::sha256_hex(estimate_text)}};
  out.open(std::string(io::files::kEstimateJson)) << estimate_text;
  out.open(std::string(io::files::kRunJson)) << run.dump(2) << "\n";
  io::supersede_judgement(out, true);
  out.commit();
  io::CommandSummary summary;
  summary.notes = s.notes;
  summary.message =
      fmt::format("filter {} on model {}: {} updates\n", estimator, spec.name, updates);
  for (int i = 0; i < p && i < v.theta.size(); ++i)
    summary.message +=
        fmt::format("  {} = {:.10e}{}\n", spec.parameters[static_cast<std::size_t>(i)], v.theta(i),
                    sp.sd ? fmt::format(" +- {:.3e} (1 sd)", (*sp.sd)(i)) : std::string());
  return summary;
}

}  // namespace cmkf::mc::detail
