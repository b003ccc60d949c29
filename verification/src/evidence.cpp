// The verdict of `cmkf verify`: every requirement's checks (checks.cpp) form one family whose
// family-wise false-alarm rate Holm's step-down procedure controls at alpha_family under any
// dependence between the tests (docs/math.md, "Holm's family and the designed false-alarm
// rate").
#include "cmkf/verification/evidence.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>

#include "adaptive_null.hpp"
#include "campaign_data.hpp"
#include "checks.hpp"
#include "cmkf/format/estimate_format.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/format/output_dir.hpp"
#include "cmkf/format/sha256.hpp"
#include "cmkf/verification/junit.hpp"
#include "cmkf/verification/statistics.hpp"
#include "diagnostics.hpp"
#include "predictions.hpp"

namespace cmkf::verification {

namespace {

// Each not-verified requirement with the first reason of its checks ("REQ-SV-02 (q_b: ...)").
std::string unverified_text(const io::Evidence& ev) {
  std::vector<std::string> items;
  for (const auto& id : ev.unverified_requirements)
    for (const auto& t : ev.tests)
      if (t.requirement == id && t.not_verified) {
        constexpr std::string_view prefix = "not verified: ";
        const std::string_view why = std::string_view(t.note).starts_with(prefix)
                                         ? std::string_view(t.note).substr(prefix.size())
                                         : std::string_view(t.note);
        items.push_back(fmt::format("{} ({}: {})", id, t.id, why));
        break;
      }
  return fmt::format("{}", fmt::join(items, "; "));
}

io::CheckResult evaluated(const PendingCheck& p, double alpha_each) {
  const TestResult t = p.eval(alpha_each);
  io::CheckResult c;
  c.id = p.id;
  c.requirement = p.requirement;
  c.statistic = t.statistic;
  if (std::isfinite(t.dof)) c.dof = t.dof;
  if (std::isfinite(t.lower)) c.lower = t.lower;
  if (std::isfinite(t.upper)) c.upper = t.upper;
  c.p_value = t.p_value;
  c.window = p.window;
  c.note = t.note;
  c.figure = p.figure;
  return c;
}

// Runs every requirement's check in its windows, clipped to the campaign.
CheckSink run_checks(const RequirementSet& reqs, const CampaignData& d, const Prediction& pred) {
  CheckSink sink;
  const AdaptiveNull null = adaptive_null(d.info, pred);
  const CheckInput in{d, pred, null, reqs.source};
  for (const io::Requirement& r : reqs.requirements) {
    if (r.applies_to == "adaptive" && !d.info.adaptive) {
      sink.not_applicable(r, r.id, "", not_adaptive(d.info));
      continue;
    }
    const CheckKind* kind = find_check(r.check);
    if (!kind)  // load_requirements refuses such a file; a set built in code may not
      throw io::InputError(reqs.source, 0,
                           fmt::format("requirement '{}': unknown check '{}'", r.id, r.check));
    for_each_window(r, d.info.duration, kind->per_window, "campaign", sink,
                    [&](const Window& w) { kind->run(r, w, in, sink); });
  }
  return sink;
}

}  // namespace

std::size_t decide_family(CheckSink sink, const RequirementSet& reqs, io::Evidence& ev) {
  // Two passes: the p-values first; the display regions at the Bonferroni level alpha / m.
  const std::size_t m = sink.pending.size();
  const double alpha_each = m ? ev.alpha_family / static_cast<double>(m) : ev.alpha_family;
  std::vector<io::CheckResult> out = std::move(sink.skipped);
  std::vector<double> pv;
  for (const auto& p : sink.pending) {
    io::CheckResult cr = evaluated(p, alpha_each);
    pv.push_back(std::isfinite(cr.p_value) ? cr.p_value : 0.0);
    out.push_back(std::move(cr));
  }
  // An empty family (every window beyond a short campaign) verifies nothing: the verdict is
  // "fail" with a message saying so, never a vacuous pass.
  const FamilyResult fam = m ? holm_family(pv, ev.alpha_family) : FamilyResult{};
  // The applicable entries of `out` are exactly the pending checks, in order.
  std::size_t k = 0;
  for (auto& cr : out) {
    if (!cr.applicable) continue;
    cr.p_adjusted = fam.adjusted_p[k];
    cr.passed = !fam.rejected[k];
    ++k;
  }
  // Requirement order in the output.
  auto rank = [&](const std::string& id) {
    for (std::size_t i = 0; i < reqs.requirements.size(); ++i)
      if (reqs.requirements[i].id == id) return i;
    return reqs.requirements.size();
  };
  std::stable_sort(out.begin(), out.end(), [&](const io::CheckResult& x, const io::CheckResult& y) {
    return rank(x.requirement) < rank(y.requirement);
  });
  ev.tests = std::move(out);
  for (const auto& cr : ev.tests)
    if (!cr.passed && std::find(ev.failed_requirements.begin(), ev.failed_requirements.end(),
                                cr.requirement) == ev.failed_requirements.end())
      ev.failed_requirements.push_back(cr.requirement);
  // A requirement that applies but was not wholly verified, and did not fail: the verdict
  // cannot be a pass (docs/cli.md, "Verification").
  for (const auto& cr : ev.tests)
    if (cr.not_verified && !io::requirement_failed(ev, cr.requirement) &&
        std::find(ev.unverified_requirements.begin(), ev.unverified_requirements.end(),
                  cr.requirement) == ev.unverified_requirements.end())
      ev.unverified_requirements.push_back(cr.requirement);
  ev.incomplete = ev.failed_requirements.empty() && !ev.unverified_requirements.empty();
  ev.pass = m > 0 && ev.failed_requirements.empty() && !ev.incomplete;

  if (ev.incomplete)
    ev.message = fmt::format(
        "incomplete: {} checks, none rejected at family-wise alpha {}; not verified: {}", m,
        ev.alpha_family, unverified_text(ev));
  else if (m > 0)
    ev.message =
        ev.pass ? fmt::format("pass: {} checks, none rejected at family-wise alpha {}", m,
                              ev.alpha_family)
                : fmt::format(
                      "fail: {} of {} checks rejected at family-wise alpha {}; failed "
                      "requirements: {}",
                      fam.rejections, m, ev.alpha_family, fmt::join(ev.failed_requirements, ", "));
  return m;
}

std::string nothing_verified(const io::Evidence& ev, std::string_view subject) {
  // Each reason once, in requirement order: a window beyond a short record, a check with no
  // form for this kind of evidence, a requirement for adaptive filters only.
  std::vector<std::string> why;
  for (const auto& t : ev.tests)
    if (!t.applicable && std::find(why.begin(), why.end(), t.note) == why.end())
      why.push_back(t.note);
  return fmt::format("{}: no applicable check on this {} ({}); nothing was verified",
                     ev.incomplete ? "incomplete" : "fail", subject, fmt::join(why, "; "));
}

RequirementSet start_evidence(const VerifyOptions& options, io::Evidence& ev) {
  RequirementSet reqs =
      options.requirement_set ? *options.requirement_set : load_requirements(options.requirements);
  // What a report needs to recompute this verdict (checked_evidence).
  ev.requirements_source = reqs.applied_as;
  ev.requirements_toml = reqs.text;
  ev.requirements_sha256 = io::sha256_hex(reqs.text);
  ev.alpha_family = options.alpha_family.value_or(reqs.alpha_family);
  if (const std::string why = alpha_problem("--alpha", ev.alpha_family); !why.empty())
    throw io::InputError("<command line>", 0, why);
  ev.requirements = reqs.requirements;
  return reqs;
}

void fit_to_record(RequirementSet& reqs, io::Evidence& ev, double duration) {
  resolve_windows(reqs, duration);
  ev.requirements = reqs.requirements;
}

io::Evidence verify_campaign(const std::filesystem::path& dir, const VerifyOptions& options) {
  io::Evidence ev;
  RequirementSet reqs = start_evidence(options, ev);
  const CampaignData d = read_campaign_data(dir);
  fit_to_record(reqs, ev, d.info.duration);
  ev.judged = {d.judged};
  ev.runs = d.info.runs;
  ev.estimator = d.info.estimator;
  ev.model = d.info.name;
  ev.model_kind = d.info.kind;
  const Prediction pred = predict(d.info);

  CheckSink sink = run_checks(reqs, d, pred);
  const std::size_t m = decide_family(std::move(sink), reqs, ev);
  add_estimates(ev, d, pred);
  ev.consistency = consistency_onset(d, ev.alpha_family);
  if (m == 0) ev.message = nothing_verified(ev, "campaign");
  return ev;
}

VerifySummary run_verify(const VerifyCommandOptions& o) {
  const std::filesystem::path dir(o.dir);
  if (!o.junit.empty()) check_junit_path(o.junit, dir);
  const io::Evidence ev = io::is_estimate_folder(dir) ? verify_recording(dir, o.verify)
                                                      : verify_campaign(dir, o.verify);
  io::OutputDir out(o.dir);
  // A report made from earlier evidence no longer shows this verdict.
  io::supersede_judgement(out, false);
  out.open(std::string(io::files::kEvidenceJson)) << ev.file_text();
  out.commit();
  if (!o.junit.empty()) write_junit(o.junit, {junit_source(dir, ev)});
  VerifySummary summary;
  summary.pass = ev.pass;
  summary.outcome = ev.pass ? io::Outcome::Done : io::Outcome::VerdictFail;
  summary.message = fmt::format("verdict: {} ({})\n", io::verdict_label(ev), ev.message);
  for (const auto& t : ev.tests)
    if (!t.passed)
      summary.message += fmt::format(
          "  rejected {} [{}] statistic {:.6g} outside [{:.6g}, {:.6g}], "
          "p = {:.3g} (Holm-adjusted {:.3g})\n",
          t.id, t.window, t.statistic, t.lower.value_or(NAN), t.upper.value_or(NAN), t.p_value,
          t.p_adjusted);
  summary.message +=
      fmt::format("evidence: {}\n",
                  (std::filesystem::path(o.dir) / std::string(io::files::kEvidenceJson)).string());
  if (!o.junit.empty()) summary.message += fmt::format("junit: {}\n", o.junit);
  return summary;
}

}  // namespace cmkf::verification
