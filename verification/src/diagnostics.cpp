#include "diagnostics.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "checks.hpp"
#include "cmkf/constants.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/verification/statistics.hpp"
#include "sample_moments.hpp"

namespace cmkf::verification {

namespace {
// Length of the consistency-onset windows, s (rounded to whole blocks).
constexpr double kOnsetWindow = 600.0;

std::vector<double> defined(std::vector<double> v) {
  std::erase_if(v, [](double x) { return !std::isfinite(x); });
  return v;
}
}  // namespace

void add_estimates(io::Evidence& ev, const CampaignData& d, const Prediction& pred) {
  const io::CampaignInfo& c = d.info;
  ev.checkpoints = d.checkpoints;
  ev.parameters = c.layout.parameters;
  // A filter that estimates no parameter (a user's filter with its noise fixed: not adaptive,
  // and not the built-in "fixed", which records theta0) leaves the theta columns empty by
  // design; that is not missing data, and there is no estimate to report.
  const bool recorded = c.adaptive || c.estimator == "fixed";
  for (int i = 0; i < c.layout.p(); ++i) {
    const std::string& name = c.layout.parameters[static_cast<std::size_t>(i)];
    const double truth = c.truth.theta[i];
    if (!recorded) {
      ev.theta_true.push_back(truth);
      for (auto* v : {&ev.theta_final_mean, &ev.theta_final_std, &ev.theta_predicted_std,
                      &ev.theta_crb_std})
        v->push_back(kNaN);
      continue;
    }
    io::ParameterConvergence conv;
    conv.parameter = name;
    for (double t : d.checkpoints) {
      // The summaries are over the runs whose estimate is defined; the runs lost to divergence
      // are counted beside them (docs/math.md, "Divergent runs").
      const auto v = defined(run_column(d, io::col::theta_raw_at(name, t)));
      const auto f = defined(run_column(d, io::col::theta_at(name, t)));
      if (v.empty() || f.empty()) {
        for (auto* x : {&conv.rms_error, &conv.predicted_sd, &conv.mean, &conv.mc_sd, &conv.crb_sd,
                        &conv.efficiency})
          x->push_back(kNaN);
        conv.exceedance.push_back({t, kExceedanceEpsilon * std::abs(truth), kNaN, kNaN, kNaN});
        continue;
      }
      double s = 0.0;
      for (double e : v) s += (e - truth) * (e - truth);
      conv.rms_error.push_back(std::sqrt(s / static_cast<double>(v.size())));
      const double predicted = c.adaptive ? predicted_sd(pred, t, i).value_or(kNaN) : kNaN;
      conv.predicted_sd.push_back(predicted);
      const double mean = detail::sample_mean(v);
      double var = detail::sample_variance(v, mean);
      // An estimate that is the same in every run ("fixed") has no spread: the rounding of
      // the two-pass sum would otherwise leave ~1e-21.
      if (std::all_of(v.begin(), v.end(), [&](double e) { return e == v.front(); })) var = 0.0;
      const double crb = crb_sd(pred, t, i).value_or(kNaN);
      conv.mean.push_back(mean);
      conv.mc_sd.push_back(std::sqrt(var));
      conv.crb_sd.push_back(crb);
      // CRB variance / observed variance; undefined for an estimator that does not move.
      conv.efficiency.push_back(c.adaptive && var > 0.0 ? crb * crb / var : kNaN);
      const double eps = kExceedanceEpsilon * std::abs(truth);
      std::int64_t x = 0;
      for (double e : f) x += std::abs(e - truth) > eps ? 1 : 0;
      const Interval iv = clopper_pearson(x, static_cast<std::int64_t>(f.size()), 0.95);
      conv.exceedance.push_back({t, eps, iv.estimate, iv.lower, iv.upper});
    }
    ev.theta_true.push_back(truth);
    ev.theta_final_mean.push_back(conv.mean.empty() ? kNaN : conv.mean.back());
    ev.theta_final_std.push_back(conv.mc_sd.empty() ? kNaN : conv.mc_sd.back());
    ev.theta_predicted_std.push_back(conv.predicted_sd.empty() ? kNaN : conv.predicted_sd.back());
    ev.theta_crb_std.push_back(conv.crb_sd.empty() ? kNaN : conv.crb_sd.back());
    ev.convergence.push_back(std::move(conv));
  }
}

// When the filter becomes consistent: the NEES (n dof) and NIS (m dof) per-run window averages
// (independent across runs, so window_average_test is valid however correlated the steps are)
// over consecutive windows of kOnsetWindow s, each tested at alpha_family / (2 W) (Bonferroni
// over the W windows and both statistics). consistent_from is the start of the first window from
// which every later window passes. A diagnostic for the estimator comparison, not a
// requirement: the verdict uses the requirements' own windows (docs/math.md, "Consistency
// onset").
io::ConsistencyOnset consistency_onset(const CampaignData& d, double alpha_family) {
  io::ConsistencyOnset on;
  const io::CsvTable& blocks = d.blocks;
  // Windows are whole numbers of blocks (blocks.csv has no finer resolution): the block length
  // is that of the first block.
  if (blocks.rows.empty()) throw io::InputError(blocks.path, 0, "no blocks");
  const double block =
      blocks.rows[0][io::column(blocks, "t_end")] - blocks.rows[0][io::column(blocks, "t_start")];
  if (!(block > 0.0)) throw io::InputError(blocks.path, blocks.lines[0], "block of zero length");
  const double len = std::max(1.0, std::round(kOnsetWindow / block)) * block;
  on.window_length = len;
  const auto W = static_cast<int>(std::floor(d.info.duration / len + 1e-9));
  if (W < 1) {
    on.note = fmt::format("the campaign is shorter than one {:g} s window", len);
    return on;
  }
  on.alpha_each = alpha_family / (2.0 * W);
  const int n = d.info.layout.n(), m = d.info.layout.m();
  for (int w = 0; w < W; ++w) {
    io::ConsistencyOnset::Window cw;
    cw.t_start = w * len;
    cw.t_end = (w + 1) * len;
    const auto nees = window_averages(d, "nees_avg", cw.t_start, cw.t_end);
    const auto nis = window_averages(d, "nis_avg", cw.t_start, cw.t_end);
    // A window in which a run has diverged is not consistent (docs/math.md, "Divergent runs").
    const auto test = [&](const std::vector<double>& v, int dof) {
      if (std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); }))
        return window_average_test(v, dof, on.alpha_each);
      TestResult t;
      t.p_value = 0.0;
      return t;
    };
    const TestResult a = test(nees, n);
    const TestResult b = test(nis, m);
    cw.nees = a.statistic;
    cw.nees_p = a.p_value;
    cw.nis = b.statistic;
    cw.nis_p = b.p_value;
    cw.passed = a.passed && b.passed;
    on.windows.push_back(cw);
  }
  for (int w = W - 1; w >= 0 && on.windows[static_cast<std::size_t>(w)].passed; --w)
    on.consistent_from = on.windows[static_cast<std::size_t>(w)].t_start;
  on.note = on.consistent_from
                ? fmt::format("NEES and NIS pass in every {:g} s window from {:g} s on", len,
                              *on.consistent_from)
                : fmt::format(
                      "NEES or NIS fail in the last {:g} s window: not consistent "
                      "within the campaign",
                      len);
  return on;
}

}  // namespace cmkf::verification
