// The paired comparison's document (comparison.md / comparison.html): introduction, summary
// table at the last checkpoint, efficiency per checkpoint, the comparison targets, a section
// per estimator with its consistency windows, the figures and the input files.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cmath>

#include "comparison_model.hpp"

namespace cmkf::reports::detail {

namespace {
struct DocBuilder {
  const Common& c;
  const std::vector<Entry>& entries;
  const ComparisonOptions& o;
  const std::vector<FigureBlock>& figures;
  const std::vector<std::string>& omitted;
  Document doc{};

  void add(Block b) { doc.blocks.push_back(std::move(b)); }
  void heading(int level, std::string id, std::string title) {
    add(Heading{level, std::move(id), std::move(title)});
  }
  void paragraph(Inline content) { add(Paragraph{std::move(content), {}}); }
  void note(std::string s) { add(Paragraph{{text(std::move(s))}, "note"}); }

  std::size_t last() const { return c.checkpoints.size() - 1; }
  std::string level() const { return fmt::format("{:g} %", 100.0 * o.confidence); }
  std::string names() const { return fmt::format("{}", fmt::join(c.parameters, "; ")); }

  void intro() {
    std::vector<std::string> labels;
    for (const auto& e : entries) labels.push_back(e.label);
    std::vector<std::string> truth;
    for (std::size_t i = 0; i < c.parameters.size(); ++i)
      truth.push_back(fmt::format("{} = {}", c.parameters[i], shortest(c.truth[i])));
    add(Paragraph{
        {text(fmt::format(
            "Paired comparison of {} estimators ({}) of the noise parameters of model '{}' on the "
            "same simulated data: the campaigns share the seed {}, {} runs of {} s (time step {} "
            "s{}) and the truth ({}), so every run feeds the same truth and measurements to each "
            "estimator and the differences below are the estimators' alone. The Monte Carlo mean "
            "and spread are computed from each campaign's runs.csv, the Cramér-Rao bound (CRB), "
            "the estimators' own predictions and the consistency windows come from its "
            "evidence.json.",
            entries.size(), fmt::join(labels, ", "), c.model, c.seed_text, c.runs_text,
            shortest(c.duration), shortest(c.dt),
            c.measure_every > 1 ? fmt::format(", a measurement every {} steps", c.measure_every)
                                : std::string(),
            fmt::join(truth, ", ")))},
        {}});
    List l;
    l.items.push_back({anchor_link("Summary", "summary")});
    for (const auto& e : entries)
      l.items.push_back({anchor_link("Estimator " + e.label, make_anchor("est-", e.label))});
    l.items.push_back({anchor_link("Figures", "figures")});
    l.items.push_back({anchor_link("Campaigns and input files", "files")});
    add(std::move(l));
  }

  void summary() {
    const std::size_t k = last();
    heading(2, "summary", "Summary");
    note(fmt::format(
        "At the last checkpoint (t = {}), per parameter \"{}\": the relative bias of the "
        "estimate (mean / truth − 1, ± its standard error), its relative run-to-run standard "
        "deviation, that deviation over the CRB's, and the efficiency (CRB variance / "
        "observed variance). The verdict is the campaign's own (cmkf verify); NEES/NIS "
        "consistent from: the start of the first consistency window from which every later "
        "window passes both tests. Runs lost: runs in which a raw estimate was refused "
        "(inadmissible), with the mean number of refused steps per run, and divergent runs "
        "(the NEES or NIS undefined, or a raw estimate at the last checkpoint not finite, not "
        "positive, or more than a factor {} from the truth).",
        seconds(c.checkpoints[k]), names(), shortest(kDivergenceFactor)));
    TableBlock t{{"Estimator", "Verdict", "Failed requirements", "Relative bias", "Relative sd",
                  "sd / CRB", "Efficiency", "NEES/NIS consistent from", "Runs lost"},
                 {},
                 {}};
    for (const auto& e : entries) {
      const bool pass = e.in.evidence.pass;
      const auto& failed = e.in.evidence.failed_requirements;
      t.rows.push_back(
          {cell({anchor_link(e.label, make_anchor("est-", e.label))}),
           cell(io::verdict_label(e.in.evidence), pass ? "pass" : "fail"),
           cell(failed.empty() ? std::string("none") : fmt::format("{}", fmt::join(failed, ", "))),
           cell(per_parameter(e, k, bias_text), "num"),
           cell(per_parameter(e, k, [](const Point& p) { return percent(p.rel_sd); }), "num"),
           cell(per_parameter(e, k, [](const Point& p) { return ratio(p.sd_over_crb); }), "num"),
           cell(per_parameter(e, k, [](const Point& p) { return ratio(p.efficiency); }), "num"),
           cell(consistency_text(e.in.evidence.consistency), "num"),
           cell(health_text(e.health), "num")});
    }
    add(std::move(t));

    heading(3, "efficiency", "Efficiency at each checkpoint");
    std::vector<std::string> header{"Estimator"};
    for (const double cp : c.checkpoints) header.push_back("t = " + seconds(cp));
    TableBlock te{header, {}, {}};
    for (const auto& e : entries) {
      std::vector<Cell> row{cell(e.label)};
      for (std::size_t i = 0; i < c.checkpoints.size(); ++i)
        row.push_back(
            cell(per_parameter(e, i, [](const Point& p) { return ratio(p.efficiency); }), "num"));
      te.rows.push_back(std::move(row));
    }
    note(fmt::format(
        "CRB variance / Monte Carlo variance of each estimate, \"{}\" (n/a where the estimate "
        "does not move or the bound is undefined).",
        names()));
    add(std::move(te));
    targets();
  }

