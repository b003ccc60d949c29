// The seed paper's Figs. 2-6 (one run / up to 20 runs), drawn for the seed scenario only: they
// rest on its two-axis structure (states <quantity>_<axis>, one S_v per axis, the raw
// acceleration errors) and on its Q_a form.
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>

#include "figure_helpers.hpp"
#include "figures.hpp"

namespace cmkf::reports::detail {

namespace {

namespace ids = figure_ids;

constexpr std::array<const char*, 2> kAxes = {"x", "y"};

struct SeedState {
  const char* id;
  char q;
  const char* quantity;
  const char* unit;
  const char* seed_fig;
};
constexpr std::array<SeedState, 3> kStateFigures = {
    {{ids::kPosition, 'r', "position", "m", "Fig. 2"},
     {ids::kVelocity, 'v', "velocity", "m/s", "Fig. 3"},
     {ids::kBias, 'b', "bias", "m/s²", "Fig. 4"}}};

void state_figures(const Inputs& in, FigureSet& out) {
  const RawRun& run = in.raw.front();
  const auto& t = run.cols.at(fixed_col::kT);
  for (const SeedState& spec : kStateFigures) {
    Figure fig(spec.id, 1, 2);
    for (std::size_t a = 0; a < kAxes.size(); ++a) {
      Plot& p = fig.panel(0, a);
      p.set_title(fmt::format("{} {}", kAxes[a], spec.quantity));
      p.set_x_axis({kTimeLabel});
      p.set_y_axis({fmt::format("{} {} error [{}]", kAxes[a], spec.quantity, spec.unit)});
      add_state_error(p, run, fmt::format("{}_{}", spec.q, kAxes[a]));
    }
    fig.set_caption(fmt::format(
        "{}: {} estimation error (estimate minus truth) against time for both axes, with the "
        "filter's own ±3σ bounds (3 × its reported standard deviation). This is the seed "
        "paper's {}. A correct filter keeps the error inside the band almost all the time "
        "(about 99.7 % of steps for a Gaussian error), centred on zero with no trend; long "
        "excursions outside mean the filter is overconfident there (typically at the start, "
        "while the S_v estimate converges), and a band much wider than the error means it is "
        "pessimistic.",
        raw_label(run), spec.quantity, spec.seed_fig));
    std::string title = fmt::format("{} estimation error with ±3σ bounds, one run (seed {})",
                                    spec.quantity, spec.seed_fig);
    title[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(title[0])));
    out.figures.push_back({FigureGroup::kSeed, std::move(fig), title, 960.0, 280.0});
  }

