// cmkf: command-line front end. Bad input of any kind ends with one line
// `cmkf: error: FILE:LINE: what is wrong` on stderr and exit code 2.
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <CLI/CLI.hpp>

#include <toml++/toml.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <vector>

#include "cmkf/error.hpp"
#include "cmkf/format/campaign_format.hpp"
#include "cmkf/format/estimate_format.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/format/json_file.hpp"
#include "cmkf/format/output_dir.hpp"
#include "cmkf/montecarlo/campaign.hpp"
#include "cmkf/montecarlo/commands.hpp"
#include "cmkf/montecarlo/recorded_data.hpp"
#include "cmkf/montecarlo/scenario.hpp"
#include "cmkf/reports/allan.hpp"
#include "cmkf/reports/comparison.hpp"
#include "cmkf/reports/report.hpp"
#include "cmkf/verification/evidence.hpp"
#include "cmkf/verification/junit.hpp"
#include "cmkf/verification/plan.hpp"
#include "cmkf/verification/power.hpp"
#include "options.hpp"
#include "output.hpp"
#include "process.hpp"
#include "version.hpp"
#ifdef CMKF_HAVE_MPI
#include "cmkf/montecarlo/mpi_session.hpp"
#endif

using cmkf::cli::add_out_option;
using cmkf::cli::add_requirements_option;
using cmkf::cli::add_scenario_options;
using cmkf::cli::finish;
using cmkf::cli::interrupted;
using cmkf::cli::kMaxSeed;
using cmkf::cli::print_notes;
using cmkf::cli::report;
using cmkf::cli::whole_number_in;