  void targets() {
    const std::size_t k = last();
    heading(3, "targets", "Against the comparison targets");
    note(fmt::format(
        "The targets an efficient adaptive estimator is expected to meet (ComparisonOptions): "
        "a spread at most {:g} × the CRB and a relative bias below {} at the last checkpoint, "
        "and NEES/NIS consistent from {} on. They are shown next to the measured values and "
        "decide nothing; the verdicts are the campaigns' requirements.",
        o.sd_ratio_target, percent(o.bias_target), seconds(o.consistent_by)));
    List l;
    for (const auto& e : entries) {
      // The worst parameter; undefined when any is.
      double worst_ratio = -1.0, worst_bias = -1.0;
      for (const auto& pr : e.parameters) {
        const Point& p = pr.points[k];
        worst_ratio = std::isnan(worst_ratio) || std::isnan(p.sd_over_crb)
                          ? kNaN
                          : std::max(worst_ratio, p.sd_over_crb);
        worst_bias = std::isnan(worst_bias) || std::isnan(p.rel_bias)
                         ? kNaN
                         : std::max(worst_bias, std::abs(p.rel_bias));
      }
      auto verdict = [](bool ok, bool known) {
        return known ? (ok ? std::string("met") : std::string("not met")) : "n/a";
      };
      const auto& cs = e.in.evidence.consistency;
      const bool cons_ok = cs.consistent_from && *cs.consistent_from <= o.consistent_by;
      l.items.push_back(
          {bold(e.label + ":"),
           text(fmt::format(
               " spread at most {:g} × CRB: {} (worst parameter {}); |bias| below {}: {} (worst "
               "parameter {}); NEES/NIS consistent from {} on: {} ({}).",
               o.sd_ratio_target,
               verdict(worst_ratio <= o.sd_ratio_target, std::isfinite(worst_ratio)),
               ratio(worst_ratio), percent(o.bias_target),
               verdict(worst_bias < o.bias_target, std::isfinite(worst_bias)), percent(worst_bias),
               seconds(o.consistent_by), verdict(cons_ok, true),
               cs.consistent_from ? "consistent from " + seconds(*cs.consistent_from)
                                  : std::string("not consistent within the campaign")))});
    }
    add(std::move(l));
    note(
        fmt::format("These are point estimates from {} runs: the {} intervals in the "
                    "tables and figures show how far chance alone moves them.",
                    c.runs_text, level()));
  }

