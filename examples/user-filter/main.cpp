// verify_my_filter MODEL.toml OUT [--r-scale S] [--runs N]
//
// Runs a Monte Carlo campaign of the model file's truth against the user's square-root filter
// (square_root_filter.hpp), then `cmkf verify` and `cmkf report` on the result. With
// --r-scale 2 the filter believes the measurement noise is twice what it is: the verdict must
// fail. Exit code: the verdict (0 pass, 1 fail), 2 for bad input.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <memory>
#include <string>

#include "cmkf/format/input_error.hpp"
#include "cmkf/montecarlo/campaign.hpp"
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

    cmkf::verification::VerifyCommandOptions v;
    v.dir = out;
    const cmkf::verification::VerifySummary verdict = cmkf::verification::run_verify(v);
    std::fputs(verdict.message.c_str(), stdout);  // the verdict and each rejected test
    cmkf::reports::ReportCommandOptions r;
    r.dir = out;
    (void)cmkf::reports::run_report(r);
    return verdict.pass ? 0 : 1;
  } catch (const cmkf::io::InputError& e) {
    std::fprintf(stderr, "verify_my_filter: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "verify_my_filter: internal error: %s\n", e.what());
    return 3;
  }
}
