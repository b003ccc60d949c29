// The power study's figures: detection probability against fault magnitude per fault class
// (power/power.json).
#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "figure_helpers.hpp"
#include "figures.hpp"

namespace cmkf::reports::detail {

void power_figures(const Inputs& in, FigureSet& out) {
  const Power& pw = *in.power;
  std::vector<std::string> order;  // classes in first-appearance order
  for (const auto& pc : pw.classes)
    if (std::find(order.begin(), order.end(), pc.cls) == order.end()) order.push_back(pc.cls);
  if (order.empty()) {
    omit_figure(out, "power", "power/power.json lists no fault classes");
    return;
  }
  constexpr std::size_t kCols = 2, kMaxRows = 4, kPerFigure = kCols * kMaxRows;
  for (std::size_t first = 0; first < order.size(); first += kPerFigure) {
    const std::size_t n = std::min(kPerFigure, order.size() - first);
    const std::size_t cols = std::min(kCols, n);
    const std::size_t rows = (n + cols - 1) / cols;
    const std::string id = first == 0
                               ? std::string(figure_ids::kPower)
                               : fmt::format("{}-{}", figure_ids::kPower, first / kPerFigure + 1);
    Figure fig(id, rows, cols);
    for (std::size_t k = 0; k < n; ++k) {
      const std::string& cls = order[first + k];
      std::vector<const PowerClass*> pts;
      for (const auto& pc : pw.classes)
        if (pc.cls == cls) pts.push_back(&pc);
      std::stable_sort(pts.begin(), pts.end(), [](const PowerClass* a, const PowerClass* b) {
        return a->magnitude < b->magnitude;
      });
      std::vector<double> x, y, lo, hi;
      for (const auto* pc : pts) {
        x.push_back(pc->magnitude);
        y.push_back(pc->rate);
        lo.push_back(pc->lower);
        hi.push_back(pc->upper);
      }
      Plot& p = grid_panel(fig, cols, k, cls, {"fault magnitude (see the power table)"},
                           {"detection probability [–]", Scale::kLinear, 0.0, 1.0});
      p.add_line(x, y, {.color = Color::kBlue, .width = 1.0});
      p.add_errorbars(x, y, lo, hi, {.legend = "detection rate", .color = Color::kBlue});
      if (std::isfinite(pw.fa_rate))
        add_dashed_value(p, pw.fa_rate, "false-alarm rate (no fault)", Color::kVermillion);
    }
    fig.set_caption(fmt::format(
        "Power study: probability that a campaign of {} runs of {} s each fails the "
        "verification when a fault of the given class and magnitude is injected, with exact "
        "Clopper-Pearson intervals (power/power.json); dashed: the observed false-alarm rate "
        "without a fault. A useful suite keeps the false-alarm rate near its design value "
        "(α_family = {}) and detects faults with a probability that rises to 1 as the "
        "magnitude grows.",
        std::isfinite(pw.runs) ? shortest(pw.runs) : "?",
        std::isfinite(pw.duration) ? shortest(pw.duration) : "?",
        std::isfinite(pw.alpha_family) ? shortest(pw.alpha_family) : "not recorded"));
    out.figures.push_back({FigureGroup::kPower, std::move(fig),
                           first == 0 ? "Detection probability against fault magnitude"
                                      : "Detection probability against fault magnitude (cont.)",
                           960.0, 260.0});
  }
}

}  // namespace cmkf::reports::detail
