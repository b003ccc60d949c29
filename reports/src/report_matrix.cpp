// The report's traceability matrix (requirement -> check -> test -> statistic, region,
// p-value, window, result, figure) and the table of noise-parameter estimates.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "report_builder.hpp"
#include "report_text.hpp"

namespace cmkf::reports::detail {

namespace {

std::string statistic_text(const io::CheckResult& t) {
  std::string s = num(t.statistic);
  if (t.dof) s += fmt::format(" (dof {})", num(*t.dof));
  return s;
}

}  // namespace

void Builder::traceability() {
  add_section(
      doc, 2, "traceability", "Traceability matrix",
      {text(fmt::format(
          "Each requirement, the check that verifies it, and each statistical test with its "
          "measured statistic, accepted region, p-value (raw and Holm-adjusted for the "
          "family-wise level α_family = {}), time window and outcome, linked to the figure "
          "that shows it.",
          shortest(in.evidence.alpha_family)))},
      "note");
  TableBlock t{{"Requirement", "Check", "Test", "Statistic", "Accepted region",
                "p-value (adjusted)", "Window", "Result", "Figure"},
               {},
               "matrix"};
  for (const auto& s : reqs) {
    const std::string statement =
        s.req ? s.req->statement : std::string("(not listed in evidence.json's requirements)");
    Inline req_cell{bold(s.id)};
    if (!statement.empty()) req_cell.push_back(text(" " + statement));
    if (s.req && !s.req->level.empty()) req_cell.push_back(text(" [level " + s.req->level + "]"));
    std::string check;
    if (s.req) {
      check = s.req->method;
      if (!s.req->check.empty()) {
        if (!check.empty()) check += ": ";
        check += s.req->check;
      }
    }
    const std::size_t n = std::max<std::size_t>(1, s.tests.size());
    for (std::size_t k = 0; k < n; ++k) {
      std::vector<Cell> row;
      Cell rc = cell(req_cell, s.failed ? "fail" : "");
      Cell cc = cell(check);
      if (k == 0) {
        rc.rowspan = cc.rowspan = static_cast<int>(n);
        rc.anchor = anchor("req-", s.id);
      } else {
        rc.covered = cc.covered = true;
      }
      row.push_back(std::move(rc));
      row.push_back(std::move(cc));
      if (s.tests.empty()) {
        row.push_back(cell("— (no test recorded)"));
        for (int i = 0; i < 4; ++i) row.push_back(cell("n/a", "na"));
        row.push_back(cell("NOT VERIFIED", "fail"));
        row.push_back(cell("—"));
        t.rows.push_back(std::move(row));
        continue;
      }
      const io::CheckResult& tr = *s.tests[k];
      Cell tc = cell({code(tr.id)});
      tc.anchor = anchor("test-", tr.id);
      row.push_back(std::move(tc));
      row.push_back(cell(tr.applicable ? statistic_text(tr) : std::string("n/a"), "num"));
      row.push_back(cell(region(tr.lower.value_or(kNaN), tr.upper.value_or(kNaN)), "num"));
      row.push_back(cell(tr.applicable
                             ? fmt::format("{} ({})", pnum(tr.p_value), pnum(tr.p_adjusted))
                             : std::string("n/a"),
                         "num"));
      const std::string window =
          !tr.window.empty() ? tr.window : (s.req ? windows_text(s.req->windows) : std::string());
      row.push_back(cell(window.empty() ? kNotRecorded : window, "nowrap"));
      if (tr.not_verified)
        row.push_back(cell("NOT VERIFIED", "fail"));
      else if (!tr.applicable)
        row.push_back(cell("NOT APPLICABLE", "na"));
      else
        row.push_back(cell(tr.passed ? "PASS" : "FAIL", tr.passed ? "pass" : "fail"));
      const std::string fig = resolve_figure_id(tr.figure);
      if (fig.empty()) {
        row.push_back(cell("—"));
      } else if (!figure_numbers.count(fig)) {
        warnings.push_back(fmt::format(
            "evidence.json: test '{}' refers to figure '{}', which this report does not contain",
            tr.id, tr.figure));
        row.push_back(cell(fmt::format("'{}' (not in this report)", tr.figure), "na"));
      } else {
        row.push_back(cell(figure_link(fig), "nowrap"));
      }
      t.rows.push_back(std::move(row));
    }
  }
  doc.blocks.emplace_back(std::move(t));

  List notes;
  for (const auto& tr : in.evidence.tests)
    if (!tr.note.empty()) notes.items.push_back({code(tr.id), text(": " + tr.note)});
  if (!notes.items.empty()) {
    doc.blocks.emplace_back(Heading{3, "test-notes", "How each test was computed"});
    doc.blocks.emplace_back(std::move(notes));
  }
}

void Builder::estimates() {
  const auto& e = in.evidence;
  doc.blocks.emplace_back(Heading{2, "estimates", "Noise-parameter estimates"});
  const std::size_t p = e.parameters.size();
  const auto at = [](const std::vector<double>& v, std::size_t i) {
    return i < v.size() ? v[i] : kNaN;
  };
  if (p == 0) {
    doc.blocks.emplace_back(
        Paragraph{{text(in.layout().parameters.empty()
                            ? "The model has no noise parameters θ: nothing is estimated."
                            : "Noise-parameter estimates: not recorded in evidence.json.")},
                  "note"});
    return;
  }
  TableBlock t{{"Parameter", "True value", "Final mean", "Final std (runs)", "Predicted std",
                "CRB std", "Spread ratio (observed / predicted)"},
               {},
               {}};
  for (std::size_t i = 0; i < p; ++i) {
    const double ratio = at(e.theta_final_std, i) / at(e.theta_predicted_std, i);
    t.rows.push_back({cell({code(e.parameters[i])}), cell(num(at(e.theta_true, i)), "num"),
                      cell(num(at(e.theta_final_mean, i)), "num"),
                      cell(num(at(e.theta_final_std, i)), "num"),
                      cell(num(at(e.theta_predicted_std, i)), "num"),
                      cell(num(at(e.theta_crb_std, i)), "num"), cell(num(ratio), "num")});
  }
  doc.blocks.emplace_back(Paragraph{
      {text(fmt::format(
          "The noise parameters θ{} at the end of the runs: the mean and run-to-run standard "
          "deviation over the runs, the asymptotic standard deviation the estimator's theory "
          "predicts and the Cramér-Rao bound (docs/math.md: Omega and the predicted spread; "
          "Whittle Fisher information and the Cramer-Rao bound). A ratio "
          "near 1 means the estimator is as precise as predicted.",
          in.campaign.is_seed() ? " (the seed's S_v per axis, m²/s³)" : ""))},
      "note"});
  doc.blocks.emplace_back(std::move(t));
}

}  // namespace cmkf::reports::detail
