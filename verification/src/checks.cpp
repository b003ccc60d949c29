#include "checks.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <boost/math/distributions/binomial.hpp>
#include <boost/math/distributions/chi_squared.hpp>
#include <boost/math/distributions/normal.hpp>
#include <cmath>
#include <cstdint>

#include "cmkf/format/input_error.hpp"
#include "sample_moments.hpp"

namespace cmkf::verification {

void CheckSink::test(const io::Requirement& r, std::string id, std::string window,
                     std::string_view figure, std::function<TestResult(double)> eval) {
  PendingCheck p;
  p.eval = std::move(eval);
  p.id = std::move(id);
  p.requirement = r.id;
  p.window = std::move(window);
  p.figure = std::string(figure);
  pending.push_back(std::move(p));
}

void CheckSink::not_verified(const io::Requirement& r, std::string id, std::string window,
                             const std::string& why) {
  skip(r, std::move(id), std::move(window), "not verified: " + why, true);
}

void CheckSink::not_applicable(const io::Requirement& r, std::string id, std::string window,
                               const std::string& why) {
  skip(r, std::move(id), std::move(window), "not applicable: " + why, false);
}

void CheckSink::skip(const io::Requirement& r, std::string id, std::string window, std::string note,
                     bool not_verified) {
  io::CheckResult c;
  c.id = std::move(id);
  c.requirement = r.id;
  c.applicable = false;
  c.not_verified = not_verified;
  c.passed = true;
  c.window = std::move(window);
  c.note = std::move(note);
  skipped.push_back(std::move(c));
}

namespace {

const io::CampaignLayout& layout(const CheckInput& in) { return in.data.info.layout; }

// ---- divergent runs ------------------------------------------------------------------------

// The rejection of a statistic that is undefined because runs diverged (docs/math.md,
// "Divergent runs"): a filter whose covariance or error stops being finite is inconsistent, so
// the check fails with p = 0. Evaluating it on the runs that survived would hide the divergence;
// refusing the campaign would leave no verdict at all.
TestResult diverged_result(const std::vector<int>& runs, int total, const std::string& what) {
  TestResult t;
  t.name = "divergence";
  t.statistic = static_cast<double>(runs.size());
  t.lower = t.upper = 0.0;
  t.p_value = 0.0;
  t.passed = false;
  std::string list;
  for (std::size_t k = 0; k < runs.size() && k < 10; ++k)
    list += fmt::format("{}{}", k ? ", " : "", runs[k]);
  if (runs.size() > 10) list += ", ...";
  t.note =
      fmt::format("{} undefined: {} of {} runs diverged (runs {}); a consistent filter has none",
                  what, runs.size(), total, list);
  return t;
}

// Adds the test `eval` on the per-run values v, or, when some are undefined (only a run that
// diverged can have one: campaign_data.hpp), its rejection for divergence.
void test_runs(CheckSink& out, const io::Requirement& r, std::string id, std::string window,
               std::string_view figure, const CheckInput& in, const std::vector<double>& v,
               const std::string& what, std::function<TestResult(double)> eval) {
  std::vector<int> undefined;
  for (std::size_t k = 0; k < v.size(); ++k)
    if (!std::isfinite(v[k])) undefined.push_back(static_cast<int>(k));
  if (!undefined.empty()) {
    const TestResult t = diverged_result(undefined, in.data.run_count(), what);
    eval = [t](double) { return t; };
  }
  out.test(r, std::move(id), std::move(window), figure, std::move(eval));
}

// ---- NEES and NIS --------------------------------------------------------------------------

// Per-run window averages of the NEES (n dof) or NIS (m dof): independent across runs, so
// window_average_test is valid however correlated the steps are (docs/math.md, "Window
// averages across runs").
// blocks.csv's averages cover whole blocks: a window that holds none cannot be tested on
// these blocks (a campaign with shorter blocks, campaign.block, would serve it): why, or empty.
std::optional<std::string> no_whole_block(const Window& w, const CheckInput& in) {
  const io::CsvTable& b = in.data.blocks;
  const std::size_t i0 = io::column(b, "t_start"), i1 = io::column(b, "t_end");
  const double tol = 0.5 * in.data.info.dt;
  for (const auto& row : b.rows)
    if (row[i0] >= w.start - tol && row[i1] <= w.end + tol) return std::nullopt;
  const double block = b.rows.empty() ? 0.0 : b.rows.front()[i1] - b.rows.front()[i0];
  return fmt::format(
      "window {} holds no whole block of the campaign's blocks.csv (blocks of "
      "{:g} s): a campaign with shorter blocks (campaign.block) would serve it",
      w.text, block);
}

// How far an adaptive filter's estimate of theta may move a statistic's mean: the band
// kAdaptiveMargin |1/2 tr(H Sigma)| around the dof (adaptive_null.hpp; docs/math.md, "The
// adaptive filter's null"); statistic: 0 the NEES, 1 + i state i's component, -1 the NIS.
struct NullBand {
  double margin = 0.0;
  std::string note;  ///< for the test's note (empty for a filter that does not adapt)
};
NullBand null_band(const CheckInput& in, double start, double end, int statistic) {
  NullBand s;
  if (!in.data.info.adaptive) return s;
  const auto inf = inflation(in.null, in.prediction, start, end);
  if (!inf) {
    s.note = fmt::format("; adaptive filter, tested without a band for its estimate's error ({})",
                         in.null.missing);
    return s;
  }
  const double e = statistic == 0  ? inf->nees
                   : statistic < 0 ? inf->nis
                                   : inf->components(statistic - 1);
  s.margin = kAdaptiveMargin * std::abs(e);
  s.note = fmt::format(
      "; adaptive filter: null mean within +-{:.4g} of the dof ({} x the effect 1/2 tr(H Sigma) "
      "= {:.4g} of its estimate's error, docs/math.md, \"The adaptive filter's null\")",
      s.margin, kAdaptiveMargin, e);
  return s;
}

// The window-average t-test of the composite null |mean - dof| <= margin: its p-value is the
// one at the band's nearer edge (1 inside), its region the band widened by the t half-width.
TestResult banded_window_test(const std::vector<double>& v, int dof, const NullBand& band,
                              double al) {
  TestResult t = window_average_test(v, dof, al);  // validates the values
  if (band.margin > 0.0) {
    const double lo = dof - band.margin, hi = dof + band.margin;
    const TestResult edge = detail::one_sample_t_test(v, std::clamp(t.statistic, lo, hi), al);
    const double half = edge.upper - std::clamp(t.statistic, lo, hi);
    t.p_value = edge.p_value;
    t.lower = lo - half;
    t.upper = hi + half;
    t.passed = t.statistic >= t.lower && t.statistic <= t.upper;
  }
  t.note += band.note;
  return t;
}

// The Monte Carlo chi-square test at a step with the band: the average is c chi2(N dof) / N for
// some c in [1 - margin / dof, 1 + margin / dof]; the p-value is the largest over that range
// (1 where the average over c can be the median).
TestResult banded_chi2_test(double avg, int N, int dof, const NullBand& band, double al) {
  TestResult t = mc_average_chi2_test(avg, N, dof, al);
  if (band.margin > 0.0) {
    const double c_lo = std::max(0.5, 1.0 - band.margin / dof), c_hi = 1.0 + band.margin / dof;
    const double median =
        boost::math::median(boost::math::chi_squared_distribution<>(static_cast<double>(N) * dof)) /
        N;
    const double u = std::clamp(median, avg / c_hi, avg / c_lo);
    t.p_value = mc_average_chi2_test(u, N, dof, al).p_value;
    t.lower *= c_lo;
    t.upper *= c_hi;
    t.passed = avg >= t.lower && avg <= t.upper;
  }
  t.note += band.note;
  return t;
}

void window_average(const io::Requirement& r, const Window& w, const CheckInput& in, CheckSink& out,
                    const char* column, int dof, std::string_view figure, int statistic) {
  if (const auto why = no_whole_block(w, in)) {
    out.not_verified(r, r.id + "." + w.id, w.text, *why);
    return;
  }
  auto v = window_averages(in.data, column, w.start, w.end);
  const NullBand band = null_band(in, w.start, w.end, statistic);
  test_runs(out, r, r.id + "." + w.id, w.text, figure, in, v, column,
            [v, dof, band](double al) { return banded_window_test(v, dof, band, al); });
}
void nees_window(const io::Requirement& r, const Window& w, const CheckInput& in, CheckSink& out) {
  window_average(r, w, in, out, "nees_avg", layout(in).n(), io::figure::kNees, 0);
}
void nis_window(const io::Requirement& r, const Window& w, const CheckInput& in, CheckSink& out) {
  window_average(r, w, in, out, "nis_avg", layout(in).m(), io::figure::kNis, -1);
}

// Every state's normalised squared error e_i^2 / P_ii: mean 1 under consistency.
void nees_components(const io::Requirement& r, const Window& w, const CheckInput& in,
                     CheckSink& out) {
  if (const auto why = no_whole_block(w, in)) {
    out.not_verified(r, r.id + "." + w.id, w.text, *why);
    return;
  }
  int i = 0;
  for (const auto& s : layout(in).states) {
    const std::string column = io::col::nees_comp_avg(s);
    auto v = window_averages(in.data, column, w.start, w.end);
    const NullBand band = null_band(in, w.start, w.end, 1 + i++);
    test_runs(out, r, fmt::format("{}.{}.{}", r.id, s, w.id), w.text, io::figure::kNeesComponents,
              in, v, column, [v, band](double al) { return banded_window_test(v, 1, band, al); });
  }
}

// The Monte Carlo average at each checkpoint inside the window: N runs x dof chi-square
// (docs/math.md, "Monte Carlo chi-square at steps"). Between measurements (k > 1) there is no
// innovation, hence no NIS: a method reason, unlike a row or value that is missing.
void steps(const io::Requirement& r, const Window& w, const CheckInput& in, CheckSink& out,
           bool nees) {
  const CampaignData& d = in.data;
  const double dt = d.info.dt;
  const std::string name = nees ? "nees_mean" : "nis_mean";
  const std::size_t col = io::column(d.ensemble, name), step_col = io::column(d.ensemble, "step");
  const int dof = nees ? layout(in).n() : layout(in).m();
  const int N = d.run_count();
  for (double t : d.checkpoints) {
    if (t < w.start - 0.5 * dt || t > w.end + 0.5 * dt) continue;
    const std::string id = fmt::format("{}.t{:g}", r.id, t);
    const std::size_t row = ensemble_row(d, t);
    const double step = d.ensemble.rows[row][step_col];
    if (!nees && std::fmod(step, static_cast<double>(d.info.measure_every)) != 0.0) {
      out.not_applicable(r, id, w.text,
                         fmt::format("no measurement at t = {:g} s (one every {} steps)", t,
                                     d.info.measure_every));
      continue;
    }
    const double avg = d.ensemble.rows[row][col];
    const NullBand band = null_band(in, t, t, nees ? 0 : -1);
    std::function<TestResult(double)> eval = [avg, N, dof, band](double al) {
      return banded_chi2_test(avg, N, dof, band, al);
    };
    if (!std::isfinite(avg)) {
      // The ensemble mean includes every run: undefined once one has diverged.
      const auto lost = d.diverged_runs(t + 0.5 * dt);
      if (lost.empty())
        throw io::InputError(d.ensemble.path, d.ensemble.lines[row],
                             fmt::format("{} is undefined at the checkpoint t = {:g} s", name, t));
      const TestResult res = diverged_result(lost, N, name);
      eval = [res](double) { return res; };
    }
    out.test(r, id, fmt::format("t = {:g} s", t), nees ? io::figure::kNees : io::figure::kNis,
             std::move(eval));
  }
}
void nees_steps(const io::Requirement& r, const Window& w, const CheckInput& in, CheckSink& out) {
  steps(r, w, in, out, true);
}
void nis_steps(const io::Requirement& r, const Window& w, const CheckInput& in, CheckSink& out) {
  steps(r, w, in, out, false);
}

// ---- innovations -------------------------------------------------------------------------

// Per-run time-averaged autocorrelation of each normalised innovation component at lags
// 1..lags (runs.csv rho_j_L): mean zero across runs for white innovations (docs/math.md,
// "Whiteness").
void whiteness(const io::Requirement& r, const Window& w, const CheckInput& in, CheckSink& out) {
  for (const auto& j : layout(in).measurements)
    for (int L = 1; L <= layout(in).lags; ++L) {
      const std::string column = io::col::rho(j, L);
      auto v = run_column(in.data, column);
      test_runs(out, r, fmt::format("{}.{}.lag{}", r.id, j, L), w.text, io::figure::kWhiteness, in,
                v, column, [v](double al) { return mean_test(v, 0.0, al); });
    }
}

// Per-run sample kurtosis n sum w^4 / (sum w^2)^2 of each normalised innovation component over
// the whiteness window. Under white N(0, 1) innovations (w_i^2 / sum w^2) is Dirichlet(1/2, ...,
// 1/2), so its exact mean is 3n / (n + 2) and its exact variance
// n^2 (9n + 96) / ((n + 2)(n + 4)(n + 6)) - 9 n^2 / (n + 2)^2; the per-run values are independent
// across runs, so a z-test of their mean with that variance is valid. A t-test would estimate
// the spread instead, and a heavy-tailed noise, whose few extreme runs widen it, would hide
// (docs/math.md, "Kurtosis"). A variance mis-scaling alone does not move the statistic (the
// ratio is scale-free), which keeps this check about shape.
void kurtosis(const io::Requirement& r, const Window& w, const CheckInput& in, CheckSink& out) {
  const auto n_col = run_column(in.data, "white_steps");
  const double n = n_col.empty() ? 0.0 : n_col.front();
  for (std::size_t k = 0; k < n_col.size(); ++k)
    if (!(n_col[k] == n && n > 0.0))
      throw io::InputError(in.data.runs.path, in.data.runs.lines[k],
                           "white_steps must be positive and the same in every run");
  const double expected = 3.0 * n / (n + 2.0);
  const double variance =
      n * n * (9.0 * n + 96.0) / ((n + 2.0) * (n + 4.0) * (n + 6.0)) - expected * expected;
  for (const auto& j : layout(in).measurements) {
    const std::string column = io::col::kurt(j);
    auto v = run_column(in.data, column);
    test_runs(out, r, fmt::format("{}.{}", r.id, j), w.text, io::figure::kWhiteness, in, v, column,
              [v, expected, variance](double al) {
                return mean_known_variance_test(v, expected, variance, al);
              });
  }
}

// ---- noise parameters --------------------------------------------------------------------

// Calls `each(i, name, truth, id)` for every estimated parameter, or records why the
// requirement does not apply to this filter; `each` may use the last checkpoint.
template <typename F>
void for_each_parameter(const io::Requirement& r, const Window& w, const CheckInput& in,
                        CheckSink& out, F&& each) {
  const io::CampaignInfo& c = in.data.info;
  if (c.layout.p() == 0) {
    out.not_applicable(r, r.id, w.text, "the model has no noise parameters");
    return;
  }
  if (!c.adaptive) {
    out.not_applicable(r, r.id, w.text, not_adaptive(c));
    return;
  }
  if (in.data.checkpoints.empty()) {
    out.not_verified(r, r.id, w.text, "no checkpoint within the campaign");
    return;
  }
  for (int i = 0; i < c.layout.p(); ++i) {
    const std::string& name = c.layout.parameters[static_cast<std::size_t>(i)];
    each(i, name, c.truth.theta[i], fmt::format("{}.{}", r.id, name));
  }
}

std::string at_text(double t) { return fmt::format("t = {:g} s", t); }

// The raw estimates of parameter `name` at checkpoint t, one per run.
std::vector<double> raw_at(const CheckInput& in, const std::string& name, double t) {
  return run_column(in.data, io::col::theta_raw_at(name, t));
}

// The estimator's predicted sd at t, or why there is none (then the requirement does not
// apply: only an estimator with an asymptotic theory has a predicted spread). For a user's
// estimator the not-applicable note reports the Cramer-Rao bound and the efficiency it implies.
std::optional<double> spread_or_skip(const io::Requirement& r, const Window& w,
                                     const CheckInput& in, CheckSink& out, int i,
                                     const std::string& name, const std::string& id, double t) {
  const Prediction& p = in.prediction;
  const auto sd = predicted_sd(p, t, i);
  if (sd && *sd > 0.0) return sd;
  std::string why;
  if (!has_theory(p)) {
    why = p.missing;
    if (const auto crb = crb_sd(p, t, i)) {
      const auto v = raw_at(in, name, t);
      const double var = detail::sample_variance(v, detail::sample_mean(v));
      why += fmt::format("; Cramer-Rao bound sd {:.4g} at {}, efficiency {:.3g}", *crb, at_text(t),
                         var > 0.0 ? *crb * *crb / var : NAN);
    }
  } else {
    const std::string& reason = p.missing.empty() ? p.crb_missing : p.missing;
    why = reason.empty() ? "the predicted spread is 0"
                         : fmt::format("no asymptotic spread ({})", reason);
  }
  out.not_verified(r, id, w.text, why);
  return std::nullopt;
}

// ---- the asymptotic regime ----------------------------------------------------------------

// The sd that tells whether parameter i is in the asymptotic regime at t: the estimator's
// predicted sd, else the Cramer-Rao bound (no estimator's sd is below it); empty without either.
struct RegimeSd {
  double sd = 0.0;
  const char* basis = "";
};
std::optional<RegimeSd> regime_sd(const CheckInput& in, int i, double t) {
  if (const auto sd = predicted_sd(in.prediction, t, i)) return RegimeSd{*sd, "predicted"};
  if (const auto sd = crb_sd(in.prediction, t, i)) return RegimeSd{*sd, "Cramer-Rao"};
  return std::nullopt;
}

// Why parameter i is not in the asymptotic regime at t (relative sd above
// asymptotic_relative_sd(N), docs/math.md, "The asymptotic regime"), or empty if it is: the
// asymptotic checks (bias, spread, exceedance, rate) hold only there. An exact theory
// (covariance matching) holds everywhere.
std::optional<std::string> outside_regime(const CheckInput& in, int i, double truth, double t) {
  if (in.prediction.exact) return std::nullopt;
  const double rho = asymptotic_relative_sd(in.data.run_count());
  if (truth == 0.0)
    return std::string(
        "a relative sd is undefined for a true value of 0, so the asymptotic "
        "regime is");
  const auto r = regime_sd(in, i, t);
  if (!r)
    return "no predicted or Cramer-Rao sd to tell the asymptotic regime (" +
           (in.prediction.crb_missing.empty() ? in.prediction.missing : in.prediction.crb_missing) +
           ")";
  const double rel = r->sd / std::abs(truth);
  if (rel <= rho) return std::nullopt;
  return fmt::format(
      "not in the asymptotic regime at {}: {} relative sd {:.3g}, above the {:.3g} that the "
      "asymptotic theory this check tests needs with {} runs",
      at_text(t), r->basis, rel, rho, in.data.run_count());
}

// Bias: the Monte Carlo mean of the raw estimate at the last checkpoint equals the truth
// (docs/math.md, "Parameter bias"; the raw estimate, since admissibility selection biases the
// estimate in force, "Admissibility").
void theta_bias(const io::Requirement& r, const Window& w, const CheckInput& in, CheckSink& out) {
  for_each_parameter(r, w, in, out,
                     [&](int i, const std::string& name, double truth, const std::string& id) {
                       const double tl = in.data.checkpoints.back();
                       if (const auto why = outside_regime(in, i, truth, tl)) {
                         out.not_verified(r, id, w.text, *why);
                         return;
                       }
                       auto v = raw_at(in, name, tl);
                       test_runs(out, r, id, at_text(tl), io::figure::kTheta, in, v, name,
                                 [v, truth](double al) { return mean_test(v, truth, al); });
                     });
}

// Spread: the Monte Carlo variance at the last checkpoint against the predicted one
// (docs/math.md, "Parameter spread").
void theta_spread(const io::Requirement& r, const Window& w, const CheckInput& in, CheckSink& out) {
  for_each_parameter(r, w, in, out,
                     [&](int i, const std::string& name, double truth, const std::string& id) {
                       const double tl = in.data.checkpoints.back();
                       const auto sd = spread_or_skip(r, w, in, out, i, name, id, tl);
                       if (!sd) return;
                       if (const auto why = outside_regime(in, i, truth, tl)) {
                         out.not_verified(r, id, w.text, *why);
                         return;
                       }
                       auto v = raw_at(in, name, tl);
                       const double var = *sd * *sd;
                       test_runs(out, r, id, at_text(tl), io::figure::kTheta, in, v, name,
                                 [v, var](double al) { return variance_ratio_test(v, var, al); });
                     });
}

// Exact binomial test of the count of relative errors above kExceedanceEpsilon against the
// asymptotic normal prediction 2 Phi(-eps / sd) at the last checkpoint (docs/math.md,
// "Parameter exceedance").
void theta_exceedance(const io::Requirement& r, const Window& w, const CheckInput& in,
                      CheckSink& out) {
  for_each_parameter(
      r, w, in, out, [&](int i, const std::string& name, double truth, const std::string& id) {
        const double tl = in.data.checkpoints.back();
        if (truth == 0.0) {
          out.not_verified(r, id, w.text, "a relative error is undefined for a true value of 0");
          return;
        }
        const auto sd = spread_or_skip(r, w, in, out, i, name, id, tl);
        if (!sd) return;
        if (const auto why = outside_regime(in, i, truth, tl)) {
          out.not_verified(r, id, w.text, *why);
          return;
        }
        const auto v = raw_at(in, name, tl);
        const double eps = kExceedanceEpsilon * std::abs(truth);
        const boost::math::normal_distribution<> nd;
        const double p0 = 2.0 * boost::math::cdf(nd, -eps / *sd);
        std::int64_t x = 0;
        for (double e : v) x += std::abs(e - truth) > eps ? 1 : 0;
        const auto n = static_cast<std::int64_t>(v.size());
        test_runs(
            out, r, id, at_text(tl), io::figure::kThetaExceedance, in, v, name,
            [x, n, p0, eps, name](double al) {
              TestResult t;
              t.name = "exceedance_binomial";
              t.statistic = static_cast<double>(x) / static_cast<double>(n);
              const boost::math::binomial_distribution<> bin(static_cast<double>(n), p0);
              const double lo = x > 0 ? boost::math::cdf(bin, static_cast<double>(x - 1)) : 0.0;
              const double hi = boost::math::cdf(bin, static_cast<double>(x));
              t.p_value = std::min(1.0, 2.0 * std::min(hi, 1.0 - lo));
              t.lower = boost::math::quantile(bin, al / 2) / static_cast<double>(n);
              t.upper = boost::math::quantile(boost::math::complement(bin, al / 2)) /
                        static_cast<double>(n);
              t.passed = t.p_value > al;
              t.note =
                  fmt::format("P(|{0} - {0}_true| > {1:.3g}) predicted {2:.4g}", name, eps, p0);
              return t;
            });
      });
}

// Rate: the log-log slope of the RMS error over the checkpoints is -1/2, where that law holds:
// at the checkpoints whose predicted relative sd (the estimator's, else the Cramer-Rao bound,
// which no estimator's sd is below) is at most asymptotic_relative_sd(N). The slope's spread comes
// from resampling whole runs, since the checkpoints of one run are correlated (docs/math.md,
// "Convergence rate").
void theta_rate(const io::Requirement& r, const Window& w, const CheckInput& in, CheckSink& out) {
  const std::vector<double>& all = in.data.checkpoints;
  const int N = in.data.run_count();
  for_each_parameter(
      r, w, in, out, [&](int i, const std::string& name, double truth, const std::string& id) {
        const double rho = asymptotic_relative_sd(N);
        // Without a true value or an sd to tell it, there is no regime at any checkpoint.
        const auto last = regime_sd(in, i, all.back());
        if (truth == 0.0 || !last) {
          out.not_verified(r, id, w.text, *outside_regime(in, i, truth, all.back()));
          return;
        }
        const std::string basis = last->basis;
        std::vector<double> ts;
        for (double t : all)
          if (!outside_regime(in, i, truth, t)) ts.push_back(t);
        if (ts.size() < 3) {
          out.not_verified(
              r, id, w.text,
              fmt::format("{} of {} checkpoints in the asymptotic regime ({} relative sd at most "
                          "{:.3g} for {} runs), fewer than 3",
                          ts.size(), all.size(), basis, rho, N));
          return;
        }
        std::vector<std::vector<double>> err(static_cast<std::size_t>(N),
                                             std::vector<double>(ts.size()));
        // Per run, its error at the first checkpoint where it is undefined (if any).
        std::vector<double> first_undefined(static_cast<std::size_t>(N), 0.0);
        for (std::size_t j = 0; j < ts.size(); ++j) {
          const auto v = raw_at(in, name, ts[j]);
          for (std::size_t k = 0; k < v.size(); ++k) {
            err[k][j] = v[k] - truth;
            if (!std::isfinite(v[k])) first_undefined[k] = v[k];
          }
        }
        // A fixed stream per campaign seed and parameter: the same campaign, the same evidence.
        const StreamKey key{in.data.info.seed, 0, 0x5105e000u + static_cast<std::uint64_t>(i)};
        const std::string regime = fmt::format(
            "; checkpoints {:g} to {:g} s ({} of {}: {} relative sd at most {:.3g} for {} runs)",
            ts.front(), ts.back(), ts.size(), all.size(), basis, rho, N);
        test_runs(out, r, id, w.text, io::figure::kThetaRate, in, first_undefined, name,
                  [ts, err, key, regime](double al) {
                    TestResult t = loglog_slope_bootstrap_test(ts, err, -0.5, al, key);
                    t.note += regime;
                    return t;
                  });
      });
}

// Stability between the halves of one record is a recording's check (recording_checks.cpp): a
// campaign tests its estimates against the truth instead (theta_bias .. theta_rate).
void theta_stability(const io::Requirement& r, const Window& w, const CheckInput&,
                     CheckSink& out) {
  out.not_applicable(r, r.id, w.text,
                     "a recording's check (the estimates of one record's halves); a campaign "
                     "tests its estimates against the truth (REQ-SV-01 to REQ-SV-04)");
}

constexpr std::array<CheckKind, 12> kChecks{{
    {"nees_window", &nees_window, true},
    {"nees_steps", &nees_steps, true},
    {"nees_components", &nees_components, true},
    {"nis_window", &nis_window, true},
    {"nis_steps", &nis_steps, true},
    {"whiteness", &whiteness, false},
    {"kurtosis", &kurtosis, false},
    {"theta_bias", &theta_bias, false},
    {"theta_spread", &theta_spread, false},
    {"theta_exceedance", &theta_exceedance, false},
    {"theta_rate", &theta_rate, false},
    {"theta_stability", &theta_stability, false},
}};

}  // namespace

double asymptotic_relative_sd(int runs) {
  return kAsymptoticRelativeSd * std::pow(kAsymptoticRuns / std::max(1, runs), 0.25);
}

std::string not_adaptive(const io::CampaignInfo& c) {
  return fmt::format("the filter's estimator \"{}\" does not estimate its noise parameters",
                     c.estimator);
}

std::span<const CheckKind> check_table() { return kChecks; }

const CheckKind* find_check(std::string_view name) {
  const auto it = std::find_if(kChecks.begin(), kChecks.end(),
                               [&](const CheckKind& k) { return k.name == name; });
  return it == kChecks.end() ? nullptr : &*it;
}

void no_form_of_check(const io::Requirement& r, const RequirementSet& reqs, std::string_view form) {
  throw io::InputError(reqs.source, 0,
                       fmt::format("requirement '{}': check '{}' has no {}", r.id, r.check, form));
}

std::vector<std::string> known_checks() {
  std::vector<std::string> names;
  for (const auto& k : kChecks) names.emplace_back(k.name);
  return names;
}

}  // namespace cmkf::verification