  // Fig. 5: acceleration estimation error. The band assumes the error of the bias-corrected
  // increment, a_hat - a = nu/T + (b - b_hat): variance S_v/T + sd_b^2 (docs/math.md, "The seed
  // model and the Q_a correction"), with the filter's own S_v estimate and bias sd.
  const auto& l = in.layout();
  Figure fig(ids::kAcceleration, 1, 2);
  const double dt = in.campaign.info.dt;
  for (std::size_t a = 0; a < kAxes.size(); ++a) {
    const auto ax = kAxes[a];
    const auto& err = run.cols.at(l.raw_extra[a]);
    Plot& p = fig.panel(0, a);
    p.set_title(fmt::format("{} acceleration", ax));
    p.set_x_axis({kTimeLabel});
    p.set_y_axis({fmt::format("{} acceleration error [m/s²]", ax)});
    const auto& sv = run.cols.at(io::col::raw_theta(l.parameters[a]));
    const auto& sdb = run.cols.at(io::col::raw_sd(fmt::format("b_{}", ax)));
    std::vector<double> hi(t.size()), lo(t.size());
    for (std::size_t i = 0; i < t.size(); ++i) {
      hi[i] = 3.0 * std::sqrt(sv[i] / dt + sdb[i] * sdb[i]);
      lo[i] = -hi[i];
    }
    add_error_with_bounds(p, t, err, lo, hi, "±3σ predicted");
  }
  fig.set_caption(fmt::format(
      "{}: error of the estimated acceleration (bias-corrected accelerometer output minus the "
      "true acceleration) for both axes (seed Fig. 5). The band is ±3 √(Ŝ_v/T + σ_b²): the "
      "white-noise part S_v/T with the filter's own S_v estimate, plus its bias variance. It is "
      "dominated by the sensor's white noise, so a correct filter shows a zero-mean, trend-free "
      "noise band whose width stays constant once the bias estimate has settled.",
      raw_label(run)));
  out.figures.push_back({FigureGroup::kSeed, std::move(fig),
                         "Acceleration estimation error, one run (seed Fig. 5)", 960.0, 280.0});
}

void qa_figure(const Inputs& in, FigureSet& out) {
  const double dt = in.campaign.info.dt;
  const double sx = true_theta(in.campaign, 0), sy = true_theta(in.campaign, 1);
  const auto& l = in.layout();
  const bool paper = in.campaign.qa_form == "paper";
  Figure fig(ids::kQaError);
  Plot& p = fig.panel();
  p.set_x_axis({kTimeLabel});
  p.set_y_axis({"‖Q̂_a − Q_a‖_F [m²/s²]", Scale::kLog10});
  p.set_legend(LegendPosition::kNone);
  for (const auto& run : in.raw) {
    const auto& t = run.cols.at(fixed_col::kT);
    const auto& hx = run.cols.at(io::col::raw_theta(l.parameters[0]));
    const auto& hy = run.cols.at(io::col::raw_theta(l.parameters[1]));
    std::vector<double> norm(t.size());
    for (std::size_t i = 0; i < t.size(); ++i)
      norm[i] = qa_error_norm(hx[i], hy[i], sx, sy, dt, paper);
    p.add_line(t, norm, {.width = 0.9});
  }
  fig.set_caption(fmt::format(
      "Frobenius norm of the error of the process-noise block Q̂_a − Q_a against time for the "
      "{} recorded runs (seed Fig. 6, log scale), computed from each run's S_v estimate in use "
      "as √(Σ_axes (Ŝ_v − S_v)²) ‖B‖_F with B = [{} T³, T²/2, 0; T²/2, T, 0; 0, 0, 0], "
      "T = {} s{}. A converging estimator shows every curve falling roughly as 1/√t; flat "
      "stretches are times when the new estimate was not admissible (not positive) and the "
      "last admissible one was kept.",
      in.raw.size(), paper ? "1/3" : "1/4", shortest(dt),
      in.campaign.qa_form.empty() ? " (qa_form not recorded: T³/4 assumed, docs/math.md)" : ""));
  out.figures.push_back(
      {FigureGroup::kSeed, std::move(fig),
       fmt::format("Q_a estimation error norm, {} runs (seed Fig. 6)", in.raw.size()), 960.0,
       340.0});
}

}  // namespace

double qa_error_norm(double s_hat_x, double s_hat_y, double s_x, double s_y, double dt,
                     bool paper_form) {
  const double c11 = (paper_form ? 1.0 / 3.0 : 0.25) * dt * dt * dt;
  const double c12 = 0.5 * dt * dt;
  const double basis_f2 = c11 * c11 + 2.0 * c12 * c12 + dt * dt;
  const double dx = s_hat_x - s_x, dy = s_hat_y - s_y;
  return std::sqrt((dx * dx + dy * dy) * basis_f2);
}

void seed_figures(const Inputs& in, FigureSet& out) {
  const auto& l = in.layout();
  if (in.raw.empty()) {
    out.omitted.push_back(
        "The seed paper's Figs. 2-6 are omitted: the campaign recorded no raw runs "
        "(raw/run_NNNN.csv).");
    return;
  }
  // The seed scenario's layout (campaign_format.hpp): two axes, one S_v and one raw
  // acceleration error per axis.
  if (l.parameters.size() != kAxes.size() || l.raw_extra.size() != kAxes.size()) {
    out.omitted.push_back(fmt::format(
        "The seed paper's Figs. 2-6 are omitted: this seed campaign has {} parameters and {} "
        "raw extra columns, not one per axis.",
        l.parameters.size(), l.raw_extra.size()));
    return;
  }
  for (const SeedState& spec : kStateFigures)
    for (const char* ax : kAxes)
      if (std::find(l.states.begin(), l.states.end(), fmt::format("{}_{}", spec.q, ax)) ==
          l.states.end()) {
        out.omitted.push_back(fmt::format(
            "The seed paper's Figs. 2-6 are omitted: this seed campaign has no state {}_{}.",
            spec.q, ax));
        return;
      }
  state_figures(in, out);
  qa_figure(in, out);
}

}  // namespace cmkf::reports::detail
