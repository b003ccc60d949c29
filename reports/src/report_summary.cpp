// The report's verdict banner, contents and plain-language summary.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>

#include "report_builder.hpp"
#include "report_text.hpp"

namespace cmkf::reports::detail {

void Builder::banner() {
  const auto& e = in.evidence;
  Banner b;
  b.pass = e.pass;
  const std::size_t nf = failed_count();
  b.headline = b.pass ? fmt::format("VERDICT: PASS — all {} requirements met", reqs.size())
               : e.incomplete
                   ? fmt::format("VERDICT: INCOMPLETE — {} of {} requirements not verified",
                                 e.unverified_requirements.size(), reqs.size())
                   : fmt::format("VERDICT: FAIL — {} of {} requirements not met", nf, reqs.size());
  if (e.incomplete) {
    Inline line{text("Not verified (none failed; the checks' notes say why): ")};
    for (std::size_t i = 0; i < e.unverified_requirements.size(); ++i) {
      if (i) line.push_back(text(", "));
      const auto& id = e.unverified_requirements[i];
      line.push_back(anchor_link(id, anchor("req-", id)));
    }
    b.lines.push_back(line);
  } else if (!b.pass) {
    Inline line{text("Failed requirements: ")};
    bool first = true;
    for (const auto& s : reqs) {
      if (!s.failed) continue;
      if (!first) line.push_back(text(", "));
      first = false;
      line.push_back(anchor_link(s.id, anchor("req-", s.id)));
    }
    if (first) line.push_back(text("none listed"));
    b.lines.push_back(line);
  }
  // Holm's procedure holds the family-wise error rate at alpha_family under any dependence
  // between the tests (docs/math.md, "Holm's family and the designed false-alarm rate"): that is
  // the designed false-alarm probability.
  b.lines.push_back({text(fmt::format(
      "Family-wise significance level α_family = {0}; designed false-alarm probability {0} (the "
      "chance that a correct filter fails this verification).",
      shortest(e.alpha_family)))});
  b.lines.push_back({text("Campaign: " + campaign_size() + ".")});
  if (!e.message.empty()) b.lines.push_back({text(e.message)});
  doc.blocks.emplace_back(std::move(b));
}

void Builder::contents() {
  doc.blocks.emplace_back(Heading{2, "contents", "Contents"});
  List l;
  l.items.push_back({anchor_link("Summary in plain language", "summary")});
  l.items.push_back({anchor_link("Configuration and provenance", "configuration")});
  l.items.push_back({anchor_link("Traceability matrix", "traceability")});
  l.items.push_back({anchor_link("Noise-parameter estimates", "estimates")});
  l.items.push_back({anchor_link("Figures", "figures")});
  if (in.power) l.items.push_back({anchor_link("Power study", "power-study")});
  l.items.push_back({anchor_link("Input files and checksums", "files")});
  doc.blocks.emplace_back(std::move(l));
}

void Builder::what_was_tested() {
  const auto& info = in.campaign.info;
  const auto& l = info.layout;
  const std::string estimator =
      info.adaptive ? fmt::format("with the '{}' noise estimator", info.estimator)
                    : fmt::format("'{}', with fixed noise parameters", info.estimator);
  std::string what;
  if (in.campaign.is_seed()) {
    what = fmt::format(
        "A navigation filter (the Covariance Matching Kalman Filter, {}) estimates position, "
        "velocity and the bias of an accelerometer on a rotating table from noisy "
        "measurements, and at the same time estimates how noisy the accelerometer is (S_v).",
        estimator);
  } else {
    const std::string every =
        info.measure_every > 1 ? fmt::format(" every {} steps", info.measure_every) : "";
    what = fmt::format(
        "A Kalman filter ({}) estimates the {} states of model '{}' ({}) from {} measured "
        "component{} ({}){}{}.",
        estimator, l.n(), info.name, fmt::join(l.states, ", "), l.m(), l.m() == 1 ? "" : "s",
        fmt::join(l.measurements, ", "), every,
        l.parameters.empty()
            ? std::string()
            : fmt::format(", with {} noise parameters ({})", l.p(), fmt::join(l.parameters, ", ")));
  }
  doc.blocks.emplace_back(Paragraph{
      {bold("What was tested."),
       text(fmt::format(
           " {} It ran on simulated data, where the truth is known: {}. It was checked against "
           "{} requirements with {} statistical tests: are its errors as small as it claims "
           "(consistency), are its residuals unpredictable (whiteness), and does its noise "
           "estimate converge to the truth.",
           what, campaign_size(), reqs.size(), in.evidence.tests.size()))},
      {}});
}

void Builder::failed_list() {
  const auto& e = in.evidence;
  const std::size_t nf = failed_count();
  if (nf == 0) {
    doc.blocks.emplace_back(
        Paragraph{{bold("Result: every requirement passed."),
                   text(fmt::format(" Even a perfect filter fails this verification by chance with "
                                    "probability {}, so a pass is strong evidence that the filter "
                                    "behaves as designed in this scenario (it says nothing about "
                                    "scenarios that were not simulated).",
                                    pnum(e.alpha_family)))},
                  {}});
    return;
  }
  doc.blocks.emplace_back(
      Paragraph{{bold(fmt::format("Result: {} of {} requirements failed.", nf, reqs.size())),
                 text(fmt::format(" {} passed. A failure is not a chance event: the tests are "
                                  "designed so that a correct filter fails with probability {} "
                                  "at most.",
                                  reqs.size() - nf, pnum(e.alpha_family)))},
                {}});
  List l;
  for (const auto& s : reqs) {
    if (!s.failed) continue;
    Inline item{anchor_link(s.id, anchor("req-", s.id))};
    if (s.req && !s.req->statement.empty()) {
      std::string st = s.req->statement;
      while (!st.empty() && (st.back() == '.' || st.back() == ' ')) st.pop_back();
      item.push_back(text(" (" + st + ")"));
    }
    const io::CheckResult* worst = nullptr;
    for (const auto* t : s.tests)
      if (!t->passed && (!worst || t->p_value < worst->p_value)) worst = t;
    if (s.tests.empty()) {
      item.push_back(text(": no test was recorded for it, so it is not verified."));
    } else if (worst) {
      item.push_back(text(fmt::format(
          ": test {} measured {}, outside the accepted range {}{}. This means {}.", worst->id,
          num(worst->statistic), region(worst->lower.value_or(kNaN), worst->upper.value_or(kNaN)),
          worst->window.empty()
              ? std::string()
              : (worst->window.rfind("t =", 0) == 0 ? " at " : " over ") + worst->window,
          failure_meaning(*worst, s.req))));
    } else {
      item.push_back(
          text(": its tests pass individually but fail after the multiple-testing "
               "adjustment (see the matrix)."));
    }
    l.items.push_back(std::move(item));
  }
  doc.blocks.emplace_back(std::move(l));
}

void Builder::time_behaviour() {
  // What the data show over time, independent of the pass/fail decisions.
  const NeesEpisodes ep = nees_episodes(in, alpha);
  if (!ep.available) return;
  std::string s;
  if (ep.above.empty() && ep.below.empty()) {
    s = "Over the whole run the average NEES stays mostly inside its acceptance region: the "
        "filter's reported uncertainty matches its actual errors.";
  } else {
    std::vector<std::string> parts;
    for (const auto& sp : ep.above)
      parts.push_back(fmt::format("overconfident {} (its errors are larger than it reports)",
                                  span_text(sp, ep.t_end)));
    for (const auto& sp : ep.below)
      parts.push_back(fmt::format("pessimistic {} (it reports more uncertainty than it has)",
                                  span_text(sp, ep.t_end)));
    const auto it = figure_numbers.find(figure_ids::kNees);
    s = fmt::format("Over time, the Monte Carlo average NEES (Figure {}) shows the filter {}.",
                    it == figure_numbers.end() ? 0 : it->second, join(parts, "; and "));
    if (!ep.above.empty() && ep.above.front().first <= 0.0 && in.campaign.info.adaptive)
      s += " An early overconfident phase is typical of the adaptive filter while its noise "
           "estimate converges from its initial guess.";
  }
  doc.blocks.emplace_back(Paragraph{{text(s)}, {}});
}

void Builder::estimates_summary() {
  const auto& e = in.evidence;
  if (e.parameters.empty() || e.theta_true.size() != e.parameters.size() ||
      e.theta_final_mean.size() != e.parameters.size() ||
      e.theta_final_std.size() != e.parameters.size() ||
      e.theta_predicted_std.size() != e.parameters.size())
    return;
  // A filter that estimates no noise parameter has no estimate to summarise.
  if (std::none_of(e.theta_final_mean.begin(), e.theta_final_mean.end(),
                   [](double v) { return std::isfinite(v); })) {
    doc.blocks.emplace_back(Paragraph{
        {text("The filter estimates no noise parameter: its noise is fixed, and only its "
              "consistency is verified.")},
        {}});
    return;
  }
  std::vector<std::string> parts;
  for (std::size_t i = 0; i < e.parameters.size(); ++i) {
    const double truth = e.theta_true[i];
    parts.push_back(fmt::format(
        "{}: {} on average against a true {}{}, run-to-run spread {} where the theory predicts "
        "{}",
        e.parameters[i], num(e.theta_final_mean[i]), num(truth),
        truth != 0.0 ? fmt::format(" ({:+.1f} %)", 100.0 * (e.theta_final_mean[i] - truth) / truth)
                     : std::string(),
        num(e.theta_final_std[i]), num(e.theta_predicted_std[i])));
  }
  doc.blocks.emplace_back(Paragraph{
      {text(fmt::format("The noise-parameter estimates at the end of the runs{}: {}. A spread "
                        "close to the prediction means the estimator behaves as its theory says; "
                        "a mean close to the truth means it is unbiased.",
                        in.campaign.is_seed() ? " (m²/s³)" : "", join(parts, "; ")))},
      {}});
}

void Builder::summary() {
  doc.blocks.emplace_back(Heading{2, "summary", "Summary in plain language"});
  what_was_tested();
  failed_list();
  time_behaviour();
  estimates_summary();
  if (in.power && !in.power->classes.empty()) {
    const auto& p = *in.power;
    doc.blocks.emplace_back(
        Paragraph{{text(fmt::format("A separate power study measured how often the verification "
                                    "raises an alarm: {} of {} campaigns without a fault (false "
                                    "alarms), and per injected fault the detection rates shown in ",
                                    num(p.fa_alarms), num(p.fa_campaigns))),
                   anchor_link("the power study", "power-study"), text(".")},
                  {}});
  }
  doc.blocks.emplace_back(Paragraph{
      {text("How to read the rest: the "), anchor_link("traceability matrix", "traceability"),
       text(" lists every requirement with the test that checks it, the measured value, the "
            "accepted range, the p-value and the figure that shows it; every figure's caption "
            "says what a correct filter looks like on it. The "),
       anchor_link("configuration", "configuration"),
       text(" section identifies exactly what was run and how to run it again.")},
      "note"});
}

}  // namespace cmkf::reports::detail
