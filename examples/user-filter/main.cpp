// verify_my_filter MODEL.toml OUT [--r-scale S] [--runs N]
//
// Runs a Monte Carlo campaign of the model file's truth against the user's square-root filter
// (square_root_filter.hpp), then `cmkf verify` and `cmkf report` on the result (OUT); then the
// same filter on a recording of the model (OUT/recording: what `cmkf simulate --scenario MODEL`
// writes, as a flight recording would be) through the library's estimate call, verified and
// reported too (OUT/recording-estimate). With --r-scale 2 the filter believes the measurement
// noise is twice what it is: both verdicts must fail. Exit code: 0 both pass, 1 one fails, 2
// for bad input.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <memory>
#include <string>

#include "cmkf/format/input_error.hpp"
#include "cmkf/montecarlo/campaign.hpp"
#include "cmkf/montecarlo/commands.hpp"
#include "cmkf/montecarlo/model_spec.hpp"
#include "cmkf/montecarlo/scenario.hpp"
#include "cmkf/reports/report.hpp"
#include "cmkf/verification/evidence.hpp"
#include "square_root_filter.hpp"

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: verify_my_filter MODEL.toml OUT [--r-scale S] [--runs N]\n");
    return 2;
  }
  const std::string model_file = argv[1], out = argv[2];
  double r_scale = 1.0;
  std::int64_t runs = 50;
  for (int i = 3; i + 1 < argc; i += 2) {
    const std::string key = argv[i];
    if (key == "--r-scale") r_scale = std::atof(argv[i + 1]);
    else if (key == "--runs") runs = std::atoll(argv[i + 1]);
  }
  try {
    const cmkf::mc::Scenario scenario = cmkf::mc::load_scenario(model_file);
    if (!scenario.model) throw cmkf::io::InputError(model_file, 0, "not a model file");
    const cmkf::mc::ModelSpec& spec = *scenario.model;
    // The user's filter knows the model (the filter side of the file) and the noise values it
    // was tuned with: here the true parameters, Q = Q0 + sum theta_i Phi_i.
    example::LinearModel m{spec.filter.F, spec.filter.B, spec.filter.H, spec.filter.Q0,
                           r_scale * spec.filter.R};
    for (std::size_t i = 0; i < spec.filter.Phi.size(); ++i)
      m.Q += spec.truth.theta[static_cast<Eigen::Index>(i)] * spec.filter.Phi[i];

    cmkf::mc::CampaignOptions c;
    c.scenario = model_file;
    c.runs = runs;
    c.seed = 11;
    c.out = out;
    c.filter_name = "square_root";
    c.filter_factory = [m] { return std::make_unique<example::SquareRootFilter>(m); };
    c.command = {argv, argv + argc};
    if (cmkf::mc::run_campaign(c).outcome != cmkf::io::Outcome::Done) return 130;  // stopped

    const auto verify_and_report = [](const std::string& dir) {
      cmkf::verification::VerifyCommandOptions v;
      v.dir = dir;
      const cmkf::verification::VerifySummary verdict = cmkf::verification::run_verify(v);
      std::fputs(verdict.message.c_str(), stdout);  // the verdict and each rejected test
      cmkf::reports::ReportCommandOptions r;
      r.dir = dir;
      (void)cmkf::reports::run_report(r);
      return verdict.pass;
    };
    const bool campaign_passes = verify_and_report(out);

    // A recording of the model (measurements.csv; inputs.csv for a model with inputs), and the
    // same filter run over it as `cmkf estimate --scenario MODEL.toml` runs the built-in one.
    cmkf::mc::SimulateOptions sim;
    sim.scenario = model_file;
    sim.seed = 12;
    sim.out = out + "/recording";
    (void)cmkf::mc::run_simulate(sim);
    cmkf::mc::EstimateOptions est;
    est.config = model_file;
    est.measurements = sim.out + "/measurements.csv";
    if (!spec.inputs.empty()) est.inputs = sim.out + "/inputs.csv";
    est.out = out + "/recording-estimate";
    est.filter_name = "square_root";
    est.filter_factory = c.filter_factory;
    est.command = {argv, argv + argc};
    (void)cmkf::mc::run_estimate(est);
    const bool recording_passes = verify_and_report(est.out);
    return campaign_passes && recording_passes ? 0 : 1;
  } catch (const cmkf::io::InputError& e) {
    std::fprintf(stderr, "verify_my_filter: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "verify_my_filter: internal error: %s\n", e.what());
    return 3;
  }
}
