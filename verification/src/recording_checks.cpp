// `cmkf verify ESTIMATE_DIR` (evidence.hpp; docs/math.md, "Verifying a recording"): the checks
// of the requirements file that need no truth, on the one run a recording is, through the
// single-run tests (single_run.hpp), in the same Holm family as a campaign's. The checks that
// need the truth or independent runs are listed as not applicable, never passed.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "checks.hpp"
#include "cmkf/format/campaign_format.hpp"
#include "cmkf/format/csv_reader.hpp"
#include "cmkf/format/estimate_format.hpp"
#include "cmkf/format/estimator_name.hpp"
#include "cmkf/format/file_records.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/format/json_file.hpp"
#include "cmkf/format/text_file.hpp"
#include "cmkf/verification/evidence.hpp"
#include "cmkf/verification/single_run.hpp"
#include "distributions.hpp"

namespace cmkf::verification {

namespace {

namespace fs = std::filesystem;

// The lags of the whiteness checks: the campaigns' (runs.csv keeps rho at lags 1..5).
constexpr int kLags = io::kWhitenessLags;

// One recording's innovations (innovations.csv), times relative to its first fix.
struct RecordingData {
  std::string dir;
  std::vector<std::string> components;
  std::vector<double> t, nis;
  std::vector<std::vector<double>> w;  // per component
  double duration = 0.0;
  bool adaptive = false;
  // The halves' estimates and standard errors (empty without a theory of the spread).
  std::vector<double> first, first_sd, second, second_sd;
  std::vector<std::string> parameters;  ///< the parameters' names (the seed's: S_v_x, S_v_y)
  std::vector<int> dof;                 ///< per update: the components it measured
  double split_t = 0.0;
  std::int64_t missing_fixes = 0;  ///< estimate.json's (also in the evidence)
  bool model_file = false;         ///< a model file's recording (epochs, not fixes)

