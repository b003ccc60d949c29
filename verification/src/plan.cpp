// `cmkf plan` (plan.hpp; docs/math.md, "Planning a campaign"): the checks of the verdict's
// family enumerated as `cmkf verify` would (same ids, windows and family size), each with the
// moments of its statistic under the configured mismatch (mismatch.hpp) and the detection
// probability of its test at the Bonferroni level alpha / tests, which is where Holm's procedure
// makes its first rejection: the verdict fails if and only if some check's p-value is below it.
#include "cmkf/verification/plan.hpp"

#include <fmt/format.h>

#include <boost/math/distributions/normal.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "campaign_data.hpp"
#include "checks.hpp"
#include "cmkf/constants.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/format/output_dir.hpp"
#include "cmkf/lti_model.hpp"
#include "cmkf/verification/alpha.hpp"
#include "cmkf/verification/evidence.hpp"
#include "cmkf/verification/mismatch.hpp"
#include "cmkf/verification/statistics.hpp"

namespace cmkf::verification {

namespace {

// How a forecast's detection follows from the moments.
enum class Test { WindowT, StepChi2, WhitenessT, KeepsSize };

struct Spec {
  CheckForecast f;
  Test test = Test::KeepsSize;
  std::size_t index = 0;  // into the window or step requests
  int component = 0, lag = 0, dof = 0;
};

struct Enumeration {
  std::vector<Spec> specs;
  std::vector<QuadraticWindow> windows;
  std::vector<QuadraticStep> steps;
};

struct Context {
  const io::PlannedCampaign& c;
  Enumeration& e;
  const io::Requirement& r;
  double start, end;
  std::string text, wid;
};

void window_spec(Context& x, Quadratic what, int component, std::string id, std::string group,
                 double expected) {
  Spec s;
  s.f.id = std::move(id);
  s.f.requirement = x.r.id;
  s.f.window = x.text;
  s.f.test = "t across runs of the per-run window average";
  s.f.group = std::move(group);
  s.f.expected = expected;
  s.test = Test::WindowT;
  s.index = x.e.windows.size();
  x.e.windows.push_back({what, component, x.start, x.end});
  x.e.specs.push_back(std::move(s));
}

void step_specs(Context& x, Quadratic what, int dof) {
  const io::CampaignInfo& info = x.c.info;
  for (double t : info.checkpoints) {
    if (t < x.start - 0.5 * info.dt || t > x.end + 0.5 * info.dt) continue;
    const std::int64_t k = std::min(info.steps, io::step_at(t, info.dt));
    if (what == Quadratic::Nis && k % info.measure_every != 0) continue;  // not applicable
    Spec s;
    s.f.id = fmt::format("{}.t{:g}", x.r.id, t);
    s.f.requirement = x.r.id;
    s.f.window = fmt::format("t = {:g} s", t);
    s.f.test = "chi-square of the runs' average";
    s.f.group = x.r.id;
    s.f.expected = dof;
    s.test = Test::StepChi2;
    s.dof = dof;
    s.index = x.e.steps.size();
    x.e.steps.push_back({what, k});
    x.e.specs.push_back(std::move(s));
  }
}

using Forecaster = void (*)(Context&);

void nees_window(Context& x) {
  window_spec(x, Quadratic::Nees, 0, x.r.id + "." + x.wid, x.r.id, x.c.info.layout.n());
}
void nis_window(Context& x) {
  window_spec(x, Quadratic::Nis, 0, x.r.id + "." + x.wid, x.r.id, x.c.info.layout.m());
}
void nees_components(Context& x) {
  const auto& states = x.c.info.layout.states;
  for (std::size_t i = 0; i < states.size(); ++i)
    window_spec(x, Quadratic::NeesComponent, static_cast<int>(i),
                fmt::format("{}.{}.{}", x.r.id, states[i], x.wid), x.r.id + "." + states[i], 1.0);
}
void nees_steps(Context& x) { step_specs(x, Quadratic::Nees, x.c.info.layout.n()); }
void nis_steps(Context& x) { step_specs(x, Quadratic::Nis, x.c.info.layout.m()); }
void whiteness(Context& x) {
  const auto& meas = x.c.info.layout.measurements;
  for (std::size_t j = 0; j < meas.size(); ++j)
    for (int L = 1; L <= x.c.info.layout.lags; ++L) {
      Spec s;
      s.f.id = fmt::format("{}.{}.lag{}", x.r.id, meas[j], L);
      s.f.requirement = x.r.id;
      s.f.window = x.text;
      s.f.test = "t across runs of the per-run autocorrelation";
      s.f.group = s.f.id;
      s.f.expected = 0.0;
      s.test = Test::WhitenessT;
      s.component = static_cast<int>(j);
      s.lag = L;
      x.e.specs.push_back(std::move(s));
    }
}
void kurtosis(Context& x) {
  for (const auto& j : x.c.info.layout.measurements) {
    Spec s;
    s.f.id = fmt::format("{}.{}", x.r.id, j);
    s.f.requirement = x.r.id;
    s.f.window = x.text;
    s.f.test = "z across runs of the per-run kurtosis";
    s.f.group = s.f.id;
    s.f.expected = kNaN;
    s.f.note =
        "a Gaussian mismatch leaves the innovations Gaussian: no shift, the test keeps "
        "its size";
    s.test = Test::KeepsSize;
    x.e.specs.push_back(std::move(s));
  }
}

// The forecast of each check kind of the check table (checks.cpp, which also says whether a
// kind is evaluated per window); the checks of the noise-parameter estimates (theta_*) apply to
// adaptive filters only, which the plan does not cover.
struct Forecast {
  std::string_view check;
  Forecaster run;  // null: not in a fixed filter's family
};
constexpr Forecast kForecasts[] = {
    {"nees_window", &nees_window},
    {"nees_steps", &nees_steps},
    {"nees_components", &nees_components},
    {"nis_window", &nis_window},
    {"nis_steps", &nis_steps},
    {"whiteness", &whiteness},
    {"kurtosis", &kurtosis},
    {"theta_bias", nullptr},
    {"theta_spread", nullptr},
    {"theta_exceedance", nullptr},
    {"theta_rate", nullptr},
    {"theta_stability", nullptr},
};

Enumeration enumerate(const io::PlannedCampaign& c, const RequirementSet& reqs) {
  Enumeration e;
  for (const io::Requirement& r : reqs.requirements) {
    if (r.applies_to == "adaptive") continue;  // a fixed filter: not applicable
    const auto [kind, check] = find_check_form(kForecasts, &Forecast::check, r, reqs, "forecast");
    if (kind->run == nullptr) continue;
    for (auto [a, b0] : r.windows) {
      const double b = std::min(b0, c.info.duration);
      if (a >= b) continue;
      Context x{c, e, r, a, b, window_text(a, b), fmt::format("w{:g}-{:g}", a, b)};
      kind->run(x);
      if (!check->per_window) break;
    }
  }
  return e;
}

// Q(theta) of one side, as the library's model defines it (and validates its matrices).
MatrixX noise(const io::ModelMatrices& m) {
  return DynamicModel(m.F, m.B, m.H, m.Q0, m.Phi, m.R).Q(m.theta);
}

MismatchedFilter mismatched_filter(const io::PlannedCampaign& c) {
  const io::ModelMatrices& t = c.info.truth;
  const io::ModelMatrices& f = c.info.filter;
  const auto same = [](const MatrixX& a, const MatrixX& b) {
    return a.rows() == b.rows() && a.cols() == b.cols() && a == b;
  };
  const auto refuse = [](const std::string& why) {
    throw io::InputError("<configuration>", 0,
                         why +
                             ": `cmkf plan` cannot predict it (docs/math.md, \"Planning a "
                             "campaign\")");
  };
  for (auto [what, a, b] : {std::tuple{"B", &t.B, &f.B}, {"H", &t.H, &f.H}})
    if (!same(*a, *b))
      refuse(
          fmt::format("the filter's {} differs from the truth's (the error would gain a "
                      "term outside the noise)",
                      what));
  if (t.F.rows() != f.F.rows() || t.F.cols() != f.F.cols())
    refuse("the filter's F has another shape than the truth's");
  // A dynamics mismatch: the truth states J entering the error join the propagated state; the
  // moments assume them zero-mean, so no input may drive them and they must start at zero.
  const std::vector<int> J = truth_states_entering(t.F, f.F);
  const auto& names = c.info.layout.states;
  for (int j : J) {
    const auto i = static_cast<Eigen::Index>(j);
    const std::string name = static_cast<std::size_t>(j) < names.size()
                                 ? names[static_cast<std::size_t>(j)]
                                 : fmt::format("{}", j);
    if (t.B.cols() > 0 && t.B.row(i).cwiseAbs().maxCoeff() != 0.0)
      refuse(
          fmt::format("the filter's F differs from the truth's in a way that involves the "
                      "truth state '{}', which the input drives (its mean is not zero)",
                      name));
    if (!(c.truth_mean0.size() == t.F.rows() && c.truth_mean0(i) == 0.0))
      refuse(
          fmt::format("the filter's F differs from the truth's in a way that involves the "
                      "truth state '{}', whose initial mean is not zero",
                      name));
  }
  MismatchedFilter m;
  m.F = f.F;
  m.H = f.H;
  m.Q_filter = noise(f);
  m.R_filter = f.R;
  m.Q_truth = noise(t);
  m.R_truth = t.R;
  m.P0_filter = c.filter_P0;
  m.P0_error = c.error_P0;
  if (!J.empty()) {
    m.F_truth = t.F;
    m.P0_truth = c.truth_P0;
    m.P0_truth_error = c.truth_error_P0;
  }
  m.steps = c.info.steps;
  m.measure_every = c.info.measure_every;
  m.dt = c.info.dt;
  return m;
}

// Fills mean and sd of every forecast from the moments.
void fill_moments(std::vector<Spec>& specs, const MismatchMoments& mm) {
  for (Spec& s : specs) switch (s.test) {
      case Test::WindowT:
        s.f.mean = mm.windows[s.index].mean;
        s.f.sd = std::sqrt(mm.windows[s.index].variance);
        break;
      case Test::StepChi2:
        s.f.mean = mm.steps[s.index].mean;
        s.f.sd = std::sqrt(2.0 * mm.steps[s.index].sum_sq);
        break;
      case Test::WhitenessT:
        s.f.mean = mm.whiteness.mean(s.component, s.lag - 1);
        s.f.sd = std::sqrt(mm.whiteness.variance(s.component, s.lag - 1));
        break;
      case Test::KeepsSize:
        s.f.mean = s.f.sd = kNaN;
        break;
    }
}

double detection(const Spec& s, const MismatchMoments& mm, std::int64_t runs, double alpha) {
  const auto t_test = [&](double shift, double sd) {
    if (!(sd > 0.0)) return shift == 0.0 ? alpha : 1.0;
    return t_test_detection(shift / sd, runs, alpha);
  };
  switch (s.test) {
    case Test::WindowT:
    case Test::WhitenessT:
      return t_test(s.f.mean - s.f.expected, s.f.sd);
    case Test::StepChi2:
      return chi2_average_detection(mm.steps[s.index].mean, mm.steps[s.index].sum_sq, runs, s.dof,
                                    alpha);
    case Test::KeepsSize:
      return alpha;
  }
  return alpha;
}

struct Family {
  double detection = 0.0, bound = 0.0;
};

// The verdict fails iff some check rejects at alpha / tests (Holm's first step). The window
// checks are t statistics of jointly normal per-run averages whose correlation the moments
// give: their joint acceptance is a normal rectangle probability through the Gaussian copula
// of their exact marginals (non-central t). The checks at single checkpoints and on the
// innovations' autocorrelation and kurtosis are taken as independent of them and of each
// other (docs/math.md, "Planning a campaign").
Family family(const std::vector<Spec>& specs, const MismatchMoments& mm, std::int64_t runs,
              double alpha, const std::vector<double>& det) {
  Family f;
  std::vector<std::size_t> w;
  double accept_others = 1.0;
  for (std::size_t i = 0; i < specs.size(); ++i) {
    f.bound += det[i];
    if (specs[i].test == Test::WindowT && specs[i].f.sd > 0.0)
      w.push_back(i);
    else
      accept_others *= 1.0 - det[i];
  }
  f.bound = std::min(1.0, f.bound);
  double accept_windows = 1.0;
  if (!w.empty()) {
    const auto d = static_cast<Eigen::Index>(w.size());
    MatrixX corr(d, d);
    Eigen::VectorXd lo(d), hi(d);
    const boost::math::normal_distribution<> z;
    constexpr double inf = std::numeric_limits<double>::infinity();
    bool certain = false;
    for (Eigen::Index a = 0; a < d && !certain; ++a) {
      const Spec& s = specs[w[static_cast<std::size_t>(a)]];
      for (Eigen::Index b = 0; b < d; ++b) {
        const Spec& t = specs[w[static_cast<std::size_t>(b)]];
        corr(a, b) = mm.window_covariance(static_cast<Eigen::Index>(s.index),
                                          static_cast<Eigen::Index>(t.index)) /
                     (s.f.sd * t.f.sd);
      }
      corr(a, a) = 1.0;
      const RejectionTails r = t_test_tails((s.f.mean - s.f.expected) / s.f.sd, runs, alpha);
      // Accepted iff the copula's uniform lies in (below, 1 - above).
      if (r.below + r.above >= 1.0) {
        certain = true;
        continue;
      }
      lo(a) = r.below > 0.0 ? boost::math::quantile(z, r.below) : -inf;
      hi(a) = r.above > 0.0 ? boost::math::quantile(boost::math::complement(z, r.above)) : inf;
      if (!(lo(a) < hi(a))) certain = true;
    }
    accept_windows = certain ? 0.0 : normal_rectangle_probability(corr, lo, hi);
  }
  f.detection = std::clamp(1.0 - accept_windows * accept_others, 0.0, 1.0);
  return f;
}

}  // namespace

PlanResult plan_campaign(const io::PlannedCampaign& c, const PlanOptions& o) {
  if (!(o.power > 0.0 && o.power < 1.0))
    throw io::InputError("<command line>", 0,
                         fmt::format("--power must be in (0, 1), got {}", o.power));
  if (o.runs < 2 || o.runs > o.max_runs)
    throw io::InputError("<command line>", 0,
                         fmt::format("--runs must be in [2, {}], got {}", o.max_runs, o.runs));
  RequirementSet reqs = load_requirements(o.requirements);
  resolve_windows(reqs, c.info.duration);
  PlanResult p;
  p.alpha_family = o.alpha_family.value_or(reqs.alpha_family);
  if (const std::string why = alpha_problem("--alpha", p.alpha_family); !why.empty())
    throw io::InputError("<command line>", 0, why);
  const MismatchedFilter m = mismatched_filter(c);
  Enumeration e = enumerate(c, reqs);
  p.duration = c.info.duration;
  p.power = o.power;
  p.tests = e.specs.size();
  if (p.tests == 0)
    throw io::InputError(reqs.source, 0,
                         "no check of the requirements applies to this campaign: nothing to "
                         "plan");
  p.alpha_each = p.alpha_family / static_cast<double>(p.tests);
  const MismatchMoments mm =
      mismatch_moments(m, e.windows, e.steps, c.white_start, c.info.layout.lags);
  fill_moments(e.specs, mm);

  const auto at = [&](std::int64_t runs) {
    std::vector<double> det;
    det.reserve(e.specs.size());
    for (const Spec& s : e.specs) det.push_back(detection(s, mm, runs, p.alpha_each));
    return det;
  };
  const auto family_at = [&](std::int64_t runs, const std::vector<double>& det) {
    return family(e.specs, mm, runs, p.alpha_each, det);
  };
  const auto reaches = [&](std::int64_t runs) {
    return family_at(runs, at(runs)).detection >= o.power;
  };
  // The smallest size that reaches the power: doubling, then bisection (detection grows with
  // the runs).
  std::int64_t hi = 2;
  while (hi < o.max_runs && !reaches(hi)) hi = hi > o.max_runs / 2 ? o.max_runs : 2 * hi;
  if (reaches(hi)) {
    std::int64_t lo = std::max<std::int64_t>(2, hi / 2);
    if (reaches(lo)) hi = lo;
    while (hi - lo > 1) {
      const std::int64_t mid = lo + (hi - lo) / 2;
      (reaches(mid) ? hi : lo) = mid;
    }
    p.runs = hi;
  }
  p.runs_evaluated = o.runs;
  const std::vector<double> given = at(o.runs);
  const Family fg = family_at(o.runs, given);
  p.detection_at_runs = fg.detection;
  p.detection_bound = fg.bound;
  const std::vector<double> planned = p.runs ? at(*p.runs) : given;
  p.detection = p.runs ? family_at(*p.runs, planned).detection : fg.detection;
  for (std::size_t i = 0; i < e.specs.size(); ++i) {
    e.specs[i].f.detection = planned[i];
    e.specs[i].f.detection_at_runs = given[i];
    p.checks.push_back(e.specs[i].f);
  }
  // What carries the detection: the checks that alone detect with probability >= 0.1 (or the
  // best one), strongest first.
  std::vector<const CheckForecast*> order;
  for (const auto& check : p.checks) order.push_back(&check);
  std::stable_sort(order.begin(), order.end(),
                   [](const auto* a, const auto* b) { return a->detection > b->detection; });
  for (const auto* check : order)
    if (check->detection >= 0.1 || p.carried_by.empty()) p.carried_by.push_back(check->id);
  p.message = p.runs ? fmt::format(
                           "{} runs of {:g} s are predicted to detect the mismatch with "
                           "probability {:.3f} (>= {:g}), carried by {}",
                           *p.runs, p.duration, p.detection, o.power, p.carried_by.front())
                     : fmt::format(
                           "no campaign of at most {} runs of {:g} s is predicted to reach "
                           "detection {:g} (at {} runs: {:.3g}); a filter that matches the truth "
                           "is detected only at the false-alarm rate",
                           o.max_runs, p.duration, o.power, o.runs, p.detection_at_runs);
  return p;
}

nlohmann::json PlanResult::to_json() const {
  const auto number = [](double v) {
    return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
  };
  nlohmann::json j;
  j["format"] = "cmkf-plan-2";  // 2: covariance matching recorded as "cm" (estimator_name.hpp)
  j["duration"] = duration;
  j["alpha_family"] = alpha_family;
  j["tests"] = tests;
  j["alpha_each"] = alpha_each;
  j["power"] = power;
  j["runs"] = runs ? nlohmann::json(*runs) : nlohmann::json();
  j["detection"] = detection;
  j["runs_evaluated"] = runs_evaluated;
  j["detection_at_runs_evaluated"] = detection_at_runs;
  j["detection_union_bound_at_runs_evaluated"] = detection_bound;
  j["carried_by"] = carried_by;
  j["message"] = message;
  auto& cs = j["checks"] = nlohmann::json::array();
  for (const auto& c : checks)
    cs.push_back({{"id", c.id},
                  {"requirement", c.requirement},
                  {"window", c.window},
                  {"test", c.test},
                  {"group", c.group},
                  {"expected", number(c.expected)},
                  {"mean", number(c.mean)},
                  {"sd", number(c.sd)},
                  {"detection", c.detection},
                  {"detection_at_runs_evaluated", c.detection_at_runs},
                  {"note", c.note}});
  return j;
}

io::CommandSummary run_plan(const PlanCommandOptions& o) {
  const PlanResult p = plan_campaign(o.campaign, o.plan);
  nlohmann::json j = p.to_json();
  j["scenario"] = o.campaign.source;
  j["estimator"] = o.campaign.info.estimator;
  j["model"] = o.campaign.info.name;
  j["config"] = o.config ? *o.config : nlohmann::json();
  // The table: the family, then the checks that detect anything beyond their size.
  std::vector<const CheckForecast*> shown;
  for (const auto& c : p.checks)
    if (c.detection > 2.0 * p.alpha_each || c.detection_at_runs > 2.0 * p.alpha_each)
      shown.push_back(&c);
  std::stable_sort(shown.begin(), shown.end(),
                   [](const auto* a, const auto* b) { return a->detection > b->detection; });
  const std::string planned = p.runs ? fmt::format("{}", *p.runs) : std::string("-");
  std::ostringstream md;
  md << fmt::format("# Campaign plan: {} ({}), {:g} s per run\n\n", o.campaign.source,
                    o.campaign.info.estimator, p.duration);
  md << p.message << ".\n\n";
  md << fmt::format("Family: {} tests at alpha = {:g} (each at {:.3g}).\n\n", p.tests,
                    p.alpha_family, p.alpha_each);
  md << fmt::format(
      "| check | window | expected | predicted | sd per run | detection at {} runs "
      "| at {} runs |\n|---|---|---|---|---|---|---|\n",
      planned, p.runs_evaluated);
  md << fmt::format("| **family** | | | | | **{:.3f}** | **{:.3f}** |\n", p.detection,
                    p.detection_at_runs);
  for (const auto* c : shown)
    md << fmt::format("| {} | {} | {:.6g} | {:.6g} | {:.3g} | {:.3f} | {:.3f} |\n", c->id,
                      c->window, c->expected, c->mean, c->sd, c->detection, c->detection_at_runs);
  if (shown.empty()) md << "| (no check detects more than twice its size) | | | | | | |\n";
  io::OutputDir dir(o.out);
  dir.open("plan.json") << j.dump(2) << "\n";
  dir.open("plan.md") << md.str();
  dir.commit();
  io::CommandSummary summary;
  summary.message = md.str();
  return summary;
}

}  // namespace cmkf::verification
