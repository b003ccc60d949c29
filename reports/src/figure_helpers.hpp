#pragma once
/// @file figure_helpers.hpp
/// Small pieces shared by the figure families (internal to the reports module).
#include <string>
#include <vector>

#include "cmkf/reports/svg_plot.hpp"
#include "figures.hpp"
#include "inputs.hpp"

namespace cmkf::reports::detail {

inline const std::string kTimeLabel = "time [s]";

/// 0.99 -> "99 %", 0.995 -> "99.5 %".
std::string pct(double confidence);
std::vector<double> diff(const std::vector<double>& a, const std::vector<double>& b);
std::vector<double> scaled(const std::vector<double>& a, double k);
/// z with P(|Z| > z) = alpha.
double z_two_sided(double alpha);
/// "run 3 (raw/run_0003.csv)".
std::string raw_label(const RawRun& r);
/// Per-row two-sided region of an N-run average of chi2(dof) values; N may vary between rows
/// (e.g. a merged shard with fewer runs), so it is evaluated per distinct N.
void chi2_band(const std::vector<double>& runs, int dof, double alpha, std::vector<double>& lo,
               std::vector<double>& hi);
/// "N = 20" or "N = 18 to 20".
std::string runs_text(const std::vector<double>& runs);

/// A state's panel title: its name, and for the seed scenario what it is ("x position (r_x)").
std::string state_title(const Campaign& c, const std::string& state);
/// A measurement component's panel title, likewise ("x position innovation (r_x)").
std::string measurement_title(const Campaign& c, const std::string& measurement);
/// A noise parameter's unit in brackets for axis labels: the seed's S_v are m²/s³; a model
/// file gives no units, so "" there.
std::string parameter_unit(const Campaign& c);
/// The true value of parameter i (campaign.json's truth theta).
double true_theta(const Campaign& c, std::size_t i);

/// Panel grid for k panels: up to `max_cols` columns.
struct Grid {
  std::size_t rows = 1, cols = 1;
};
Grid grid_for(std::size_t k, std::size_t max_cols);
/// Panel k of a figure with `cols` columns of per-component panels, with its title and axes;
/// the panels share their series' styles, so only the first one shows the legend.
Plot& grid_panel(Figure& fig, std::size_t cols, std::size_t k, std::string title, Axis x, Axis y);

/// The style of every acceptance region the report draws (chi-square, Student-t, ±z s/√N).
void add_acceptance_band(Plot& p, const std::vector<double>& x, const std::vector<double>& lo,
                         const std::vector<double>& hi, std::string legend);
/// A dashed reference value (the expected NEES/NIS, a false-alarm rate).
void add_dashed_value(Plot& p, double y, std::string legend, Color color);
/// An estimation error against time with its lower and upper bounds drawn over it (a dense
/// error trace would hide a band below it) and the zero line.
void add_error_with_bounds(Plot& p, const std::vector<double>& t, const std::vector<double>& err,
                           const std::vector<double>& lo, const std::vector<double>& hi,
                           std::string bounds_legend);
/// A state's estimation error in one raw run with the filter's own ±3σ bounds.
void add_state_error(Plot& p, const RawRun& run, const std::string& state);

/// Records a figure left out: "The <figure> figure is omitted: <reason>."
void omit_figure(FigureSet& out, std::string_view figure, std::string_view reason);

}  // namespace cmkf::reports::detail