  void estimator(const Entry& e) {
    heading(2, make_anchor("est-", e.label), "Estimator " + e.label);
    const auto& ev = e.in.evidence;
    const auto& failed = ev.failed_requirements;
    paragraph({text("Campaign "), code(e.dir),
               text(fmt::format(" (estimator \"{}\"); verdict ", e.estimator)),
               bold(io::verdict_label(ev)),
               text(!ev.message.empty() ? " (" + ev.message + ")."
                    : failed.empty()
                        ? std::string(".")
                        : fmt::format(", failed requirements: {}.", fmt::join(failed, ", ")))});
    TableBlock t{{"t [s]", "Parameter", "Mean estimate", "Relative bias ± s.e.",
                  fmt::format("Relative sd [{} interval]", level()), "Relative sd, CRB", "sd / CRB",
                  fmt::format("Efficiency [{} interval]", level()), "Own predicted relative sd"},
                 {},
                 {}};
    const auto with_interval = [](const std::string& v, const std::string& lo,
                                  const std::string& hi) {
      return v == "n/a" ? v : fmt::format("{} [{}, {}]", v, lo, hi);
    };
    for (std::size_t i = 0; i < c.checkpoints.size(); ++i)
      for (std::size_t a = 0; a < e.parameters.size(); ++a) {
        const Point& p = e.parameters[a].points[i];
        Cell tc = cell(shortest(p.t), "num");
        if (a == 0)
          tc.rowspan = static_cast<int>(e.parameters.size());
        else
          tc.covered = true;
        t.rows.push_back({std::move(tc), cell({code(e.parameters[a].parameter)}),
                          cell(na_or(p.mean, "{:.4g}"), "num"), cell(bias_text(p), "num"),
                          cell(with_interval(percent(p.rel_sd), percent(p.rel_sd_lower),
                                             percent(p.rel_sd_upper)),
                               "num"),
                          cell(percent(p.rel_crb), "num"), cell(ratio(p.sd_over_crb), "num"),
                          cell(with_interval(ratio(p.efficiency), ratio(p.efficiency_lower),
                                             ratio(p.efficiency_upper)),
                               "num"),
                          cell(percent(p.rel_predicted), "num")});
      }
    add(std::move(t));

    std::vector<std::string> slopes;
    for (const auto& pr : e.parameters)
      if (pr.slope) slopes.push_back(fmt::format("{} {:.3f}", pr.parameter, pr.slope->slope));
    note(slopes.empty()
             ? std::string("Log-log slope of the spread: not computed (fewer than three "
                           "checkpoints with a positive spread).")
             : fmt::format("Log-log slope of the spread against time over the checkpoints "
                           "(−1/2 for an estimator whose error falls as 1/√t): {}. Its test "
                           "is the campaign's convergence-rate requirement (slope of the RMS "
                           "error, with its spread from a bootstrap over whole runs, since the "
                           "checkpoints share the runs).",
                           fmt::join(slopes, "; ")));

    const auto& cs = ev.consistency;
    add(Paragraph{
        {bold("Consistency during convergence:"),
         text(fmt::format(" {}. Per-run averages of NEES ({} dof) and NIS ({} dof) over "
                          "consecutive windows of {}, each tested at level {} (evidence.json).",
                          cs.note.empty() ? consistency_text(cs) : cs.note, c.n, c.m,
                          seconds(cs.window_length), na_or(cs.alpha_each, "{:.3g}")))},
        {}});
    if (cs.windows.empty()) return;
    TableBlock w{{"Window [s]", "NEES", "p", "NIS", "p", "Result"}, {}, {}};
    for (const auto& win : cs.windows)
      w.rows.push_back(
          {cell(fmt::format("[{}, {}]", shortest(win.t_start), shortest(win.t_end)), "num"),
           cell(na_or(win.nees, "{:.4g}"), "num"), cell(na_or(win.nees_p, "{:.3g}"), "num"),
           cell(na_or(win.nis, "{:.4g}"), "num"), cell(na_or(win.nis_p, "{:.3g}"), "num"),
           cell(win.passed ? "PASS" : "FAIL", win.passed ? "pass" : "fail")});
    add(std::move(w));
  }

  void figure_section() {
    heading(2, "figures", "Figures");
    for (const auto& f : figures) add(f);
    if (omitted.empty()) return;
    List l;
    for (const auto& s : omitted) l.items.push_back({text(s)});
    add(std::move(l));
  }

  void files() {
    heading(2, "files", "Campaigns and input files");
    std::vector<std::string> cps, truth;
    for (const double t : c.checkpoints) cps.push_back(shortest(t));
    for (std::size_t i = 0; i < c.parameters.size(); ++i)
      truth.push_back(fmt::format("{} = {}", c.parameters[i], shortest(c.truth[i])));
    TableBlock common{{"Shared by every campaign", "Value"}, {}, {}};
    common.rows.push_back({cell("model"), cell(c.model)});
    common.rows.push_back({cell("seed"), cell(c.seed_text, "num")});
    common.rows.push_back({cell("runs"), cell(c.runs_text, "num")});
    common.rows.push_back({cell("time step dt [s]"), cell(shortest(c.dt), "num")});
    common.rows.push_back(
        {cell("measurement every [steps]"), cell(std::to_string(c.measure_every), "num")});
    common.rows.push_back({cell("duration [s]"), cell(shortest(c.duration), "num")});
    common.rows.push_back(
        {cell("true noise parameters"), cell(fmt::format("{}", fmt::join(truth, ", ")))});
    common.rows.push_back({cell("checkpoints [s]"), cell(fmt::format("{}", fmt::join(cps, ", ")))});
    add(std::move(common));
    note(
        "The comparison rests on these files (SHA-256, paths relative to this "
        "directory); regenerating it from them gives the same bytes.");
    TableBlock t{{"File", "Bytes", "SHA-256"}, {}, {}};
    for (const auto& e : entries)
      for (const auto& f : e.in.files)
        t.rows.push_back({cell({code(e.dir + "/" + f.relative)}),
                          cell(std::to_string(f.bytes), "num"), cell({code(f.sha256)})});
    add(std::move(t));
  }
};

}  // namespace

Document comparison_document(const Common& c, const std::vector<Entry>& entries,
                             const ComparisonOptions& o, const std::vector<FigureBlock>& figures,
                             const std::vector<std::string>& omitted) {
  DocBuilder b{c, entries, o, figures, omitted};
  b.doc.title = fmt::format("CMKF estimator comparison: model {}, seed {}, {} runs", c.model,
                            c.seed_text, c.runs_text);
  b.intro();
  b.summary();
  for (const auto& e : entries) b.estimator(e);
  b.figure_section();
  b.files();
  return std::move(b.doc);
}

}  // namespace cmkf::reports::detail
