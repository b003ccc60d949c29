// Monte Carlo consistency figures: average NEES (n dof) and NIS (m dof) with their chi-square
// regions, the per-state normalised errors, and the block averages the window tests use
// (docs/math.md, "Verification statistics").
#include <fmt/format.h>

#include <cmath>
#include <map>

#include "cmkf/error.hpp"
#include "cmkf/verification/statistics.hpp"
#include "figure_helpers.hpp"
#include "figures.hpp"

namespace cmkf::reports::detail {

namespace {

namespace ids = figure_ids;

struct Statistic {
  const char* id;
  const char* column;
  const char* name;
  const char* what;
  int (io::CampaignLayout::*dof)() const;  // NEES: n states, NIS: m measurement components
};
constexpr std::array<Statistic, 2> kStatistics = {
    {{ids::kNees, fixed_col::kNeesMean, "NEES", "normalised estimation error squared",
      &io::CampaignLayout::n},
     {ids::kNis, fixed_col::kNisMean, "NIS", "normalised innovation squared",
      &io::CampaignLayout::m}}};

}  // namespace

void consistency_figures(const Inputs& in, const FigureSettings& st, FigureSet& out) {
  const auto t = in.ensemble.col(fixed_col::kT);
  const auto runs = in.ensemble.col(fixed_col::kRuns);
  const std::string conf = pct(1.0 - st.alpha);
  const std::string nrun = runs_text(runs);
  const io::CampaignLayout& l = in.layout();

  for (const Statistic& spec : kStatistics) {
    const int dof = (l.*spec.dof)();
    std::vector<double> lo, hi;
    chi2_band(runs, dof, st.alpha, lo, hi);
    Figure fig(spec.id);
    Plot& p = fig.panel();
    p.set_x_axis({kTimeLabel});
    p.set_y_axis({fmt::format("Monte Carlo average {} [–]", spec.name), Scale::kLog10});
    add_acceptance_band(p, t, lo, hi, fmt::format("{} region of a {}-run average", conf, nrun));
    p.add_line(
        t, in.ensemble.col(spec.column),
        {.legend = fmt::format("average {}", spec.name), .color = Color::kBlue, .width = 1.0});
    add_dashed_value(p, dof, fmt::format("expected value {}", dof), Color::kBlack);
    fig.set_caption(fmt::format(
        "Average over the runs ({}) of the {} ({}) at each recorded step, log scale, with the "
        "two-sided {} acceptance region of an N-run average of χ²({}) values, "
        "[χ²⁻¹(α/2, {}N)/N, χ²⁻¹(1−α/2, {}N)/N], α = {}. A consistent filter stays inside the "
        "band at all but about a fraction α of the steps, scattered rather than clustered, "
        "around the expected value {}. A curve above the band means the filter is "
        "overconfident (its errors are larger than its covariance claims); below means it is "
        "pessimistic. The per-step bands are not adjusted for multiplicity: the pass/fail "
        "decisions are the window tests of the traceability matrix.",
        nrun, spec.what, spec.name, conf, dof, dof, dof, shortest(st.alpha), dof));
    out.figures.push_back({FigureGroup::kConsistency, std::move(fig),
                           fmt::format("Monte Carlo average {} with its χ² region", spec.name),
                           960.0, 340.0});
  }

  // Per-component normalised errors e_i^2 / P_ii: chi2(1) each, one panel per state.
  std::vector<double> lo, hi;
  chi2_band(runs, 1, st.alpha, lo, hi);
  const Grid g = grid_for(l.states.size(), 3);
  Figure fig(ids::kNeesComponents, g.rows, g.cols);
  for (std::size_t k = 0; k < l.states.size(); ++k) {
    const std::string& s = l.states[k];
    Plot& p = grid_panel(fig, g.cols, k, state_title(in.campaign, s), {kTimeLabel},
                         {"average e²/σ² [–]", Scale::kLog10});
    add_acceptance_band(p, t, lo, hi, fmt::format("{} region", conf));
    p.add_line(t, in.ensemble.col(io::col::nees_comp_mean(s)),
               {.legend = "average", .color = Color::kBlue, .width = 0.9});
    p.add_hline(1.0, {.color = Color::kBlack, .dash = Dash::kDashed, .width = 0.8});
  }
  fig.set_caption(fmt::format(
      "Per-component normalised estimation error: the average over the runs ({}) of "
      "e_i²/P_ii for each of the {} states, log scale, with the {} region of an N-run "
      "average of χ²(1) values. It shows which state the filter is inconsistent about: for a "
      "correct filter every panel hovers around 1 inside the band; a panel above the band "
      "marks a state whose uncertainty the filter underestimates.",
      nrun, l.states.size(), conf));
  out.figures.push_back({FigureGroup::kConsistency, std::move(fig),
                         "Per-component normalised estimation errors", 960.0, 250.0});
}

void window_average_figure(const Inputs& in, const FigureSettings& st, FigureSet& out) {
  // Window averages from blocks.csv: the quantities the window tests are built on.
  if (!in.blocks) {
    omit_figure(out, "per-block window averages", "the campaign wrote no blocks.csv");
    return;
  }
  const Table& b = *in.blocks;
  const auto block = b.col(fixed_col::kBlock);
  const auto t0 = b.col(fixed_col::kTStart);
  const auto t1 = b.col(fixed_col::kTEnd);
  struct Acc {
    double t0 = kNaN, t1 = kNaN;
    std::vector<double> nees, nis;
  };
  std::map<long, Acc> blocks;
  const auto nees = b.col(fixed_col::kNeesAvg);
  const auto nis = b.col(fixed_col::kNisAvg);
  for (std::size_t i = 0; i < b.rows(); ++i) {
    Acc& a = blocks[std::lround(block[i])];
    a.t0 = t0[i];
    a.t1 = t1[i];
    if (std::isfinite(nees[i])) a.nees.push_back(nees[i]);
    if (std::isfinite(nis[i])) a.nis.push_back(nis[i]);
  }
  const std::string conf = pct(1.0 - st.alpha);
  Figure fig(figure_ids::kWindowAverages, 1, 2);
  bool any = false;
  for (std::size_t k = 0; k < kStatistics.size(); ++k) {
    const Statistic& spec = kStatistics[k];
    const int dof = (in.layout().*spec.dof)();
    std::vector<double> bx, blo, bhi, mx, my;
    for (const auto& [id, a] : blocks) {
      const auto& v = k == 0 ? a.nees : a.nis;
      if (v.size() < 2 || !std::isfinite(a.t0) || !std::isfinite(a.t1)) continue;
      verification::TestResult r;
      try {
        r = verification::window_average_test(v, dof, st.alpha);
      } catch (const cmkf::Error& err) {
        // Data the test refuses (a negative average): not drawn, but said.
        out.warnings.push_back(fmt::format("figure {}: block {} of blocks.csv not drawn: {}",
                                           figure_ids::kWindowAverages, id, err.what()));
        continue;
      }
      // A staircase: the region is constant over the block.
      bx.insert(bx.end(), {a.t0, a.t1});
      blo.insert(blo.end(), {r.lower, r.lower});
      bhi.insert(bhi.end(), {r.upper, r.upper});
      mx.push_back(0.5 * (a.t0 + a.t1));
      my.push_back(r.statistic);
    }
    Plot& p = fig.panel(0, k);
    p.set_title(fmt::format("{} per block", spec.name));
    p.set_x_axis({kTimeLabel});
    // Averages of NEES/NIS are non-negative; the t region's lower end may not be, and is cut
    // at zero so that it does not squash the data.
    p.set_y_axis({fmt::format("mean over runs of the block-average {} [–]", spec.name),
                  Scale::kLinear, 0.0});
    if (mx.empty()) continue;
    any = true;
    add_acceptance_band(p, bx, blo, bhi, fmt::format("{} t-region", conf));
    p.add_markers(mx, my, {.legend = "observed", .color = Color::kBlue});
    add_dashed_value(p, dof, fmt::format("expected {}", dof), Color::kBlack);
  }
  if (!any) {
    omit_figure(out, "per-block window averages", "blocks.csv has fewer than two runs per block");
    return;
  }
  fig.set_caption(fmt::format(
      "Window tests: each run's NEES and NIS averaged over each time block (blocks.csv); the "
      "marker is the mean of these per-run block averages over the runs and the band the "
      "two-sided {} Student-t acceptance region dof ∓ t s/√N built from their run-to-run "
      "spread. Because runs are independent this test stays valid although consecutive steps "
      "are correlated. A correct filter has every marker inside its band.",
      conf));
  out.figures.push_back({FigureGroup::kConsistency, std::move(fig),
                         "Block-average NEES and NIS (window tests)", 960.0, 300.0});
}

}  // namespace cmkf::reports::detail
