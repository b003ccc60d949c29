// The paired comparison's figures: the relative spread of each noise-parameter estimate against
// time with the Cramér-Rao bound, and the efficiency against time, one panel per parameter.
#include <fmt/format.h>

#include <array>
#include <cmath>
#include <set>

#include "comparison_model.hpp"
#include "figure_helpers.hpp"

namespace cmkf::reports::detail {

namespace {

constexpr std::array<MarkerShape, 5> kShapes = {MarkerShape::kCircle, MarkerShape::kSquare,
                                                MarkerShape::kTriangle, MarkerShape::kDiamond,
                                                MarkerShape::kCross};
// The estimators' colours (black is kept for the bound and the reference lines).
Color entry_color(std::size_t i) { return palette_color(i % 6); }

// The drawable points of one estimator's parameter.
struct Drawn {
  std::vector<double> t, y, lo, hi;
};
Drawn drawn(const ParameterResult& pr, double Point::*y, double Point::*lo, double Point::*hi) {
  Drawn s;
  for (const auto& p : pr.points)
    if (std::isfinite(p.*y) && p.*y > 0.0) {
      s.t.push_back(p.t);
      s.y.push_back(p.*y);
      s.lo.push_back(p.*lo);
      s.hi.push_back(p.*hi);
    }
  return s;
}

}  // namespace

ComparisonFigures comparison_figures(const Common& c, const std::vector<Entry>& entries,
                                     const ComparisonOptions& o) {
  ComparisonFigures out;
  const std::string level = fmt::format("{:g} %", 100.0 * o.confidence);
  std::set<std::string> no_spread, no_efficiency;

  // Positive finite extent of a quantity over every estimator and parameter (all panels of a
  // figure share their range), used to leave room for the legend.
  const auto extent = [&](std::initializer_list<double Point::*> members) {
    double lo = kNaN, hi = kNaN;
    for (const auto& e : entries)
      for (const auto& pr : e.parameters)
        for (const auto& p : pr.points)
          for (const auto m : members)
            if (std::isfinite(p.*m) && p.*m > 0.0) {
              lo = std::isnan(lo) ? p.*m : std::min(lo, p.*m);
              hi = std::isnan(hi) ? p.*m : std::max(hi, p.*m);
            }
    return std::pair<double, double>{lo, hi};
  };
  const auto spread_range = extent({&Point::rel_sd_upper, &Point::rel_predicted, &Point::rel_crb});
  const auto eff_range = extent({&Point::efficiency_lower, &Point::efficiency_upper});

  const Grid g = grid_for(c.parameters.size(), 2);
  Figure spread(kSpreadFigureId, g.rows, g.cols);
  Figure eff(kEfficiencyFigureId, g.rows, g.cols);
  for (std::size_t a = 0; a < c.parameters.size(); ++a) {
    const std::string& name = c.parameters[a];
    Plot& ps = spread.panel(a / g.cols, a % g.cols);
    ps.set_title(name);
    ps.set_x_axis({"time [s]", Scale::kLog10});
    // The spreads fall from top left to bottom right: the legend goes top right, above them.
    Axis sy{fmt::format("relative standard deviation of the {} estimate [–]", name), Scale::kLog10};
    if (std::isfinite(spread_range.second)) sy.max = 6.0 * spread_range.second;
    ps.set_y_axis(sy);
    ps.set_legend(a == 0 ? LegendPosition::kTopRight : LegendPosition::kNone);
    Plot& pe = eff.panel(a / g.cols, a % g.cols);
    pe.set_title(name);
    pe.set_x_axis({"time [s]", Scale::kLog10});
    // Log scale: an inefficient estimator (e.g. covariance matching "cm", ~0.003) and an
    // efficient one (~1) on one panel, with room below the lowest interval for the legend.
    Axis ey{"efficiency: CRB variance / observed variance [–]", Scale::kLog10};
    if (std::isfinite(eff_range.first)) {
      ey.min = eff_range.first / 10.0;
      ey.max = 1.3 * std::max(1.0, eff_range.second);
    }
    pe.set_y_axis(ey);
    pe.set_legend(a == 0 ? LegendPosition::kBottomRight : LegendPosition::kNone);

    // The bound is a property of the (common) truth: drawn once, from the first campaign that
    // has it.
    for (const auto& e : entries) {
      std::vector<double> t, crb, target;
      for (const auto& p : e.parameters[a].points)
        if (std::isfinite(p.rel_crb) && p.rel_crb > 0.0) {
          t.push_back(p.t);
          crb.push_back(p.rel_crb);
          target.push_back(p.rel_crb * o.sd_ratio_target);
        }
      if (t.empty()) continue;
      ps.add_band(t, crb, target,
                  {.legend = fmt::format("CRB to {:g} × CRB", o.sd_ratio_target),
                   .color = Color::kBlack,
                   .opacity = 0.12});
      ps.add_line(t, crb,
                  {.legend = "Cramér-Rao bound", .color = Color::kBlack, .dash = Dash::kDashed});
      break;
    }
    pe.add_hline(1.0, {.legend = "efficiency 1 (at the bound)", .color = Color::kBlack});

    for (std::size_t i = 0; i < entries.size(); ++i) {
      const Entry& e = entries[i];
      const ParameterResult& pr = e.parameters[a];
      const Color color = entry_color(i);
      const MarkerShape shape = kShapes[i % kShapes.size()];
      const Drawn s = drawn(pr, &Point::rel_sd, &Point::rel_sd_lower, &Point::rel_sd_upper);
      if (s.t.empty()) {
        no_spread.insert(e.label);
      } else {
        ps.add_line(s.t, s.y, {.color = color, .width = 1.0});
        ps.add_errorbars(s.t, s.y, s.lo, s.hi,
                         {.legend = e.label + ": Monte Carlo", .color = color, .shape = shape});
        // The estimator's own prediction, where it is not the bound itself (ml predicts the CRB).
        std::vector<double> t, pred;
        bool differs = false;
        for (const auto& p : pr.points)
          if (std::isfinite(p.rel_predicted) && p.rel_predicted > 0.0) {
            t.push_back(p.t);
            pred.push_back(p.rel_predicted);
            differs = differs || !same_value(p.predicted_sd, p.crb_sd);
          }
        if (!t.empty() && differs)
          ps.add_line(
              t, pred,
              {.legend = e.label + ": own prediction", .color = color, .dash = Dash::kDotted});
      }
      const Drawn se =
          drawn(pr, &Point::efficiency, &Point::efficiency_lower, &Point::efficiency_upper);
      if (se.t.empty()) {
        no_efficiency.insert(e.label);
      } else {
        pe.add_line(se.t, se.y, {.color = color, .width = 1.0});
        pe.add_errorbars(se.t, se.y, se.lo, se.hi,
                         {.legend = e.label, .color = color, .shape = shape});
      }
    }
  }
  spread.set_caption(fmt::format(
      "Run-to-run spread of each noise-parameter estimate (standard deviation over the runs "
      "divided by the true value) at each checkpoint, per estimator, with its {} chi-square "
      "interval; the Cramér-Rao bound (dashed) and the band up to {:g} × the bound (the spread "
      "target); dotted: an estimator's own predicted spread where it is not the bound. Log-log "
      "scales: an efficient estimator lies on the bound and falls with slope −1/2. No unbiased "
      "estimator can lie below the bound except by chance.",
      level, o.sd_ratio_target));
  eff.set_caption(fmt::format(
      "Efficiency = CRB variance / Monte Carlo variance of each noise-parameter estimate at each "
      "checkpoint, per estimator, with its {} chi-square interval. 1 means the estimator "
      "extracts all the information in the data; the spread target, within {:g} × the bound, "
      "is an efficiency of at least {:.2f}. A small efficiency means the estimator needs "
      "1 / efficiency times as much data as an efficient one for the same precision.",
      level, o.sd_ratio_target, 1.0 / (o.sd_ratio_target * o.sd_ratio_target)));
  out.figures.push_back(std::move(spread));
  out.titles.push_back("Spread of the noise-parameter estimates against the Cramér-Rao bound");
  out.figures.push_back(std::move(eff));
  out.titles.push_back("Efficiency of the estimators");
  for (const auto& l : no_spread)
    out.omitted.push_back(fmt::format(
        "{}: no positive spread (the estimate does not move), not drawn on the log axes of "
        "Figure 1.",
        l));
  for (const auto& l : no_efficiency)
    out.omitted.push_back(fmt::format(
        "{}: efficiency undefined (zero spread or no bound), not drawn in Figure 2.", l));
  return out;
}

}  // namespace cmkf::reports::detail