int main(int argc, char** argv) {
  cmkf::cli::tune_allocator();
  cmkf::cli::hold_stop_signals();
#ifdef CMKF_HAVE_MPI
  std::unique_ptr<cmkf::mc::MpiSession> mpi;
  if (cmkf::mc::launched_by_mpi()) {
    mpi = std::make_unique<cmkf::mc::MpiSession>(argc, argv);
    cmkf::cli::set_reporting_rank(mpi->transport().rank());
  }
#else
  if (const char* n = std::getenv("OMPI_COMM_WORLD_SIZE"); n != nullptr && std::atoi(n) > 1) {
    if (std::getenv("OMPI_COMM_WORLD_RANK") == nullptr ||
        std::atoi(std::getenv("OMPI_COMM_WORLD_RANK")) == 0)
      std::fprintf(stderr,
                   "cmkf: error: <command line>:0: started by mpirun, but this cmkf was built "
                   "without MPI (configure with -DCMKF_WITH_MPI=ON)\n");
    return cmkf::io::kExitInputError;
  }
#endif
  const std::vector<std::string> command(argv, argv + argc);
  CLI::App app{
      "cmkf: verification and validation suite for adaptive navigation filters "
      "(Covariance Matching Kalman Filter, accelerometer calibration)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", cmkf::cli::version_line(),
                       "Print the version and the commit it was built from");

  cmkf::cli::QuietFlags quiet;
  cmkf::mc::SimulateOptions sim;
  auto* s = app.add_subcommand(
      "simulate", "Simulate a recording: the seed scenario's or a model file's truth and data");
  add_scenario_options(s, sim.scenario, sim.sets);
  s->add_option("--seed", sim.seed, "Random seed (recorded in the outputs)")
      ->required()
      ->check(whole_number_in(0, kMaxSeed));
  s->add_option("--run", sim.run, "Run index within the seed's campaign")
      ->capture_default_str()
      ->check(whole_number_in(0, cmkf::mc::kMaxCampaignRuns - 1));
  s->add_option("--duration", sim.duration, "Duration in s (overrides the scenario's duration)");
  s->add_option("--fix-every", sim.fix_every,
                "Write a fix every K IMU rows (a multi-rate recording: e.g. --set dt=0.01 "
                "--fix-every 10 for a 100 Hz IMU with 10 Hz fixes)")
      ->capture_default_str()
      ->check(whole_number_in(1, 1000000));
  s->add_option("--drop-fixes", sim.drop_fixes,
                "Leave each fix but the first and last out with probability P (dropouts; "
                "0 <= P < 1)")
      ->capture_default_str();
  s->add_option("--drop", sim.drop,
                "A model file: leave each measured cell but the first and last row's empty with "
                "probability P (partial measurements; 0 <= P < 1)")
      ->capture_default_str();
  s->add_option("--out", sim.out,
                "Output directory (imu.csv, fixes.csv, truth.csv, simulation.json; a model "
                "file: measurements.csv, inputs.csv, truth.csv, simulation.json)")
      ->required();

  cmkf::mc::EstimateOptions est;
  auto* e = app.add_subcommand(
      "estimate", "Run the filter over a recording (the seed's IMU and fixes, or a model file's)");
  e->add_option("--imu", est.imu, "The seed recording's IMU file: t,dv_x,dv_y");
  e->add_option("--fixes", est.fixes, "The seed recording's fix file: t,r_x,v_x,r_y,v_y");
  e->add_option("--config,--scenario", est.config,
                "\"seed\" (built-in), a TOML file with [filter] keys, or a model file")
      ->capture_default_str();
  e->add_option("--measurements", est.measurements,
                "A model file's recording: t,<measurements> (an empty cell: not measured)");
  e->add_option("--inputs", est.inputs, "Its inputs: t,<inputs>, one row per base step");
  e->add_option("--set", est.sets, "Override a key: KEY=VALUE with a TOML value");
  e->add_option("--out", est.out, "Output directory (estimate.json, history.csv)")->required();
  e->add_option("--gate", est.gate,
                "Innovation gate: edit a fix whose NIS exceeds the chi-square quantile 1 - P "
                "(0 < P < 1; default: no gate)");
  quiet.add(e, "Print nothing on success");

  auto* show = app.add_subcommand("show-scenario", "Print the built-in seed scenario (TOML)");

  cmkf::mc::CampaignOptions camp;
  std::int64_t camp_runs = 0;
  std::uint64_t camp_seed = 0;
  auto* c = app.add_subcommand(
      "campaign",
      "Monte Carlo campaign: many runs of the scenario, reduced into ensemble.csv, runs.csv, "
      "blocks.csv, raw/run_NNNN.csv and campaign.json");
  add_scenario_options(c, camp.scenario, camp.sets);
  auto* c_runs =
      c->add_option("--runs", camp_runs, "Number of runs (campaign.runs)")
          ->check(whole_number_in(cmkf::mc::kMinCampaignRuns, cmkf::mc::kMaxCampaignRuns));
  auto* c_seed = c->add_option("--seed", camp_seed, "Campaign seed (campaign.seed)")
                     ->check(whole_number_in(0, kMaxSeed));
  camp.threads = cmkf::cli::default_threads();
  c->add_option("--threads", camp.threads,
                "Worker threads (default: this process's CPUs, shared among the MPI ranks on "
                "the node; results do not depend on it)")
      ->capture_default_str();
  c->add_option("--shard", camp.shard,
                "Compute shard K of M (0-based, K/M) and keep its checkpoints for `cmkf merge`");
  c->add_flag("--resume", camp.resume,
              "Continue the campaign in --out from its checkpoints (or start it)");
  quiet.add(c, "No progress line and no summary");
  add_out_option(c, camp.out);
  bool camp_no_verify = false, camp_no_report = false;
  c->add_flag("--no-verify", camp_no_verify,
              "Do not run `cmkf verify` (and the report) on the finished campaign");
  c->add_flag("--no-report", camp_no_report, "Do not write the auditor report");
  std::string camp_junit;
  c->add_option("--junit", camp_junit,
                "Also write the verdict's checks as JUnit XML to FILE, outside --out (a suite "
                "per requirement, and per estimator for a list of estimators)");

  cmkf::mc::MergeOptions mrg;
  auto* m = app.add_subcommand("merge", "Merge shard directories into one campaign's outputs");
  m->add_option("dirs", mrg.inputs, "Shard directories (campaigns run with --shard)")->required();
  add_out_option(m, mrg.out);
  m->add_flag("--resume", mrg.resume,
              "Complete an interrupted merge into --out (or start it; a complete one is left)");
  quiet.add(m, "Print nothing on success");

  cmkf::verification::VerifyCommandOptions ver;
  double ver_alpha = 0.0;
  auto* v = app.add_subcommand(
      "verify",
      "Evaluate the requirements on a campaign directory, or on a recording's estimate "
      "directory (the checks that need no truth), and write DIR/evidence.json (exit 0 pass, "
      "1 fail, 2 error)");
  v->add_option("dir", ver.dir, "Campaign directory, or `cmkf estimate`'s output directory")
      ->required();
  add_requirements_option(v, ver.verify.requirements);
  auto* v_alpha = v->add_option("--alpha", ver_alpha,
                                "Family-wise false-alarm probability (default: the file's "
                                "alpha_family, 0.01)");
  v->add_option("--junit", ver.junit,
                "Also write the checks as JUnit XML to FILE, outside DIR (a suite per "
                "requirement, a test case per check)");
  quiet.add(v, "Print nothing");

  cmkf::reports::CompareCommandOptions cmp;
  auto* cp = app.add_subcommand(
      "compare",
      "Compare paired campaigns of different S_v estimators against the Cramer-Rao bound "
      "(comparison.json, .csv, .md, .html, figures/compare_*.svg)");
  cp->add_option("DIR", cmp.dirs, "Campaign directories (with evidence.json), same seed")
      ->required();
  add_out_option(cp, cmp.out);
  quiet.add(cp, "Print nothing on success");

  cmkf::verification::PlanCommandOptions pln;
  std::string pln_scenario = "seed";
  std::vector<std::string> pln_sets;
  double pln_alpha = 0.0;
  std::int64_t pln_runs = 0;
  auto* pl = app.add_subcommand(
      "plan",
      "Predict from the model, before any run, the detection probability of the configured "
      "filter's noise mismatch and the campaign size for a given power (plan.json, plan.md)");
  add_scenario_options(pl, pln_scenario, pln_sets);
  pl->add_option("--power", pln.plan.power, "Detection probability to size the campaign for")
      ->capture_default_str();
  auto* pl_alpha = pl->add_option("--alpha", pln_alpha,
                                  "Family-wise false-alarm probability (default: the "
                                  "requirements' alpha_family, 0.01)");
  auto* pl_runs =
      pl->add_option("--runs", pln_runs,
                     "Also predict the detection at this size (default: campaign.runs)")
          ->check(whole_number_in(cmkf::mc::kMinCampaignRuns, cmkf::mc::kMaxCampaignRuns));
  add_requirements_option(pl, pln.plan.requirements);
  add_out_option(pl, pln.out);
  quiet.add(pl, "Print nothing on success");

  cmkf::reports::AllanCommandOptions aln;
  auto* al = app.add_subcommand(
      "allan",
      "Overlapping Allan deviation of an IMU recording's axes, its VRW coefficient N (N^2 "
      "comparable with S_v) and bias instability (allan.json, allan.csv, allan.svg)");
  al->add_option("--imu", aln.imu, "IMU file: t,dv_x,dv_y")->required();
  al->add_option("--tau", aln.taus,
                 "Also at this averaging time (s, a whole multiple of dt); beside the octaves");
  al->add_option("--confidence", aln.confidence, "Confidence of the intervals")
      ->capture_default_str();
  add_out_option(al, aln.out);
  quiet.add(al, "Print nothing on success");

  cmkf::verification::PowerSummaryCommandOptions pws;
  auto* pw = app.add_subcommand("power-summary",
                                "Summarise a power study's results.csv into power.json and "
                                "power.csv (rates with Clopper-Pearson intervals)");
  pw->add_option("results", pws.results, "results.csv written by ci/power-study")->required();
  add_out_option(pw, pws.out);
  pw->add_option("--alpha", pws.alpha_family, "The verdicts' family-wise alpha")
      ->capture_default_str();

  cmkf::reports::ReportCommandOptions rep;
  auto* r = app.add_subcommand("report",
                               "Write the auditor report of a campaign directory "
                               "(report.html, report.md, figures/, manifest.sha256)");
  r->add_option("DIR", rep.dir, "Campaign directory (with evidence.json)")->required();
  r->add_flag("--pdf", rep.pdf, "Also print report.pdf with headless Chromium");
  quiet.add(r, "Print nothing on success");

  // An empty value (`--out ''`, `--duration ''`) is refused for every option that takes one:
  // CLI11 would pass the empty string on, or keep the default without a word.
  const CLI::Validator non_empty(
      [](std::string& value) {
        return value.empty() ? std::string("an empty value") : std::string();
      },
      "NON-EMPTY");
  for (CLI::App* sub : app.get_subcommands({}))
    for (CLI::Option* opt : sub->get_options())
      if (opt->get_type_size() != 0) opt->check(non_empty);
  // CLI11 reads an unknown first word as a missing subcommand: name it and the known ones.
  if (argc > 1 && argv[1][0] != '-') {
    std::vector<std::string> known;
    for (const CLI::App* sub : app.get_subcommands({})) known.push_back(sub->get_name());
    if (std::find(known.begin(), known.end(), argv[1]) == known.end())
      return report(fmt::format("<command line>:0: unknown command \"{}\" (the commands: {})",
                                argv[1], fmt::join(known, ", ")));
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& h) {
    return app.exit(h);
  } catch (const CLI::CallForAllHelp& h) {
    return app.exit(h);
  } catch (const CLI::CallForVersion& h) {
    return app.exit(h);
  } catch (const CLI::ParseError& p) {
    return report(fmt::format("<command line>:0: {}", p.what()));
  }
  try {
#ifdef CMKF_HAVE_MPI
    const bool under_mpi = mpi != nullptr;
#else
    const bool under_mpi = false;
#endif
    if (!under_mpi)
      cmkf::cli::stop_cleanly_on_signal();
    else if (!c->parsed())
      cmkf::cli::release_stop_signals();
    if (s->parsed()) return finish(cmkf::mc::run_simulate(sim), false, "simulate");
    if (e->parsed()) {
      est.command = command;
      return finish(cmkf::mc::run_estimate(est), quiet("estimate"), "estimate");
    }
    if (show->parsed()) {
      std::fputs(cmkf::mc::seed_scenario_toml().c_str(), stdout);
      return 0;
    }
    if (c->parsed()) {
      if (c_runs->count() > 0) camp.runs = camp_runs;
      if (c_seed->count() > 0) camp.seed = camp_seed;
      camp.command = command;
      if (::isatty(STDERR_FILENO) == 1 && !quiet("campaign"))
        camp.progress = cmkf::cli::draw_progress;
#ifdef CMKF_HAVE_MPI
      if (mpi) camp.transport = &mpi->transport();
#endif
      if (camp.transport == nullptr) {
        camp.stop = &interrupted();
      } else {
        cmkf::cli::release_stop_signals();  // under MPI the launcher's signals end every rank
      }
      // One campaign, then (unless told otherwise) its verdict, JUnit file and report.
      const auto one = [&](const cmkf::mc::CampaignOptions& o, const std::string& junit) {
        const int rc = finish(cmkf::mc::run_campaign(o), quiet("campaign"), "campaign");
        const bool root_rank = o.transport == nullptr || o.transport->rank() == 0;
        if (rc != 0 || camp_no_verify || !o.shard.empty() || !root_rank) return rc;
        // A stop after the campaign's outputs were put in place: they are complete, and what
        // would follow them is not begun (verify or report it later).
        const auto stopped = [&](const char* what) {
          std::fprintf(stderr, "cmkf: interrupted: the campaign in %s is complete; %s\n",
                       o.out.c_str(), what);
          return cmkf::io::kExitStopped;
        };
        if (interrupted().load()) return stopped("`cmkf verify` was not run on it");
        // A whole campaign ends with its verdict (exit 0 pass, 1 fail).
        cmkf::verification::VerifyCommandOptions after;
        after.dir = o.out;
        after.junit = junit;
        const int verdict =
            finish(cmkf::verification::run_verify(after), quiet("campaign"), "verify");
        if (!camp_no_report && interrupted().load())
          return stopped("its verdict is in evidence.json; `cmkf report` was not run on it");
        if (!camp_no_report) {
          cmkf::reports::ReportCommandOptions ro;
          ro.dir = o.out;
          const int rrc = finish(cmkf::reports::run_report(ro), quiet("campaign"), "report");
          if (rrc != 0) return rrc;
        }
        return verdict;
      };
      const cmkf::mc::Scenario configured = cmkf::mc::load_scenario(camp.scenario, camp.sets);
      const auto& estimators = configured.filter.estimators;
      // The JUnit file holds the verdict: refused, before any run, where there is none or it
      // cannot be written.
      if (!camp_junit.empty()) {
        if (camp_no_verify || !camp.shard.empty())
          throw cmkf::io::InputError(
              "<command line>", 0,
              "--junit writes the verdict's checks; a campaign run with --no-verify or --shard "
              "has no verdict");
        cmkf::verification::check_junit_path(camp_junit, camp.out);
      }
      if (estimators.size() == 1) return one(camp, camp_junit);
      // A list of estimators: a paired comparison. Each estimator runs the same campaign (same
      // seed, so the same truth, IMU and fixes in every run) into OUT/<estimator>; the
      // comparison of their evidence goes into OUT.
      if (!camp.shard.empty() || camp.transport != nullptr)
        throw cmkf::io::InputError(
            "<command line>", 0,
            "a list of estimators runs as one campaign per estimator; shard or distribute each "
            "one on its own (--set filter.estimator=\"NAME\")");
      // Each campaign runs under its estimator's current name: the notes on the names as given
      // are printed here, once.
      print_notes(configured.notes, quiet("campaign"));
      int worst = 0;
      std::vector<std::filesystem::path> dirs;
      for (const std::string& name : estimators) {
        cmkf::mc::CampaignOptions o = camp;
        o.sets.push_back(fmt::format("filter.estimator=\"{}\"", name));
        o.out = (std::filesystem::path(camp.out) / name).string();
        if (!quiet("campaign")) fmt::print("estimator \"{}\": campaign in {}\n", name, o.out);
        const int rc = one(o, {});
        if (rc != 0 && rc != 1) return rc;
        worst = std::max(worst, rc);
        dirs.push_back(o.out);
      }
      if (!camp_no_verify) {
        cmkf::reports::CompareCommandOptions co;
        co.out = camp.out;
        for (const auto& d : dirs) co.dirs.push_back(d.string());
        const int crc = finish(cmkf::reports::run_compare(co), quiet("campaign"), "compare");
        if (crc != 0) return crc;
      }
      // One JUnit file for the comparison: a suite per estimator and requirement.
      if (!camp_junit.empty()) {
        std::vector<cmkf::verification::JunitSource> sources;
        for (std::size_t i = 0; i < dirs.size(); ++i)
          sources.push_back(cmkf::verification::junit_source(
              dirs[i],
              cmkf::io::read_evidence(
                  (dirs[i] / std::string(cmkf::io::files::kEvidenceJson)).string()),
              estimators[i]));
        cmkf::verification::write_junit(camp_junit, sources);
        if (!quiet("campaign")) fmt::print("junit: {}\n", camp_junit);
      }
      return worst;
    }
    if (r->parsed()) {
      // A recording's report shows the Allan deviation of the IMU file the estimate was made
      // from, when that file is still where estimate.json says (its hash is checked).
      const std::filesystem::path dir(rep.dir);
      std::error_code ec;
      if (cmkf::io::is_estimate_folder(dir)) {
        const std::string where = (dir / cmkf::io::files::kEstimateJson).string();
        const nlohmann::json recorded = cmkf::io::read_json_file(where);
        const std::string imu =
            recorded.is_object() ? recorded.value("imu", std::string()) : std::string();
        if (!imu.empty() && std::filesystem::is_regular_file(imu, ec)) {
          const cmkf::mc::ImuRecording rec = cmkf::mc::read_imu(imu);
          cmkf::reports::ReportOptions::ImuSamples samples{imu, rec.sha256, rec.dt, {{}, {}}};
          for (const auto& d : rec.dv)
            for (int a = 0; a < 2; ++a) samples.dv[static_cast<std::size_t>(a)].push_back(d(a));
          rep.report.imu = std::move(samples);
        }
      }
      return finish(cmkf::reports::run_report(rep), quiet("report"), "report");
    }
    if (cp->parsed()) return finish(cmkf::reports::run_compare(cmp), quiet("compare"), "compare");
    if (v->parsed()) {
      if (v_alpha->count() > 0) ver.verify.alpha_family = ver_alpha;
      return finish(cmkf::verification::run_verify(ver), quiet("verify"), "verify");
    }
    if (pl->parsed()) {
      const cmkf::mc::Scenario sc = cmkf::mc::load_scenario(pln_scenario, pln_sets);
      print_notes(sc.notes, quiet("plan"));
      pln.campaign = cmkf::mc::planned_campaign(sc);
      nlohmann::json config = cmkf::mc::to_json(sc);
      config["campaign"] = cmkf::mc::campaign_to_json(sc.campaign);
      pln.config = std::make_shared<const nlohmann::json>(std::move(config));
      pln.plan.runs = pl_runs->count() > 0 ? pln_runs : sc.campaign.runs;
      pln.plan.max_runs = cmkf::mc::kMaxCampaignRuns;
      if (pl_alpha->count() > 0) pln.plan.alpha_family = pln_alpha;
      return finish(cmkf::verification::run_plan(pln), quiet("plan"), "plan");
    }
    if (al->parsed()) {
      const cmkf::mc::ImuRecording rec = cmkf::mc::read_imu(aln.imu);
      aln.dt = rec.dt;
      aln.imu_sha256 = rec.sha256;
      aln.axes = {"x", "y"};
      aln.dv.assign(2, {});
      for (const auto& d : rec.dv)
        for (int a = 0; a < 2; ++a) aln.dv[static_cast<std::size_t>(a)].push_back(d(a));
      return finish(cmkf::reports::run_allan(aln), quiet("allan"), "allan");
    }
    if (pw->parsed()) {
      return finish(cmkf::verification::run_power_summary(pws), false, "power-summary");
    }
    if (m->parsed()) {
      mrg.command = command;
      return finish(cmkf::mc::run_merge(mrg), quiet("merge"), "merge");
    }
  } catch (const cmkf::io::InputError& err) {
    return report(err.what());
  } catch (const cmkf::Error& err) {
    // Model-level refusals (validated parameters that still make no usable model).
    return report(fmt::format("<configuration>:0: {}", err.what()));
  } catch (const std::exception& err) {
    std::fprintf(stderr, "cmkf: internal error: %s\n", err.what());
#ifdef CMKF_HAVE_MPI
    if (mpi && mpi->transport().size() > 1) mpi->abort(3);
#endif
    return 3;
  }
  return 0;
}
