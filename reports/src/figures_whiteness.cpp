// Innovation whiteness: the mean over runs of each measurement component's innovation
// autocorrelation at lags 1..layout.lags (runs.csv rho_j_L) with ±z s/√N.
#include <fmt/format.h>

#include <cmath>

#include "figure_helpers.hpp"
#include "figures.hpp"

namespace cmkf::reports::detail {

void whiteness_figure(const Inputs& in, const FigureSettings& st, FigureSet& out) {
  const double z = z_two_sided(st.alpha);
  const io::CampaignLayout& l = in.layout();
  const Grid g = grid_for(l.measurements.size(), 2);
  Figure fig(figure_ids::kWhiteness, g.rows, g.cols);
  std::size_t n_min = 0, n_max = 0;
  bool any = false;
  for (std::size_t k = 0; k < l.measurements.size(); ++k) {
    const std::string& j = l.measurements[k];
    std::vector<double> lags, mean, lo, hi;
    for (int lag = 1; lag <= l.lags; ++lag) {
      const auto v = in.runs.col(io::col::rho(j, lag));
      double s = 0.0, ss = 0.0;
      std::size_t n = 0;
      for (const double x : v)
        if (std::isfinite(x)) {
          s += x;
          ++n;
        }
      if (n < 2) continue;
      const double m = s / static_cast<double>(n);
      for (const double x : v)
        if (std::isfinite(x)) ss += (x - m) * (x - m);
      const double sd = std::sqrt(ss / static_cast<double>(n - 1));
      const double bound = z * sd / std::sqrt(static_cast<double>(n));
      lags.push_back(lag);
      mean.push_back(m);
      lo.push_back(-bound);
      hi.push_back(bound);
      n_min = n_min == 0 ? n : std::min(n_min, n);
      n_max = std::max(n_max, n);
    }
    Plot& p = grid_panel(fig, g.cols, k, measurement_title(in.campaign, j),
                         {"lag [steps]", Scale::kLinear, 0.5, l.lags + 0.5},
                         {"mean autocorrelation [–]"});
    if (lags.empty()) continue;
    any = true;
    add_acceptance_band(p, lags, lo, hi, fmt::format("±z·s/√N ({})", pct(1.0 - st.alpha)));
    p.add_stems(lags, mean, {.legend = "mean over runs", .color = Color::kBlue});
    p.add_hline(0.0, {.color = Color::kBlack, .dash = Dash::kSolid, .width = 0.8});
  }
  if (!any) {
    omit_figure(out, "innovation whiteness",
                "runs.csv has fewer than two runs with autocorrelation values");
    return;
  }
  fig.set_caption(fmt::format(
      "Innovation whiteness: each run's normalised sample autocorrelation of the innovations of "
      "each of the {} measured components at lags 1 to {}, averaged over the runs ({}), with "
      "the two-sided {} bounds ±z s/√N of that mean (z = {:.3f}, s the run-to-run standard "
      "deviation). A correct filter's innovations are white: every stem lies inside its band, "
      "with no pattern across lags. Stems outside mean the innovations are correlated in time, "
      "a sign of a model mismatch (wrong noise levels, a delay or an unmodelled dynamic).",
      l.measurements.size(), l.lags,
      n_min == n_max ? fmt::format("N = {}", n_min) : fmt::format("N = {} to {}", n_min, n_max),
      pct(1.0 - st.alpha), z));
  out.figures.push_back(
      {FigureGroup::kWhiteness, std::move(fig), "Innovation autocorrelation by lag", 960.0, 250.0});
}

}  // namespace cmkf::reports::detail
