#include "figures.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <boost/math/distributions/normal.hpp>
#include <cmath>
#include <map>
#include <set>
#include <stdexcept>

#include "cmkf/verification/statistics.hpp"
#include "columns.hpp"

namespace cmkf::reports::detail {

namespace {

namespace c = columns;
namespace ids = figure_ids;

const std::string kTime = "time [s]";

struct StateInfo {
  std::string_view quantity;  // "position"
  std::string_view unit;      // "m"
};

StateInfo state_info(char q) {
  switch (q) {
    case 'r':
      return {"position", "m"};
    case 'v':
      return {"velocity", "m/s"};
    default:
      return {"bias", "m/s²"};
  }
}

std::string pct(double confidence) {
  // 0.99 -> "99 %", 0.995 -> "99.5 %"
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

// Per-row two-sided region of an N-run average of chi2(dof) values; N may vary between rows
// (e.g. a merged shard with fewer runs), so it is evaluated per distinct N.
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

// ---------------------------------------------------------------------------------------------
// Seed figures 2-6 (one run / 20 runs)
// ---------------------------------------------------------------------------------------------

void seed_state_figures(const Inputs& in, FigureSet& out) {
  const RawRun& run = in.raw.front();
  const auto& t = run.cols.at(std::string(c::kRawT));
  struct Spec {
    const char* id;
    char q;
    const char* seed_fig;
  };
  for (const Spec spec : {Spec{ids::kPosition, 'r', "Fig. 2"}, Spec{ids::kVelocity, 'v', "Fig. 3"},
                          Spec{ids::kBias, 'b', "Fig. 4"}}) {
    const StateInfo info = state_info(spec.q);
    Figure fig(spec.id, 1, 2);
    for (std::size_t a = 0; a < 2; ++a) {
      const std::string s = fmt::format("{}_{}", spec.q, c::kAxes[a]);
      const auto err = diff(run.cols.at(c::raw_est(s)), run.cols.at(c::raw_true(s)));
      const auto sd3 = scaled(run.cols.at(c::raw_sd(s)), 3.0);
      Plot& p = fig.panel(0, a);
      p.set_title(fmt::format("{} {}", c::kAxes[a], info.quantity));
      p.set_x_axis({kTime});
      p.set_y_axis({fmt::format("{} {} error [{}]", c::kAxes[a], info.quantity, info.unit)});
      // The bounds are drawn over the error: a dense error trace would hide a band below it.
      p.add_line(t, err, {.legend = "estimate − truth", .color = Color::kBlue, .width = 0.8});
      p.add_line(t, sd3, {.legend = "±3σ (filter)", .color = Color::kVermillion, .width = 1.4});
      p.add_line(t, scaled(sd3, -1.0), {.color = Color::kVermillion, .width = 1.4});
      p.add_hline(0.0, {.color = Color::kBlack, .dash = Dash::kDotted, .width = 0.8});
    }
    fig.set_caption(fmt::format(
        "{}: {} estimation error (estimate minus truth) against time for both axes, with the "
        "filter's own ±3σ bounds (3 × its reported standard deviation). This is the seed "
        "paper's {}. A correct filter keeps the error inside the band almost all the time "
        "(about 99.7 % of steps for a Gaussian error), centred on zero with no trend; long "
        "excursions outside mean the filter is overconfident there (typically at the start, "
        "while the S_v estimate converges), and a band much wider than the error means it is "
        "pessimistic.",
        raw_label(run), info.quantity, spec.seed_fig));
    std::string title = fmt::format("{} estimation error with ±3σ bounds, one run (seed {})",
                                    info.quantity, spec.seed_fig);
    title[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(title[0])));
    out.figures.push_back({FigureGroup::kSeed, std::move(fig), title, 960.0, 280.0});
  }

  // Fig. 5: acceleration estimation error. The band assumes the error of the bias-corrected
  // increment, a_hat - a = nu/T + (b - b_hat): variance S_v/T + sd_b^2 (the note, section 1),
  // with the filter's own S_v estimate and bias sd.
  Figure fig(ids::kAcceleration, 1, 2);
  const bool have_dt = std::isfinite(in.campaign.dt) && in.campaign.dt > 0.0;
  for (std::size_t a = 0; a < 2; ++a) {
    const auto ax = c::kAxes[a];
    const auto& err = run.cols.at(c::raw_acc_err(ax));
    Plot& p = fig.panel(0, a);
    p.set_title(fmt::format("{} acceleration", ax));
    p.set_x_axis({kTime});
    p.set_y_axis({fmt::format("{} acceleration error [m/s²]", ax)});
    if (have_dt) {
      const auto& sv = run.cols.at(c::raw_sv(ax));
      const auto& sdb = run.cols.at(c::raw_sd(fmt::format("b_{}", ax)));
      std::vector<double> hi(t.size()), lo(t.size());
      for (std::size_t i = 0; i < t.size(); ++i) {
        hi[i] = 3.0 * std::sqrt(sv[i] / in.campaign.dt + sdb[i] * sdb[i]);
        lo[i] = -hi[i];
      }
      p.add_line(t, err, {.legend = "estimate − truth", .color = Color::kBlue, .width = 0.8});
      p.add_line(t, hi, {.legend = "±3σ predicted", .color = Color::kVermillion, .width = 1.4});
      p.add_line(t, lo, {.color = Color::kVermillion, .width = 1.4});
    } else {
      p.add_line(t, err, {.legend = "estimate − truth", .color = Color::kBlue, .width = 0.8});
    }
    p.add_hline(0.0, {.color = Color::kBlack, .dash = Dash::kDotted, .width = 0.8});
  }
  fig.set_caption(fmt::format(
      "{}: error of the estimated acceleration (bias-corrected accelerometer output minus the "
      "true acceleration) for both axes (seed Fig. 5).{} It is dominated by the sensor's white "
      "noise, so a correct filter shows a zero-mean, trend-free noise band whose width stays "
      "constant once the bias estimate has settled.",
      raw_label(run),
      have_dt ? " The band is ±3 √(Ŝ_v/T + σ_b²): the white-noise part S_v/T with the filter's "
                "own S_v estimate, plus its bias variance."
              : " (No ±3σ band: the sample time dt is not recorded in campaign.json.)"));
  out.figures.push_back({FigureGroup::kSeed, std::move(fig),
                         "Acceleration estimation error, one run (seed Fig. 5)", 960.0, 280.0});
}

void qa_figure(const Inputs& in, FigureSet& out) {
  const double dt = in.campaign.dt;
  const auto sv = in.campaign.truth_sv;
  if (!(std::isfinite(dt) && dt > 0.0) || !std::isfinite(sv[0]) || !std::isfinite(sv[1])) {
    out.omitted.push_back(
        "Seed Fig. 6 (Q_a error norm) is omitted: campaign.json does not record config.dt and "
        "config.truth.S_v.");
    return;
  }
  const bool paper = in.campaign.qa_form == "paper";
  Figure fig(ids::kQaError);
  Plot& p = fig.panel();
  p.set_x_axis({kTime});
  p.set_y_axis({"‖Q̂_a − Q_a‖_F [m²/s²]", Scale::kLog10});
  p.set_legend(LegendPosition::kNone);
  for (const auto& run : in.raw) {
    const auto& t = run.cols.at(std::string(c::kRawT));
    const auto& sx = run.cols.at(c::raw_sv("x"));
    const auto& sy = run.cols.at(c::raw_sv("y"));
    std::vector<double> norm(t.size());
    for (std::size_t i = 0; i < t.size(); ++i)
      norm[i] = qa_error_norm(sx[i], sy[i], sv[0], sv[1], dt, paper);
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
      in.campaign.qa_form.empty() ? " (qa_form not recorded: the note's T³/4 assumed)" : ""));
  out.figures.push_back(
      {FigureGroup::kSeed, std::move(fig),
       fmt::format("Q_a estimation error norm, {} runs (seed Fig. 6)", in.raw.size()), 960.0,
       340.0});
}

// ---------------------------------------------------------------------------------------------
// Monte Carlo consistency
// ---------------------------------------------------------------------------------------------

void consistency_figures(const Inputs& in, const FigureSettings& st, FigureSet& out) {
  const auto t = in.ensemble.col(std::string(c::kEnsT));
  const auto runs = in.ensemble.col(std::string(c::kEnsRuns));
  const std::string conf = pct(1.0 - st.alpha);
  const std::string nrun = runs_text(runs);

  struct Spec {
    const char* id;
    std::string_view column;
    int dof;
    const char* name;
    const char* what;
  };
  for (const Spec spec :
       {Spec{ids::kNees, c::kEnsNees, c::kStateDim, "NEES", "normalised estimation error squared"},
        Spec{ids::kNis, c::kEnsNis, c::kMeasurementDim, "NIS", "normalised innovation squared"}}) {
    std::vector<double> lo, hi;
    chi2_band(runs, spec.dof, st.alpha, lo, hi);
    Figure fig(spec.id);
    Plot& p = fig.panel();
    p.set_x_axis({kTime});
    p.set_y_axis({fmt::format("Monte Carlo average {} [–]", spec.name), Scale::kLog10});
    p.add_band(t, lo, hi,
               {.legend = fmt::format("{} region of a {}-run average", conf, nrun),
                .color = Color::kBluishGreen,
                .opacity = 0.25,
                .outline = true});
    p.add_line(
        t, in.ensemble.col(std::string(spec.column)),
        {.legend = fmt::format("average {}", spec.name), .color = Color::kBlue, .width = 1.0});
    p.add_hline(spec.dof, {.legend = fmt::format("expected value {}", spec.dof),
                           .color = Color::kBlack,
                           .dash = Dash::kDashed,
                           .width = 1.0});
    fig.set_caption(fmt::format(
        "Average over the runs ({}) of the {} ({}) at each recorded step, log scale, with the "
        "two-sided {} acceptance region of an N-run average of χ²({}) values, "
        "[χ²⁻¹(α/2, {}N)/N, χ²⁻¹(1−α/2, {}N)/N], α = {}. A consistent filter stays inside the "
        "band at all but about a fraction α of the steps, scattered rather than clustered, "
        "around the expected value {}. A curve above the band means the filter is "
        "overconfident (its errors are larger than its covariance claims); below means it is "
        "pessimistic. The per-step bands are not adjusted for multiplicity: the pass/fail "
        "decisions are the window tests of the traceability matrix.",
        nrun, spec.what, spec.name, conf, spec.dof, spec.dof, spec.dof, shortest(st.alpha),
        spec.dof));
    out.figures.push_back({FigureGroup::kConsistency, std::move(fig),
                           fmt::format("Monte Carlo average {} with its χ² region", spec.name),
                           960.0, 340.0});
  }

  // Per-component normalised errors e_i^2 / P_ii: chi2(1) each.
  {
    std::vector<double> lo, hi;
    chi2_band(runs, 1, st.alpha, lo, hi);
    Figure fig(ids::kNeesComponents, 2, 3);
    for (std::size_t k = 0; k < c::kStates.size(); ++k) {
      const auto s = c::kStates[k];
      const StateInfo info = state_info(s[0]);
      Plot& p = fig.panel(k / 3, k % 3);
      p.set_title(fmt::format("{} {} ({})", s[2], info.quantity, s));
      p.set_x_axis({kTime});
      p.set_y_axis({"average e²/σ² [–]", Scale::kLog10});
      p.set_legend(k == 0 ? LegendPosition::kAuto : LegendPosition::kNone);
      p.add_band(t, lo, hi,
                 {.legend = fmt::format("{} region", conf),
                  .color = Color::kBluishGreen,
                  .opacity = 0.25,
                  .outline = true});
      p.add_line(t, in.ensemble.col(c::ens_nees_comp(s)),
                 {.legend = "average", .color = Color::kBlue, .width = 0.9});
      p.add_hline(1.0, {.color = Color::kBlack, .dash = Dash::kDashed, .width = 0.8});
    }
    fig.set_caption(fmt::format(
        "Per-component normalised estimation error: the average over the runs ({}) of "
        "e_i²/P_ii for each of the six states, log scale, with the {} region of an N-run "
        "average of χ²(1) values. It shows which state the filter is inconsistent about: for a "
        "correct filter every panel hovers around 1 inside the band; a panel above the band "
        "marks a state whose uncertainty the filter underestimates.",
        nrun, conf));
    out.figures.push_back({FigureGroup::kConsistency, std::move(fig),
                           "Per-component normalised estimation errors", 960.0, 250.0});
  }

  // Window averages from blocks.csv: the quantities the window tests are built on.
  if (!in.blocks) {
    out.omitted.push_back(
        "The per-block window averages figure is omitted: the campaign wrote no blocks.csv.");
    return;
  }
  const Table& b = *in.blocks;
  const auto block = b.col(std::string(c::kBlocksBlock));
  const auto t0 = b.col(std::string(c::kBlocksStart));
  const auto t1 = b.col(std::string(c::kBlocksEnd));
  struct Acc {
    double t0 = kNaN, t1 = kNaN;
    std::vector<double> nees, nis;
  };
  std::map<long, Acc> blocks;
  const auto nees = b.col(std::string(c::kBlocksNees));
  const auto nis = b.col(std::string(c::kBlocksNis));
  for (std::size_t i = 0; i < b.rows(); ++i) {
    Acc& a = blocks[std::lround(block[i])];
    a.t0 = t0[i];
    a.t1 = t1[i];
    if (std::isfinite(nees[i])) a.nees.push_back(nees[i]);
    if (std::isfinite(nis[i])) a.nis.push_back(nis[i]);
  }
  Figure fig(ids::kWindowAverages, 1, 2);
  bool any = false;
  for (std::size_t k = 0; k < 2; ++k) {
    const int dof = k == 0 ? c::kStateDim : c::kMeasurementDim;
    const char* name = k == 0 ? "NEES" : "NIS";
    std::vector<double> bx, blo, bhi, mx, my;
    for (const auto& [id, a] : blocks) {
      const auto& v = k == 0 ? a.nees : a.nis;
      if (v.size() < 2 || !std::isfinite(a.t0) || !std::isfinite(a.t1)) continue;
      verification::TestResult r;
      try {
        r = verification::window_average_test(v, dof, st.alpha);
      } catch (const std::invalid_argument& err) {
        // Data the test refuses (a negative average): not drawn, but said.
        out.warnings.push_back(fmt::format("figure {}: block {} of blocks.csv not drawn: {}",
                                           ids::kWindowAverages, id, err.what()));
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
    p.set_title(fmt::format("{} per block", name));
    p.set_x_axis({kTime});
    // Averages of NEES/NIS are non-negative; the t region's lower end may not be, and is cut
    // at zero so that it does not squash the data.
    p.set_y_axis(
        {fmt::format("mean over runs of the block-average {} [–]", name), Scale::kLinear, 0.0});
    if (mx.empty()) continue;
    any = true;
    p.add_band(bx, blo, bhi,
               {.legend = fmt::format("{} t-region", conf),
                .color = Color::kBluishGreen,
                .opacity = 0.25,
                .outline = true});
    p.add_markers(mx, my, {.legend = "observed", .color = Color::kBlue});
    p.add_hline(dof, {.legend = fmt::format("expected {}", dof),
                      .color = Color::kBlack,
                      .dash = Dash::kDashed,
                      .width = 1.0});
  }
  if (!any) {
    out.omitted.push_back(
        "The per-block window averages figure is omitted: blocks.csv has fewer than two runs "
        "per block.");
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

void whiteness_figure(const Inputs& in, const FigureSettings& st, FigureSet& out) {
  const double z = z_two_sided(st.alpha);
  Figure fig(ids::kWhiteness, 2, 2);
  std::size_t n_min = 0, n_max = 0;
  bool any = false;
  for (std::size_t k = 0; k < c::kFixComponents.size(); ++k) {
    const auto j = c::kFixComponents[k];
    std::vector<double> lags, mean, lo, hi;
    for (int lag = 1; lag <= c::kMaxLag; ++lag) {
      const auto v = in.runs.col(c::runs_rho(j, lag));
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
    Plot& p = fig.panel(k / 2, k % 2);
    const StateInfo info = state_info(j[0]);
    p.set_title(fmt::format("{} {} innovation ({})", j[2], info.quantity, j));
    p.set_x_axis({"lag [steps]", Scale::kLinear, 0.5, c::kMaxLag + 0.5});
    p.set_y_axis({"mean autocorrelation [–]"});
    p.set_legend(k == 0 ? LegendPosition::kAuto : LegendPosition::kNone);
    if (lags.empty()) continue;
    any = true;
    p.add_band(lags, lo, hi,
               {.legend = fmt::format("±z·s/√N ({})", pct(1.0 - st.alpha)),
                .color = Color::kBluishGreen,
                .opacity = 0.25,
                .outline = true});
    p.add_stems(lags, mean, {.legend = "mean over runs", .color = Color::kBlue});
    p.add_hline(0.0, {.color = Color::kBlack, .dash = Dash::kSolid, .width = 0.8});
  }
  if (!any) {
    out.omitted.push_back(
        "The innovation whiteness figure is omitted: runs.csv has fewer than two runs with "
        "autocorrelation values.");
    return;
  }
  fig.set_caption(fmt::format(
      "Innovation whiteness: each run's normalised sample autocorrelation of the innovations of "
      "each measured component at lags 1 to {}, averaged over the runs ({}), with the "
      "two-sided {} bounds ±z s/√N of that mean (z = {:.3f}, s the run-to-run standard "
      "deviation). A correct filter's innovations are white: every stem lies inside its band, "
      "with no pattern across lags. Stems outside mean the innovations are correlated in time, "
      "a sign of a model mismatch (wrong noise levels, a delay or an unmodelled dynamic).",
      c::kMaxLag,
      n_min == n_max ? fmt::format("N = {}", n_min) : fmt::format("N = {} to {}", n_min, n_max),
      pct(1.0 - st.alpha), z));
  out.figures.push_back(
      {FigureGroup::kWhiteness, std::move(fig), "Innovation autocorrelation by lag", 960.0, 250.0});
}

// ---------------------------------------------------------------------------------------------
// S_v convergence
// ---------------------------------------------------------------------------------------------

const ConvergenceAxis* find_axis(const Evidence& e, std::string_view axis) {
  for (const auto& a : e.axes)
    if (a.axis == axis) return &a;
  return nullptr;
}

void sv_figures(const Inputs& in, FigureSet& out) {
  const auto t = in.ensemble.col(std::string(c::kEnsT));
  const double t_end = t.empty() ? 0.0 : *std::max_element(t.begin(), t.end());
  constexpr double kFunnelConfidence = 0.90;  // matches the 5-95 % quantile band
  const double zf = z_two_sided(1.0 - kFunnelConfidence);
  const auto& e = in.evidence;
  bool funnel_drawn = false;

  Figure fig(ids::kSv, 1, 2);
  for (std::size_t a = 0; a < 2; ++a) {
    const auto ax = c::kAxes[a];
    const double truth =
        std::isfinite(in.campaign.truth_sv[a]) ? in.campaign.truth_sv[a] : e.sv_true[a];
    const auto q05 = in.ensemble.col(c::ens_sv_q05(ax));
    const auto q95 = in.ensemble.col(c::ens_sv_q95(ax));
    const auto mean = in.ensemble.col(c::ens_sv_mean(ax));
    const auto q50 = in.ensemble.col(c::ens_sv_q50(ax));
    Plot& p = fig.panel(0, a);
    p.set_title(fmt::format("S_v, {} axis", ax));
    p.set_x_axis({kTime});
    // The first seconds are dominated by the estimator's start-up; the y range is set by the
    // rest (clipped values are drawn at the frame).
    double ymax = std::isfinite(truth) ? 2.0 * truth : 0.0;
    for (std::size_t i = 0; i < t.size(); ++i)
      if (t[i] >= 0.05 * t_end && std::isfinite(q95[i])) ymax = std::max(ymax, 1.05 * q95[i]);
    Axis y{"S_v estimate [m²/s³]"};
    if (ymax > 0.0) {
      y.min = 0.0;
      y.max = ymax;
    }
    p.set_y_axis(y);
    p.add_band(t, q05, q95,
               {.legend = "5–95 % of runs", .color = Color::kSkyBlue, .opacity = 0.35});
    p.add_line(t, mean, {.legend = "mean over runs", .color = Color::kBlue, .width = 1.4});
    p.add_line(t, q50,
               {.legend = "median", .color = Color::kBlue, .dash = Dash::kDashed, .width = 1.0});
    if (const auto* conv = find_axis(e, ax); conv && std::isfinite(truth) &&
                                             conv->predicted_sd.size() == e.checkpoints.size() &&
                                             !e.checkpoints.empty()) {
      std::vector<double> fx, flo, fhi;
      for (std::size_t k = 0; k < e.checkpoints.size(); ++k) {
        if (!std::isfinite(conv->predicted_sd[k])) continue;
        fx.push_back(e.checkpoints[k]);
        flo.push_back(truth - zf * conv->predicted_sd[k]);
        fhi.push_back(truth + zf * conv->predicted_sd[k]);
      }
      if (!fx.empty()) {
        funnel_drawn = true;
        p.add_band(fx, flo, fhi,
                   {.legend = "predicted 90 % spread",
                    .color = Color::kVermillion,
                    .opacity = 0.08,
                    .outline = true,
                    .outline_width = 1.2});
      }
    }
    if (std::isfinite(truth))
      p.add_hline(truth, {.legend = "true S_v", .color = Color::kBlack, .dash = Dash::kDashed});
  }
  fig.set_caption(fmt::format(
      "Estimates of the accelerometer's velocity-random-walk intensity S_v against time: mean "
      "and median over the runs, and the band holding the middle 90 % of runs (5 % and 95 % "
      "quantiles, ensemble.csv).{} A correct estimator's mean converges to the true value "
      "(dashed line) and its band narrows like 1/√t, staying inside the predicted funnel; a "
      "band wider than the funnel means the estimator is noisier than its theory, a mean off "
      "the truth means it is biased.",
      funnel_drawn ? " The funnel is the true value ± 1.645 times the predicted asymptotic "
                     "standard deviation of the estimate at the checkpoints (evidence.json: "
                     "the note's Omega prediction for the seed estimator, the Cramér-Rao bound "
                     "for the efficient \"ml\" estimator), i.e. where 90 % of the runs should "
                     "lie."
                   : " (No predicted funnel: evidence.json has no convergence predictions.)"));
  out.figures.push_back({FigureGroup::kConvergence, std::move(fig),
                         "S_v estimates against time with the predicted funnel", 960.0, 320.0});

  // RMS error against the predicted standard deviation at the checkpoints.
  if (e.checkpoints.empty() || e.axes.empty()) {
    out.omitted.push_back(
        "The convergence-rate and exceedance figures are omitted: evidence.json has no "
        "convergence section.");
    return;
  }
  Figure conv(ids::kSvConvergence, 1, 2);
  bool any_rms = false;
  for (std::size_t a = 0; a < 2; ++a) {
    const auto ax = c::kAxes[a];
    Plot& p = conv.panel(0, a);
    p.set_title(fmt::format("S_v, {} axis", ax));
    p.set_x_axis({"checkpoint time [s]", Scale::kLog10});
    p.set_y_axis({"error of the S_v estimate [m²/s³]", Scale::kLog10});
    const auto* ca = find_axis(e, ax);
    if (!ca) continue;
    if (ca->predicted_sd.size() == e.checkpoints.size())
      p.add_line(e.checkpoints, ca->predicted_sd,
                 {.legend = "predicted standard deviation", .color = Color::kVermillion});
    if (ca->rms_error.size() == e.checkpoints.size()) {
      any_rms = true;
      p.add_markers(e.checkpoints, ca->rms_error,
                    {.legend = "observed RMS error over runs", .color = Color::kBlue});
    }
  }
  if (any_rms) {
    conv.set_caption(
        "Convergence rate: root-mean-square error of the S_v estimate over the runs at each "
        "checkpoint (markers) and the predicted asymptotic standard deviation (line), log-log "
        "scales. For a correct, unbiased estimator the markers follow the line, falling with "
        "slope −1/2 (error ∝ 1/√t); markers above the line mean the estimator is noisier or "
        "more biased than predicted.");
    out.figures.push_back({FigureGroup::kConvergence, std::move(conv),
                           "RMS error of S_v against the predicted standard deviation", 960.0,
                           300.0});
  }

  Figure ex(ids::kExceedance, 1, 2);
  bool any_ex = false;
  std::set<std::string> eps_text;
  for (std::size_t a = 0; a < 2; ++a) {
    const auto ax = c::kAxes[a];
    Plot& p = ex.panel(0, a);
    p.set_title(fmt::format("S_v, {} axis", ax));
    p.set_x_axis({"checkpoint time [s]"});
    p.set_y_axis({"P(|Ŝ_v − S_v| > ε) [–]", Scale::kLinear, 0.0, 1.0});
    const auto* ca = find_axis(e, ax);
    if (!ca || ca->exceedance.empty()) continue;
    std::vector<double> x, y, lo, hi;
    for (const auto& pt : ca->exceedance) {
      x.push_back(pt.t);
      y.push_back(pt.p);
      lo.push_back(pt.lower);
      hi.push_back(pt.upper);
      if (std::isfinite(pt.epsilon)) eps_text.insert(shortest(pt.epsilon));
    }
    any_ex = true;
    p.add_line(x, y, {.color = Color::kBlue, .dash = Dash::kDotted, .width = 0.8});
    p.add_errorbars(x, y, lo, hi, {.legend = "observed with interval", .color = Color::kBlue});
  }
  if (any_ex) {
    std::string eps;
    for (const auto& s : eps_text) eps += (eps.empty() ? "" : ", ") + s;
    ex.set_caption(fmt::format(
        "Convergence in probability: fraction of runs whose S_v estimate is further than ε "
        "from the truth at each checkpoint (ε = {} m²/s³), with its exact Clopper-Pearson "
        "interval (evidence.json). A consistent estimator drives this probability towards "
        "zero as time grows; a fraction that stays high means the estimate does not "
        "converge at the rate required.",
        eps.empty() ? "not recorded" : eps));
    out.figures.push_back({FigureGroup::kConvergence, std::move(ex),
                           "Exceedance probability of the S_v estimate at the checkpoints", 960.0,
                           280.0});
  }
}

// ---------------------------------------------------------------------------------------------
// Power study
// ---------------------------------------------------------------------------------------------

void power_figures(const Inputs& in, FigureSet& out) {
  const Power& pw = *in.power;
  std::vector<std::string> order;  // classes in first-appearance order
  for (const auto& pc : pw.classes)
    if (std::find(order.begin(), order.end(), pc.cls) == order.end()) order.push_back(pc.cls);
  if (order.empty()) {
    out.omitted.push_back("The power figure is omitted: power/power.json lists no fault classes.");
    return;
  }
  constexpr std::size_t kCols = 2, kMaxRows = 4, kPerFigure = kCols * kMaxRows;
  for (std::size_t first = 0; first < order.size(); first += kPerFigure) {
    const std::size_t n = std::min(kPerFigure, order.size() - first);
    const std::size_t cols = std::min(kCols, n);
    const std::size_t rows = (n + cols - 1) / cols;
    const std::string id = first == 0 ? std::string(ids::kPower)
                                      : fmt::format("{}-{}", ids::kPower, first / kPerFigure + 1);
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
      Plot& p = fig.panel(k / cols, k % cols);
      p.set_title(cls);
      p.set_x_axis({"fault magnitude (see the power table)"});
      p.set_y_axis({"detection probability [–]", Scale::kLinear, 0.0, 1.0});
      p.set_legend(k == 0 ? LegendPosition::kAuto : LegendPosition::kNone);
      p.add_line(x, y, {.color = Color::kBlue, .width = 1.0});
      p.add_errorbars(x, y, lo, hi, {.legend = "detection rate", .color = Color::kBlue});
      if (std::isfinite(pw.fa_rate))
        p.add_hline(pw.fa_rate, {.legend = "false-alarm rate (no fault)",
                                 .color = Color::kVermillion,
                                 .dash = Dash::kDashed,
                                 .width = 1.0});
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

}  // namespace

double qa_error_norm(double s_hat_x, double s_hat_y, double s_x, double s_y, double dt,
                     bool paper_form) {
  const double c11 = (paper_form ? 1.0 / 3.0 : 0.25) * dt * dt * dt;
  const double c12 = 0.5 * dt * dt;
  const double basis_f2 = c11 * c11 + 2.0 * c12 * c12 + dt * dt;
  const double dx = s_hat_x - s_x, dy = s_hat_y - s_y;
  return std::sqrt((dx * dx + dy * dy) * basis_f2);
}

const char* group_title(FigureGroup g) {
  switch (g) {
    case FigureGroup::kConsistency:
      return "Filter consistency (Monte Carlo NEES and NIS)";
    case FigureGroup::kWhiteness:
      return "Innovation whiteness";
    case FigureGroup::kConvergence:
      return "Convergence of the S_v estimate";
    case FigureGroup::kSeed:
      return "The seed paper's figures (single run and 20 runs)";
    case FigureGroup::kPower:
      return "Power study";
  }
  return "";
}

FigureSet build_figures(const Inputs& in, const FigureSettings& settings) {
  FigureSet out;
  // The order of the issue: the seed paper's figures, consistency, whiteness, convergence, power.
  if (in.raw.empty()) {
    out.omitted.push_back(
        "The seed paper's Figs. 2-6 are omitted: the campaign recorded no raw runs "
        "(raw/run_NNNN.csv).");
  } else {
    seed_state_figures(in, out);
    qa_figure(in, out);
  }
  consistency_figures(in, settings, out);
  whiteness_figure(in, settings, out);
  sv_figures(in, out);
  if (in.power) power_figures(in, out);
  return out;
}

}  // namespace cmkf::reports::detail
