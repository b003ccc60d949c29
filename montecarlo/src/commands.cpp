#include "cmkf/montecarlo/commands.hpp"

#include <fmt/format.h>
#include <fmt/ostream.h>
#include <fmt/ranges.h>

#include <Eigen/Cholesky>
#include <boost/math/distributions/chi_squared.hpp>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <utility>

#include "cmkf/format/campaign_format.hpp"
#include "cmkf/format/csv.hpp"
#include "cmkf/format/estimate_format.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/format/output_dir.hpp"
#include "cmkf/format/sha256.hpp"
#include "cmkf/montecarlo/recorded_data.hpp"
#include "cmkf/montecarlo/scenario.hpp"
#include "cmkf/random.hpp"
#include "cmkf/simulator.hpp"
#include "estimate_uncertainty.hpp"
#include "model_commands.hpp"
#include "provenance.hpp"
#include "recording_filter.hpp"
#include "recording_io.hpp"
#include "seed_kernel.hpp"

namespace cmkf::mc {

using detail::time_text;

namespace {

// `cmkf simulate --drop-fixes`' stream of (seed, run); the truth simulator uses 0 and 1.
constexpr std::uint64_t kFixDropStream = 2;

}  // namespace

io::CommandSummary run_simulate(const SimulateOptions& o) {
  // The user's own keys are validated as given (a bad --set is refused even where --duration
  // replaces it); --duration is then applied, and what it breaks is reported at --duration.
  Scenario s = load_scenario(o.scenario, o.sets);
  if (o.duration) {
    if (!(*o.duration > 0.0) || !std::isfinite(*o.duration))
      throw io::InputError("<command line>", 0,
                           fmt::format("--duration must be positive, got {}", *o.duration));
    std::vector<std::string> sets = o.sets;
    sets.push_back(fmt::format("duration={}", io::format_double(*o.duration)));
    // A simulation has no checkpoints: a model file's [campaign] checkpoints beyond the new
    // duration are its campaigns', not an error of this recording.
    if (s.model)
      sets.push_back(fmt::format("campaign.checkpoints=[{}]", io::format_double(*o.duration)));
    try {
      s = load_scenario(o.scenario, sets);
    } catch (const io::InputError& e) {
      if (e.file() != override_source(sets.size())) throw;
      throw io::InputError("<command line>", 0, "--duration: " + e.reason());
    }
  }
  if (s.model) return detail::simulate_model(s, o);
  if (o.drop != 0.0)
    throw io::InputError("<command line>", 0,
                         "--drop is a model file's option; the seed recording drops fixes with "
                         "--drop-fixes P");
  const std::int64_t K = s.steps();
  if (o.fix_every < 1 || K % o.fix_every != 0)
    throw io::InputError("<command line>", 0,
                         fmt::format("--fix-every {} must be >= 1 and divide the {} IMU steps of "
                                     "the duration",
                                     o.fix_every, K));
  if (!(o.drop_fixes >= 0.0 && o.drop_fixes < 1.0))
    throw io::InputError("<command line>", 0,
                         fmt::format("--drop-fixes {} must lie in [0, 1)", o.drop_fixes));
  seed::TruthSimulator sim(s.truth, o.seed, o.run);
  // The dropouts' own stream: the truth uses streams 0 and 1 of (seed, run), so a recording
  // with dropouts has the same truth and the same fixes as the one without.
  RandomStream drops({o.seed, o.run, kFixDropStream});
  io::OutputDir out(o.out);
  auto& imu = out.open("imu.csv");
  auto& fixes = out.open("fixes.csv");
  auto& truth = out.open("truth.csv");
  imu << "t,dv_x,dv_y\n";
  fixes << "t,r_x,v_x,r_y,v_y\n";
  truth << "t,r_x,v_x,b_x,r_y,v_y,b_y\n";
  std::int64_t dropped = 0;
  auto write_state = [&](bool droppable) {
    const auto& z = sim.fix();
    const auto& x = sim.state();
    const std::string t = time_text(sim.time());
    // One draw per droppable fix, whether or not P is 0: the pattern depends on (seed, run) only.
    if (droppable && drops.uniform() < o.drop_fixes) {
      ++dropped;
    } else {
      fmt::print(fixes, "{},{},{},{},{}\n", t, io::format_double(z(0)), io::format_double(z(1)),
                 io::format_double(z(2)), io::format_double(z(3)));
    }
    fmt::print(truth, "{},{},{},{},{},{},{}\n", t, io::format_double(x(0)), io::format_double(x(1)),
               io::format_double(x(2)), io::format_double(x(3)), io::format_double(x(4)),
               io::format_double(x(5)));
  };
  // The simulator draws a fix at every step (its random stream does not depend on which are
  // written): a multi-rate recording keeps every k-th, so it shares its truth with the
  // same-rate one.
  write_state(false);
  for (std::int64_t k = 0; k < K; ++k) {
    const std::string t = time_text(sim.time());
    const Eigen::Vector2d u = sim.advance();
    fmt::print(imu, "{},{},{}\n", t, io::format_double(u(0)), io::format_double(u(1)));
    if ((k + 1) % o.fix_every == 0) write_state(k + 1 < K);
  }
  nlohmann::json j;
  j["command"] = "simulate";
  j["seed"] = o.seed;
  j["run"] = o.run;
  j["steps"] = K;
  j["fix_every"] = o.fix_every;
  j["drop_fixes"] = o.drop_fixes;
  j["dropped_fixes"] = dropped;
  return detail::finish_simulation(out, std::move(j), s);
}

io::CommandSummary run_estimate(const EstimateOptions& o) {
  const std::string start_time = detail::utc_now();
  // A model file's recording has its own format (model_commands.cpp).
  if (o.config != "seed" && !o.config.empty() && o.imu.empty() && o.fixes.empty()) {
    const Scenario m = load_scenario(o.config, o.sets);
    if (m.model) return detail::estimate_model(m, o);
  }
  if (!o.measurements.empty() || !o.inputs.empty())
    throw io::InputError("<command line>", 0,
                         "--measurements and --inputs are a model file's recording (--scenario "
                         "MODEL.toml); the seed recording is --imu FILE --fixes FILE");
  if (o.imu.empty() || o.fixes.empty())
    throw io::InputError("<command line>", 0,
                         "the seed recording needs --imu FILE and --fixes FILE (a model file's: "
                         "--scenario MODEL.toml --measurements FILE)");
  // The recording is validated completely (streaming passes) before anything is configured or
  // run; the estimation then streams it once more.
  const Recording rec = Recording::open(o.imu, o.fixes);
  const RecordingLayout& L = rec.layout();
  // dt (the IMU period) comes from the timestamps; the configuration supplies the rest of the
  // filter.
  std::vector<std::string> sets = o.sets;
  sets.push_back(fmt::format("dt={}", io::format_double(L.dt)));
  Scenario s = load_scenario(o.config, sets);
  if (s.model)
    throw io::InputError(o.config, 0,
                         "a model file's recording is --measurements FILE [--inputs FILE], not "
                         "--imu and --fixes");
  s.overrides = o.sets;  // record what the user gave, not the injected dt
  const std::vector<std::string> fix_components = detail::seed_layout().measurements;
  // The innovation gate: the NIS of a consistent filter's innovation is chi2(m), so P is the
  // rate at which it edits fixes of a correct filter (docs/math.md, "Missing and edited
  // measurements").
  detail::RecordingFilter::Options fo;
  fo.measure_every = L.measure_every;
  if (o.gate) {
    if (!(*o.gate > 0.0 && *o.gate < 1.0))
      throw io::InputError("<command line>", 0,
                           fmt::format("--gate {} must lie strictly between 0 and 1", *o.gate));
    fo.gate_threshold = boost::math::quantile(boost::math::complement(
        boost::math::chi_squared(static_cast<double>(fix_components.size())), *o.gate));
  }
  fo.skips_epochs = L.missing_fixes > 0;
  const auto make_filter = [&](const Eigen::Vector4d& z0) {
    auto f = detail::RecordingFilter::make(s, fo, z0);
    // A gate may edit a fix: the estimator must be able to skip the epoch, as for a missing one.
    if ((fo.skips_epochs || o.gate.has_value()) && !f->handles_missing()) {
      const std::string why = fmt::format(
          "filter.estimator = \"{}\" cannot skip an epoch without an update (docs/cli.md, "
          "\"Missing and edited fixes\", lists the estimators that can)",
          s.filter.estimator);
      if (L.missing_fixes > 0)
        throw io::InputError(o.fixes, L.first_gap_line,
                             fmt::format("the fix at t = {} is missing (the fixes' grid is every "
                                         "{} IMU rows): {}",
                                         time_text(L.first_gap_t), L.measure_every, why));
      throw io::InputError("<command line>", 0, "--gate: " + why);
    }
    return f;
  };
  const auto filter = make_filter(L.first_fix);

  io::OutputDir out(o.out);
  io::RecordedWriter hist(out.open(std::string(io::files::kHistoryCsv)),
                          std::string(io::files::kHistoryCsv));
  io::RecordedWriter innov(out.open(std::string(io::files::kInnovationsCsv)),
                           std::string(io::files::kInnovationsCsv));
  hist.write(
      "t,S_vx,S_vy,admissible,r_x,v_x,b_x,r_y,v_y,b_y,"
      "sd_r_x,sd_v_x,sd_b_x,sd_r_y,sd_v_y,sd_b_y,nis,sd_S_vx,sd_S_vy\n");
  innov.write(fmt::format("{}\n", fmt::join(io::innovations_header(fix_components), ",")));
  // The estimate's standard error at each fix from the estimator's theory at its current value
  // (the one estimate.json gives at the end; empty without a theory).
  const detail::UncertaintyTrack track(filter->estimator_model(), filter->name(),
                                       Eigen::Vector2d(s.filter.S_v0[0], s.filter.S_v0[1]));
  std::string line;
  // An undefined value (no NIS before the first update, no standard error without a theory)
  // is an empty cell, as in every CSV the tool writes (docs/cli.md, "File formats").
  const auto cell = [&line](double v) {
    line += ',';
    if (std::isfinite(v)) line += io::format_double(v);
  };
  auto write_row = [&](double t, double nis) {
    const auto& e = filter->estimate();
    const auto sd = track.sd(e);
    const VectorX x = filter->state();
    const MatrixX P = filter->covariance();
    line = time_text(t);
    cell(e.theta(0));
    cell(e.theta(1));
    line += e.admissible ? ",1" : ",0";
    for (int i = 0; i < 6; ++i) cell(x(i));
    for (int i = 0; i < 6; ++i) cell(std::sqrt(P(i, i)));
    cell(nis);
    for (int i = 0; i < 2; ++i) cell(sd ? (*sd)(i) : std::numeric_limits<double>::quiet_NaN());
    line += '\n';
    hist.write(line);
  };
  // The innovation of each update, normalised as the campaigns' whiteness checks do:
  // w = L^-1 nu with S = L L^T (docs/math.md, "Whiteness").
  auto write_innovation = [&](double t, const detail::RecordingFilter::Innovation& inn) {
    const Eigen::LLT<Eigen::Matrix4d> llt(inn.S);
    const Eigen::Vector4d w = llt.matrixL().solve(inn.nu);
    line = time_text(t);
    cell(inn.nis);
    for (int i = 0; i < 4; ++i) cell(w(i));
    for (int i = 0; i < 4; ++i) cell(inn.nu(i));
    for (int i = 0; i < 4; ++i) cell(std::sqrt(inn.S(i, i)));
    line += inn.edited ? ",1\n" : ",0\n";
    innov.write(line);
  };
  // The record's halves (`cmkf verify`'s stability check): the first half's estimate is the
  // whole filter's at the middle fix; the second half's comes from a second filter started
  // from that fix, fed only what follows it.
  // The split is the first fix at or after the middle epoch (the middle fix without gaps).
  const std::int64_t split = (L.epochs - 1) / 2;
  std::int64_t updates = 0, first_half_updates = 0;
  std::vector<double> edited_t;
  std::unique_ptr<detail::RecordingFilter> second;
  nlohmann::json halves;
  // Each half's filter applies the gate too; the fixes it edited are counted with its estimate
  // (the second half's filter starts afresh and may edit fixes the whole filter did not).
  std::int64_t second_edited = 0;
  const auto half = [&](const detail::RecordingFilter& f, double fixes_used, std::int64_t edited) {
    const auto& h = f.estimate();
    const auto u = detail::estimate_uncertainty(f.estimator_model(), f.name(), h.theta,
                                                static_cast<double>(h.samples), fixes_used);
    return nlohmann::json{
        {"S_v", {h.theta(0), h.theta(1)}},
        {"S_v_sd", u.sd ? nlohmann::json({(*u.sd)(0), (*u.sd)(1)}) : nlohmann::json()},
        {"samples", h.samples},
        {"edited_fixes", edited}};
  };
  rec.replay({[&](std::int64_t j, double t, const Eigen::Vector4d& z) {
                if (j == 0) {
                  write_row(t, std::numeric_limits<double>::quiet_NaN());
                  return;
                }
                const auto inn = filter->fix(z);
                ++updates;
                if (inn.edited) edited_t.push_back(t);
                write_row(t, inn.nis);
                write_innovation(t, inn);
                if (second && second->fix(z).edited) ++second_edited;
                if (j >= split && split >= 1 && !halves.contains("split_t")) {
                  first_half_updates = updates;
                  halves["split_t"] = t - L.t0;
                  halves["first"] = half(*filter, static_cast<double>(updates),
                                         static_cast<std::int64_t>(edited_t.size()));
                  second = make_filter(z);
                }
              },
              [&](const Eigen::Vector2d& dv) {
                filter->imu(dv);
                if (second) second->imu(dv);
              },
              [&](std::int64_t, double) {
                filter->missing();
                if (second) second->missing();
              }});
  if (second)
    halves["second"] =
        half(*second, static_cast<double>(updates - first_half_updates), second_edited);
  const auto& e = filter->estimate();
  // Gaps can leave covariance matching without a single window of consecutive fixes: its
  // estimate would be the initial guess, which must not be written as a result.
  if (L.missing_fixes > 0 && e.samples == 0 && filter->name() != "fixed")
    throw io::InputError(o.fixes, L.first_gap_line,
                         fmt::format("with {} of the {} epochs of the fixes' grid missing, "
                                     "filter.estimator = \"{}\" formed no sample (covariance "
                                     "matching needs runs of consecutive fixes; \"ml\" uses "
                                     "every fix)",
                                     L.missing_fixes, L.epochs, filter->name()));
  nlohmann::json j;
  j["format"] = io::kEstimateFormat;
  j["estimator"] = std::string(filter->name());
  j["samples"] = e.samples;
  j["S_v"] = {e.theta(0), e.theta(1)};
  j["S_v_latest"] = {e.theta_latest(0), e.theta_latest(1)};
  j["admissible"] = e.admissible;
  j["inadmissible_steps"] = e.inadmissible_steps;
  // An estimator that estimates R too ("vb") reports its last estimate, rows of the 4x4 fix
  // covariance (r_x, v_x, r_y, v_y).
  if (e.R.size() > 0) j["R_estimate"] = io::matrix_to_json(e.R);
  // The estimate's standard error and 95% interval (normal asymptotics) from the estimator's
  // theory at the estimate, on the model it works on (lifted for a fix every k > 1 IMU rows),
  // and the Cramer-Rao bound at this record length.
  // (The updates, innovations.csv's rows; the bound counts the fixes the filter used.)
  const auto measurements = static_cast<double>(L.fixes - 1);
  const auto unc = detail::estimate_uncertainty(
      filter->estimator_model(), filter->name(), e.theta, static_cast<double>(e.samples),
      measurements - static_cast<double>(edited_t.size()));
  const auto vec = [](const std::optional<VectorX>& v) {
    return v ? nlohmann::json(std::vector<double>(v->begin(), v->end())) : nlohmann::json();
  };
  j["S_v_sd"] = vec(unc.sd);
  j["S_v_ci95"] = nlohmann::json();
  if (unc.sd) {
    j["S_v_ci95"] = nlohmann::json::array();
    for (int i = 0; i < 2; ++i)
      j["S_v_ci95"].push_back({e.theta(i) - kZ95 * (*unc.sd)(i), e.theta(i) + kZ95 * (*unc.sd)(i)});
  }
  j["S_v_crb_sd"] = vec(unc.crb_sd);
  j["halves"] = halves;
  if (!unc.note.empty()) j["uncertainty_note"] = unc.note;
  j["measurements"] = measurements;
  // Data editing: the grid's epochs without a fix, and the fixes the gate edited (listed in
  // innovations.csv's `edited` column too).
  j["missing_fixes"] = L.missing_fixes;
  j["gate"] = o.gate ? nlohmann::json{{"probability", *o.gate}, {"threshold", fo.gate_threshold}}
                     : nlohmann::json();
  j["edited_fixes"] = edited_t.size();
  j["edited_t"] = edited_t;
  j["dt"] = L.dt;
  j["measure_every"] = L.measure_every;
  j["steps"] = L.steps;
  j["imu"] = o.imu;
  j["fixes"] = o.fixes;
  j["imu_sha256"] = L.imu_sha256;
  j["fixes_sha256"] = L.fixes_sha256;
  j["t0"] = L.t0;
  j["duration"] = L.dt * static_cast<double>(L.steps);
  j["measurement_names"] = fix_components;
  // The records of the data files: `cmkf verify` and `cmkf report` check them before reading.
  j["files"] = io::file_records_json({hist.record(), innov.record()});
  j["config"] = to_json(s);
  const VectorX x = filter->state();
  const MatrixX P = filter->covariance();
  std::vector<double> xs(6), sd(6);
  for (int i = 0; i < 6; ++i) {
    xs[static_cast<std::size_t>(i)] = x(i);
    sd[static_cast<std::size_t>(i)] = std::sqrt(P(i, i));
  }
  j["final_state"] = xs;
  j["final_sd"] = sd;
  const std::string estimate_text = j.dump(2) + "\n";
  // The execution's record, tied to estimate.json's bytes (`cmkf verify` checks the tie).
  const nlohmann::json run = {{"format", io::kEstimateRunFormat},
                              {"host", detail::host_name()},
                              {"start_time", start_time},
                              {"end_time", detail::utc_now()},
                              {"command", detail::shell_join(o.command)},
                              {"estimate_json_sha256", io::sha256_hex(estimate_text)}};
  out.open(std::string(io::files::kEstimateJson)) << estimate_text;
  out.open(std::string(io::files::kRunJson)) << run.dump(2) << "\n";
  // Evidence and a report of earlier data in this folder judged other data.
  io::supersede_judgement(out, true);
  out.commit();
  io::CommandSummary summary;
  summary.notes = s.notes;
  summary.message = fmt::format(
      "estimator {}: S_v = [{:.10e}, {:.10e}] m^2/s^3 from {} samples ({} inadmissible)\n",
      j["estimator"].get<std::string>(), e.theta(0), e.theta(1), e.samples, e.inadmissible_steps);
  if (unc.sd)
    summary.message +=
        fmt::format("  standard error [{:.3e}, {:.3e}] m^2/s^3 (Cramer-Rao bound {})\n",
                    (*unc.sd)(0), (*unc.sd)(1),
                    unc.crb_sd ? fmt::format("[{:.3e}, {:.3e}]", (*unc.crb_sd)(0), (*unc.crb_sd)(1))
                               : std::string("none"));
  return summary;
}

}  // namespace cmkf::mc