  // The rows with t in (a, b].
  std::pair<std::size_t, std::size_t> rows(double a, double b) const {
    const auto lo = std::upper_bound(t.begin(), t.end(), a) - t.begin();
    const auto hi = std::upper_bound(t.begin(), t.end(), b) - t.begin();
    return {static_cast<std::size_t>(lo), static_cast<std::size_t>(hi)};
  }
};

template <class T>
T required(const nlohmann::json& j, const char* key, const std::string& where) {
  const auto it = j.find(key);
  if (it == j.end()) throw io::InputError(where, 0, fmt::format("\"{}\" is missing", key));
  try {
    return it->get<T>();
  } catch (const nlohmann::json::exception&) {
    throw io::InputError(where, 0, fmt::format("\"{}\" has the wrong type", key));
  }
}

RecordingData read_recording(const fs::path& dir, io::Evidence& ev) {
  const std::string where = (dir / io::files::kEstimateJson).string();
  // Hashed from the bytes that are parsed: estimate.json holds every other record, and run.json
  // holds its own.
  const std::string text = io::read_text_file(where);
  const nlohmann::json j = io::parse_json_text(text, where);
  const std::string tag = j.is_object() ? j.value("format", std::string()) : std::string();
  const bool old_name = tag == io::kEstimateFormatOldEstimatorName;
  // A model file's estimate names its parameters and writes theta; the seed's writes S_v.
  const bool model_file = tag == io::kModelEstimateFormat;
  if (tag != io::kEstimateFormat && !old_name && !model_file)
    throw io::InputError(where, 0,
                         fmt::format("not a cmkf estimate folder: \"format\" must be \"{}\" or "
                                     "\"{}\" (an older cmkf wrote no innovations or no run.json: "
                                     "run `cmkf estimate` again)",
                                     io::kEstimateFormat, io::kModelEstimateFormat));
  io::FileRecorder own{std::string(io::files::kEstimateJson)};
  own.add(text);
  ev.judged = {own.finish()};
  // Every data file as `cmkf estimate` recorded it, before a byte of it is read; and the
  // records themselves (estimate.json) as it wrote them.
  io::check_file_records(dir, j, where);
  io::check_run_tie(dir, "estimate_json_sha256", io::files::kEstimateJson, ev.judged[0].sha256);
  RecordingData d;
  d.dir = dir.string();
  d.model_file = model_file;
  d.components = required<std::vector<std::string>>(j, "measurement_names", where);
  const double t0 = required<double>(j, "t0", where);
  d.duration = required<double>(j, "duration", where);
  if (d.components.empty() || !std::isfinite(t0) || !(d.duration > 0.0))
    throw io::InputError(where, 0, "\"measurement_names\", \"t0\" or \"duration\" is invalid");
  ev.estimator = required<std::string>(j, "estimator", where);
  if (old_name) ev.estimator = io::current_estimator_name(ev.estimator);

  // `cmkf estimate` always writes "halves" (null for a record too short to halve): a missing or
  // half-written entry is an altered file, never a reason to skip the stability check.
  const auto h = j.find("halves");
  if (h == j.end() || !(h->is_null() || (h->is_object() && h->contains("second"))))
    throw io::InputError(where, 0, "\"halves\" is missing or incomplete");
  const char* value_key = model_file ? "theta" : "S_v";
  const std::string sd_key = std::string(value_key) + "_sd";
  d.parameters = model_file ? required<std::vector<std::string>>(j, "parameters", where)
                            : std::vector<std::string>{"S_v_x", "S_v_y"};
  // A model file's estimate says whether its filter estimates its noise (a user's may not).
  d.adaptive = model_file ? required<bool>(j, "adaptive", where) : ev.estimator != "fixed";
  if (!h->is_null()) {
    try {
      d.split_t = h->at("split_t").get<double>();
      d.first = h->at("first").at(value_key).get<std::vector<double>>();
      d.second = h->at("second").at(value_key).get<std::vector<double>>();
      if (!h->at("first").at(sd_key).is_null() && !h->at("second").at(sd_key).is_null()) {
        d.first_sd = h->at("first").at(sd_key).get<std::vector<double>>();
        d.second_sd = h->at("second").at(sd_key).get<std::vector<double>>();
      }
    } catch (const nlohmann::json::exception&) {
      throw io::InputError(where, 0, "\"halves\" is malformed");
    }
    const std::size_t p = d.parameters.size();
    if (d.adaptive &&
        (d.first.size() != p || d.second.size() != p ||
         (!d.first_sd.empty() && (d.first_sd.size() != p || d.second_sd.size() != p))))
      throw io::InputError(where, 0, fmt::format("\"halves\" must have {} values per half", p));
  }
  ev.model = model_file ? required<std::string>(j, "model", where) : "seed";
  ev.model_kind = "recording";
  ev.runs = 1;

  const std::string path = (dir / io::files::kInnovationsCsv).string();
  io::CsvReader r = io::CsvReader::open(path, io::innovations_header(d.components));
  // A model file's partial measurements leave the cells of the components not measured empty
  // (NaN here): the same components empty in w, nu and nu_sd, at least one measured.
  if (model_file) r.allow_empty_cells();
  const std::size_t m = d.components.size();
  d.w.resize(m);
  double previous = -INFINITY;
  while (r.next()) {
    const auto& c = r.row();
    const double t = c[0] - t0;
    if (!(t > previous))
      throw io::InputError(path, r.line(), fmt::format("time {} does not increase", c[0]));
    if (!(c[1] >= 0.0)) throw io::InputError(path, r.line(), "nis must be >= 0");
    int present = 0;
    for (std::size_t k = 0; k < m; ++k) {
      const bool here = !std::isnan(c[2 + k]);
      if (here != !std::isnan(c[2 + m + k]) || here != !std::isnan(c[2 + 2 * m + k]))
        throw io::InputError(path, r.line(),
                             fmt::format("component {} is present in some of w, nu and nu_sd "
                                         "and empty in others",
                                         d.components[k]));
      present += here ? 1 : 0;
    }
    if (present == 0 || std::isnan(c[0]) || std::isnan(c[1]) || std::isnan(c[2 + 3 * m]))
      throw io::InputError(path, r.line(), "t, nis, edited and one component are required");
    previous = t;
    d.t.push_back(t);
    d.nis.push_back(c[1]);
    d.dof.push_back(present);
    for (std::size_t k = 0; k < m; ++k) d.w[k].push_back(c[2 + k]);
    const double edited = c[2 + 3 * m];
    if (edited != 0.0 && edited != 1.0)
      throw io::InputError(path, r.line(), "edited must be 0 or 1");
    if (edited == 1.0) ev.editing.edited_t.push_back(t);
  }
  if (d.t.empty()) throw io::InputError(path, 1, "no innovations: the recording had no update");
  // The innovations must be the whole record estimate.json describes: a shortened file (or a
  // duration edited upward) would leave windows empty, and an empty window is not applicable.
  const double updates = required<double>(j, "measurements", where);
  if (static_cast<double>(d.t.size()) != updates ||
      std::abs(d.t.back() - d.duration) > 1e-6 * d.duration)
    throw io::InputError(path, r.line(),
                         fmt::format("{} updates ending at t = {} s after the first fix; "
                                     "estimate.json records {} updates over {} s",
                                     d.t.size(), d.t.back(), updates, d.duration));
  // The editing estimate.json records must be the one the innovations show: an edited fix is
  // counted and listed, never dropped.
  const auto edited_t = required<std::vector<double>>(j, "edited_t", where);
  const auto edited = required<std::int64_t>(j, "edited_fixes", where);
  bool same = edited == static_cast<std::int64_t>(ev.editing.edited_t.size()) &&
              edited_t.size() == ev.editing.edited_t.size();
  for (std::size_t i = 0; same && i < edited_t.size(); ++i)
    same = std::abs(edited_t[i] - t0 - ev.editing.edited_t[i]) <= 1e-9 * std::max(1.0, d.duration);
  if (!same)
    throw io::InputError(path, r.line(),
                         fmt::format("{} fixes marked edited; estimate.json records {}",
                                     ev.editing.edited_t.size(), edited));
  ev.editing.missing_fixes = required<std::int64_t>(j, "missing_fixes", where);
  d.missing_fixes = ev.editing.missing_fixes;
  const auto gate = j.find("gate");
  if (gate == j.end() || !(gate->is_null() || gate->is_object()))
    throw io::InputError(where, 0, "\"gate\" is missing or malformed");
  if (gate->is_object()) {
    ev.editing.gate_probability = required<double>(*gate, "probability", where);
    if (!(ev.editing.gate_probability > 0.0 && ev.editing.gate_probability < 1.0))
      throw io::InputError(where, 0, "\"gate\".\"probability\" must lie in (0, 1)");
  } else if (edited > 0) {
    throw io::InputError(where, 0, "fixes are edited but \"gate\" is null");
  }
  if (ev.editing.missing_fixes < 0)
    throw io::InputError(where, 0, "\"missing_fixes\" must be >= 0");
  return d;
}

// ---- the checks on one run ---------------------------------------------------------------

// A window inside the record with too few updates for its test. On a recording without
// missing fixes the record is too short for it (not verified); where fixes are missing it may be
// the gaps that took the updates, and missing data never lets a verdict pass: the check fails,
// saying why (docs/math.md, "Missing and edited measurements").
void too_few_updates(const io::Requirement& r, std::string id, const Window& w,
                     std::string_view figure, std::size_t updates, const RecordingData& d,
                     const std::string& why, CheckSink& out) {
  if (d.missing_fixes == 0) {
    out.not_verified(r, std::move(id), w.text, why);
    return;
  }
  const char* what = d.model_file ? "epochs have no measurement in" : "fixes are missing from";
  out.test(r, std::move(id), w.text, figure,
           [why, updates, what, missing = d.missing_fixes](double) {
             TestResult t;
             t.name = "window without enough updates";
             t.statistic = static_cast<double>(updates);
             t.p_value = 0.0;
             t.passed = false;
             t.note = fmt::format(
                 "{}, and {} {} the recording: the requirement cannot be verified in this window",
                 why, missing, what);
             return t;
           });
}

// A test of `statistic` against the symmetric region [-half_width, half_width], decided by
// its p-value at level alpha.
TestResult two_sided(std::string name, double statistic, double half_width, double p_value,
                     double alpha, std::string note) {
  TestResult t;
  t.name = std::move(name);
  t.statistic = statistic;
  t.upper = half_width;
  t.lower = -t.upper;
  t.p_value = p_value;
  t.passed = t.p_value >= alpha;
  t.note = std::move(note);
  return t;
}

using RecordingCheck = void (*)(const io::Requirement&, const Window&, const RecordingData&,
                                CheckSink&);

// The time-averaged NIS of the run over the window against chi2(m c): valid under the null
// (a consistent filter's innovations are white), which the whiteness checks test alongside.
void nis_window(const io::Requirement& r, const Window& w, const RecordingData& d, CheckSink& out) {
  const auto [lo, hi] = d.rows(w.start, w.end);
  if (lo == hi) {
    too_few_updates(r, r.id + "." + w.id, w, io::figure::kNis, 0, d, "no update inside the window",
                    out);
    return;
  }
  const std::vector<double> q(d.nis.begin() + static_cast<std::ptrdiff_t>(lo),
                              d.nis.begin() + static_cast<std::ptrdiff_t>(hi));
  const std::vector<int> dims(d.dof.begin() + static_cast<std::ptrdiff_t>(lo),
                              d.dof.begin() + static_cast<std::ptrdiff_t>(hi));
  // The statistics now, so that the pending test keeps a few numbers, not the window's values
  // (a long record's windows are long: docs/cli.md, "Verification"). Each update's NIS has the
  // dof of the components it measured.
  const NisWindowResult n = nis_window_test(q, dims);
  out.test(r, r.id + "." + w.id, w.text, io::figure::kNis, [n](double alpha) {
    TestResult t;
    t.name = "single-run NIS sum";
    t.statistic = n.statistic / static_cast<double>(n.count);
    t.dof = n.dof;
    t.lower = detail::chi2_lower_quantile(n.dof, alpha) / static_cast<double>(n.count);
    t.upper = detail::chi2_upper_quantile(n.dof, alpha) / static_cast<double>(n.count);
    t.p_value = n.p_value;
    t.passed = t.p_value >= alpha;
    t.note = fmt::format(
        "time-averaged NIS of the one run over {} updates; its sum is chi2({:g}) for white "
        "innovations (a recording: no independent runs)",
        n.count, n.dof);
    return t;
  });
}

// The normalised innovations of one component inside the window, at the updates that measured
// it: under the null they are independent N(0, 1) whichever other components an update had
// (docs/math.md, "Partial measurements"), so the series of the epochs that have it is white.
std::vector<double> window_values(const RecordingData& d, std::size_t k, const Window& w) {
  const auto [lo, hi] = d.rows(w.start, w.end);
  std::vector<double> v;
  v.reserve(hi - lo);
  for (std::size_t i = lo; i < hi; ++i)
    if (!std::isnan(d.w[k][i])) v.push_back(d.w[k][i]);
  return v;
}

// Per component: the normalised autocorrelation at lags 1..L against its N(0, 1/n) bound, and
// the Ljung-Box portmanteau over the same lags.
void whiteness(const io::Requirement& r, const Window& w, const RecordingData& d, CheckSink& out) {
  for (std::size_t k = 0; k < d.components.size(); ++k) {
    const std::vector<double> v = window_values(d, k, w);
    const std::string& j = d.components[k];
    if (static_cast<int>(v.size()) <= 4 * kLags) {
      too_few_updates(
          r, fmt::format("{}.{}", r.id, j), w, io::figure::kWhiteness, v.size(), d,
          fmt::format("{} updates in the window: too few for lags 1..{}", v.size(), kLags), out);
      continue;
    }
    for (int L = 1; L <= kLags; ++L)
      out.test(r, fmt::format("{}.{}.lag{}", r.id, j, L), w.text, io::figure::kWhiteness,
               [a = innovation_autocorrelation(v, L), L](double alpha) {
                 const LagAutocorrelation& x = a.lags.back();
                 return two_sided("single-run autocorrelation", x.value,
                                  detail::z_critical(alpha) * a.null_sd, x.p_value, alpha,
                                  fmt::format("normalised autocorrelation at lag {} of {} "
                                              "innovations, N(0, 1/n) under white innovations",
                                              L, a.count));
               });
    out.test(r, fmt::format("{}.{}.ljung_box", r.id, j), w.text, io::figure::kWhiteness,
             [b = ljung_box_test(v, kLags)](double alpha) {
               TestResult t;
               t.name = "Ljung-Box";
               t.statistic = b.statistic;
               t.dof = b.dof;
               t.lower = 0.0;
               t.upper =
                   boost::math::quantile(boost::math::complement(detail::ChiSquared(b.dof), alpha));
               t.p_value = b.p_value;
               t.passed = t.p_value >= alpha;
               t.note = fmt::format("Ljung-Box Q over lags 1..{} of {} innovations, chi2({})",
                                    b.dof, b.count, b.dof);
               return t;
             });
  }
}

// Per component: Jarque-Bera normality of the normalised innovations.
void kurtosis(const io::Requirement& r, const Window& w, const RecordingData& d, CheckSink& out) {
  for (std::size_t k = 0; k < d.components.size(); ++k) {
    const std::vector<double> v = window_values(d, k, w);
    const std::string id = fmt::format("{}.{}", r.id, d.components[k]);
    // Jarque-Bera's size reaches its design only with several hundred values (single_run.hpp).
    if (v.size() < 500) {
      too_few_updates(r, id, w, io::figure::kWhiteness, v.size(), d,
                      fmt::format("{} updates in the window: Jarque-Bera needs >= 500", v.size()),
                      out);
      continue;
    }
    out.test(r, id, w.text, io::figure::kWhiteness, [b = jarque_bera_test(v)](double alpha) {
      TestResult t;
      t.name = "Jarque-Bera";
      t.statistic = b.statistic;
      t.dof = 2.0;
      t.lower = 0.0;
      t.upper = boost::math::quantile(boost::math::complement(detail::ChiSquared(2.0), alpha));
      t.p_value = b.p_value;
      t.passed = t.p_value >= alpha;
      t.note = fmt::format("skewness {:.4g}, kurtosis {:.4g} of {} innovations, chi2(2)",
                           b.skewness, b.kurtosis, b.count);
      return t;
    });
  }
}

// Per parameter: the estimates of the record's halves agree within their standard errors.
void theta_stability(const io::Requirement& r, const Window& w, const RecordingData& d,
                     CheckSink& out) {
  if (!d.adaptive) {
    out.not_applicable(r, r.id, w.text, "the filter's estimator does not estimate its noise");
    return;
  }
  if (d.second.empty()) {
    out.not_verified(r, r.id, w.text, "the record is too short to be halved");
    return;
  }
  if (d.first_sd.empty()) {
    out.not_verified(r, r.id, w.text, "the estimator has no asymptotic standard error");
    return;
  }
  for (std::size_t i = 0; i < d.first.size(); ++i) {
    const double a = d.first[i], sa = d.first_sd[i], b = d.second[i], sb = d.second_sd[i];
    const std::string id = fmt::format("{}.{}", r.id, d.parameters[i]);
    if (!(sa > 0.0 && sb > 0.0 && std::isfinite(a) && std::isfinite(b))) {
      out.not_verified(r, id, w.text, "a half's estimate or standard error is not usable");
      continue;
    }
    const double split = d.split_t;
    out.test(r, id, w.text, io::figure::kTheta, [a, sa, b, sb, split](double alpha) {
      const StabilityResult st = stability_test(a, sa, b, sb);
      return two_sided(
          "halves z", st.statistic,
          boost::math::quantile(boost::math::complement(detail::Normal(0.0, 1.0), alpha / 2)),
          st.p_value, alpha,
          fmt::format("first half {:.6g} +- {:.3g}, second half (from t = {:g} s) {:.6g} +- "
                      "{:.3g}; z = (a - b) / sqrt(sa^2 + sb^2)",
                      a, sa, split, b, sb));
    });
  }
}

// Each check kind of the requirements on a recording: its single-run form, or why there is
// none (a method reason: the recording has no truth and is one run).
struct RecordingKind {
  std::string_view name;
  RecordingCheck run;
  std::string_view why_not;
};
constexpr std::string_view kNoTruth = "needs the truth state: a recording has none";
constexpr std::string_view kNoRuns =
    "a Monte Carlo chi-square across independent runs: a recording is one run (its time "
    "averages are checked instead)";
constexpr std::string_view kNoTheta =
    "needs the true noise parameters or independent runs: a recording has neither";
constexpr RecordingKind kRecordingChecks[] = {
    {"nees_window", nullptr, kNoTruth},
    {"nees_steps", nullptr, kNoTruth},
    {"nees_components", nullptr, kNoTruth},
    {"nis_window", &nis_window, {}},
    {"nis_steps", nullptr, kNoRuns},
    {"whiteness", &whiteness, {}},
    {"kurtosis", &kurtosis, {}},
    {"theta_bias", nullptr, kNoTheta},
    {"theta_spread", nullptr, kNoTheta},
    {"theta_exceedance", nullptr, kNoTheta},
    {"theta_rate", nullptr, kNoTheta},
    {"theta_stability", &theta_stability, {}},
};

}  // namespace

io::Evidence verify_recording(const fs::path& dir, const VerifyOptions& options) {
  io::Evidence ev;
  RequirementSet reqs = start_evidence(options, ev);
  const RecordingData d = read_recording(dir, ev);
  fit_to_record(reqs, ev, d.duration);
  CheckSink sink;
  for (const io::Requirement& r : reqs.requirements) {
    const auto form =
        find_check_form(kRecordingChecks, &RecordingKind::name, r, reqs, "form for a recording");
    const RecordingKind* kind = form.row;
    const CheckKind* campaign_kind = form.check;
    if (kind->run == nullptr) {
      sink.not_applicable(r, r.id, "", std::string(kind->why_not));
      continue;
    }
    for_each_window(r, d.duration, campaign_kind->per_window, "recording", sink,
                    [&](const Window& w) { kind->run(r, w, d, sink); });
  }
  const std::size_t m = decide_family(std::move(sink), reqs, ev);
  if (m == 0) ev.message = nothing_verified(ev, "recording");
  if (ev.editing.missing_fixes > 0 || !ev.editing.edited_t.empty())
    ev.message +=
        fmt::format(" ({} {} the recording, {} edited by the gate)", ev.editing.missing_fixes,
                    d.model_file ? "epochs without a measurement in" : "fixes missing from",
                    ev.editing.edited_t.size());
  return ev;
}

}  // namespace cmkf::verification
