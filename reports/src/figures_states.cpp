// Per-state estimation errors of one run with the filter's own ±3σ: the model-file counterpart
// of the seed paper's Figs. 2-4, one panel per state of the campaign's layout.
#include <fmt/format.h>

#include "figure_helpers.hpp"
#include "figures.hpp"

namespace cmkf::reports::detail {

void state_error_figure(const Inputs& in, FigureSet& out) {
  if (in.raw.empty()) {
    omit_figure(out, "per-state error", "the campaign recorded no raw runs (raw/run_NNNN.csv)");
    return;
  }
  const RawRun& run = in.raw.front();
  const auto& states = in.layout().states;
  const Grid g = grid_for(states.size(), 3);
  Figure fig(figure_ids::kStateErrors, g.rows, g.cols);
  for (std::size_t k = 0; k < states.size(); ++k) {
    const std::string& s = states[k];
    Plot& p = grid_panel(fig, g.cols, k, state_title(in.campaign, s), {kTimeLabel},
                         {fmt::format("error of {}", s)});
    add_state_error(p, run, s);
  }
  fig.set_caption(fmt::format(
      "{}: estimation error (estimate minus truth) of each of the {} states of model '{}' "
      "against time, in the model's units, with the filter's own ±3σ bounds (3 × its reported "
      "standard deviation). A correct filter keeps each error inside its band almost all the "
      "time (about 99.7 % of steps for a Gaussian error), centred on zero with no trend; long "
      "excursions outside mean the filter is overconfident about that state, and a band much "
      "wider than the error means it is pessimistic.",
      raw_label(run), states.size(), in.campaign.info.name));
  out.figures.push_back({FigureGroup::kStates, std::move(fig),
                         "Estimation error of each state with ±3σ bounds, one run", 960.0, 250.0});
}

}  // namespace cmkf::reports::detail
