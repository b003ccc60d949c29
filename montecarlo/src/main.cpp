// cmkf: command-line front end. Bad input of any kind ends with one line
// `cmkf: error: FILE:LINE: what is wrong` on stderr and exit code 2.
#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include <toml++/toml.h>
#include <cstdio>

#include "cmkf/error.hpp"
#include "cmkf/montecarlo/commands.hpp"
#include "cmkf/montecarlo/input_error.hpp"
#include "cmkf/montecarlo/scenario.hpp"

namespace {

int report(const std::string& located) {
  std::fprintf(stderr, "cmkf: error: %s\n", located.c_str());
  return cmkf::mc::kExitInputError;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "cmkf: verification and validation suite for adaptive navigation filters "
      "(Covariance Matching Kalman Filter, accelerometer calibration)"};
  app.require_subcommand(1);

  cmkf::mc::SimulateOptions sim;
  auto* s = app.add_subcommand("simulate", "Simulate the seed scenario's truth, IMU and fixes");
  s->add_option("--scenario", sim.scenario, "\"seed\" (built-in) or a scenario TOML file")
      ->capture_default_str();
  s->add_option("--set", sim.sets,
                "Override a key: KEY=VALUE with a TOML value, e.g. "
                "--set truth.S_v=[2e-6,1e-6]");
  s->add_option("--seed", sim.seed, "Random seed (recorded in the outputs)")->required();
  s->add_option("--run", sim.run, "Run index within the seed's campaign")->capture_default_str();
  s->add_option("--duration", sim.duration, "Duration in s (overrides the scenario's duration)");
  s->add_option("--out", sim.out,
                "Output directory (imu.csv, fixes.csv, truth.csv, "
                "simulation.json)")
      ->required();

  cmkf::mc::EstimateOptions est;
  auto* e = app.add_subcommand("estimate", "Run the CMKF over recorded IMU and fix files");
  e->add_option("--imu", est.imu, "IMU file: t,dv_x,dv_y")->required();
  e->add_option("--fixes", est.fixes, "Fix file: t,r_x,v_x,r_y,v_y")->required();
  e->add_option("--config", est.config, "\"seed\" (built-in) or a TOML file with [filter] keys")
      ->capture_default_str();
  e->add_option("--set", est.sets, "Override a key: KEY=VALUE with a TOML value");
  e->add_option("--out", est.out, "Output directory (estimate.json, history.csv)")->required();
  e->add_flag("--quiet", est.quiet, "Print nothing on success");

  auto* show = app.add_subcommand("show-scenario", "Print the built-in seed scenario (TOML)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& h) {
    return app.exit(h);
  } catch (const CLI::CallForAllHelp& h) {
    return app.exit(h);
  } catch (const CLI::ParseError& p) {
    return report(fmt::format("<command line>:0: {}", p.what()));
  }
  try {
    if (s->parsed()) return cmkf::mc::run_simulate(sim);
    if (e->parsed()) return cmkf::mc::run_estimate(est);
    if (show->parsed()) {
      std::fputs(cmkf::mc::seed_scenario_toml().c_str(), stdout);
      return 0;
    }
  } catch (const cmkf::mc::InputError& err) {
    return report(err.what());
  } catch (const cmkf::Error& err) {
    // Model-level refusals (validated parameters that still make no usable model).
    return report(fmt::format("<configuration>:0: {}", err.what()));
  } catch (const std::exception& err) {
    std::fprintf(stderr, "cmkf: internal error: %s\n", err.what());
    return 3;
  }
  return 0;
}
