#include "figure_helpers.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <boost/math/distributions/normal.hpp>
#include <cmath>
#include <map>

#include "cmkf/verification/statistics.hpp"

namespace cmkf::reports::detail {

std::string pct(double confidence) {
  return fmt::format("{:g} %", std::round(confidence * 1e4) / 1e2);
}

std::vector<double> diff(const std::vector<double>& a, const std::vector<double>& b) {
  std::vector<double> out(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) out[i] = a[i] - b[i];
  return out;
}

std::vector<double> scaled(const std::vector<double>& a, double k) {
  std::vector<double> out(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) out[i] = a[i] * k;
  return out;
}

double z_two_sided(double alpha) {
  return boost::math::quantile(boost::math::normal_distribution<double>(), 1.0 - alpha / 2.0);
}

std::string raw_label(const RawRun& r) { return fmt::format("run {} ({})", r.run, r.relative); }

void chi2_band(const std::vector<double>& runs, int dof, double alpha, std::vector<double>& lo,
               std::vector<double>& hi) {
  std::map<int, verification::ChiSquareRegion> cache;
  lo.assign(runs.size(), kNaN);
  hi.assign(runs.size(), kNaN);
  for (std::size_t i = 0; i < runs.size(); ++i) {
    if (!(runs[i] >= 1.0)) continue;
    const int n = static_cast<int>(std::lround(runs[i]));
    auto it = cache.find(n);
    if (it == cache.end())
      it = cache.emplace(n, verification::chi2_average_region(n, dof, alpha)).first;
    lo[i] = it->second.lower;
    hi[i] = it->second.upper;
  }
}

std::string runs_text(const std::vector<double>& runs) {
  double lo = 1e300, hi = -1e300;
  for (const double r : runs)
    if (std::isfinite(r)) {
      lo = std::min(lo, r);
      hi = std::max(hi, r);
    }
  if (lo > hi) return "N";
  if (lo == hi) return fmt::format("N = {:g}", lo);
  return fmt::format("N = {:g} to {:g}", lo, hi);
}

namespace {

// The seed scenario's states are <quantity>_<axis> (docs/math.md, "The seed model and the Q_a
// correction").
struct SeedQuantity {
  char symbol;
  const char* quantity;
};
constexpr std::array<SeedQuantity, 3> kSeedQuantities = {
    {{'r', "position"}, {'v', "velocity"}, {'b', "bias"}}};

std::string seed_description(const std::string& name) {
  if (name.size() != 3 || name[1] != '_') return {};
  for (const auto& q : kSeedQuantities)
    if (q.symbol == name[0]) return fmt::format("{} {}", name[2], q.quantity);
  return {};
}

}  // namespace

std::string state_title(const Campaign& c, const std::string& state) {
  const std::string d = c.is_seed() ? seed_description(state) : std::string();
  return d.empty() ? state : fmt::format("{} ({})", d, state);
}

std::string measurement_title(const Campaign& c, const std::string& measurement) {
  const std::string d = c.is_seed() ? seed_description(measurement) : std::string();
  return d.empty() ? fmt::format("innovation {}", measurement)
                   : fmt::format("{} innovation ({})", d, measurement);
}

std::string parameter_unit(const Campaign& c) { return c.is_seed() ? " [m²/s³]" : ""; }

double true_theta(const Campaign& c, std::size_t i) {
  const auto& th = c.info.truth.theta;
  return i < static_cast<std::size_t>(th.size()) ? th[static_cast<Eigen::Index>(i)] : kNaN;
}

Grid grid_for(std::size_t k, std::size_t max_cols) {
  Grid g;
  g.cols = std::max<std::size_t>(1, std::min(k, max_cols));
  g.rows = std::max<std::size_t>(1, (k + g.cols - 1) / g.cols);
  return g;
}

Plot& grid_panel(Figure& fig, std::size_t cols, std::size_t k, std::string title, Axis x, Axis y) {
  Plot& p = fig.panel(k / cols, k % cols);
  p.set_title(std::move(title));
  p.set_x_axis(std::move(x));
  p.set_y_axis(std::move(y));
  p.set_legend(k == 0 ? LegendPosition::kAuto : LegendPosition::kNone);
  return p;
}

void add_acceptance_band(Plot& p, const std::vector<double>& x, const std::vector<double>& lo,
                         const std::vector<double>& hi, std::string legend) {
  p.add_band(x, lo, hi,
             {.legend = std::move(legend),
              .color = Color::kBluishGreen,
              .opacity = 0.25,
              .outline = true});
}

void add_dashed_value(Plot& p, double y, std::string legend, Color color) {
  p.add_hline(y,
              {.legend = std::move(legend), .color = color, .dash = Dash::kDashed, .width = 1.0});
}

void add_error_with_bounds(Plot& p, const std::vector<double>& t, const std::vector<double>& err,
                           const std::vector<double>& lo, const std::vector<double>& hi,
                           std::string bounds_legend) {
  p.add_line(t, err, {.legend = "estimate − truth", .color = Color::kBlue, .width = 0.8});
  p.add_line(t, hi,
             {.legend = std::move(bounds_legend), .color = Color::kVermillion, .width = 1.4});
  p.add_line(t, lo, {.color = Color::kVermillion, .width = 1.4});
  p.add_hline(0.0, {.color = Color::kBlack, .dash = Dash::kDotted, .width = 0.8});
}

void add_state_error(Plot& p, const RawRun& run, const std::string& state) {
  const auto err =
      diff(run.cols.at(io::col::raw_est(state)), run.cols.at(io::col::raw_true(state)));
  const auto sd3 = scaled(run.cols.at(io::col::raw_sd(state)), 3.0);
  add_error_with_bounds(p, run.cols.at(fixed_col::kT), err, scaled(sd3, -1.0), sd3, "±3σ (filter)");
}

void omit_figure(FigureSet& out, std::string_view figure, std::string_view reason) {
  out.omitted.push_back(fmt::format("The {} figure is omitted: {}.", figure, reason));
}

}  // namespace cmkf::reports::detail
