// The report's figure, power-study and input-file sections, and the builder's shared helpers.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "report_builder.hpp"
#include "report_text.hpp"

namespace cmkf::reports::detail {

std::optional<JsonView> find_path(const JsonView& root, std::initializer_list<const char*> keys) {
  std::optional<JsonView> v = root;
  for (const char* k : keys) {
    if (!v || !v->is_object()) return std::nullopt;
    v = v->find(k);
  }
  return v;
}

std::string text_or(const std::optional<JsonView>& v, const std::string& fallback) {
  return v ? v->text() : fallback;
}

const std::string& Builder::anchor(const std::string& prefix, const std::string& id) {
  const std::string key = prefix + '\n' + id;
  if (const auto it = anchors.find(key); it != anchors.end()) return it->second;
  std::string a = make_anchor(prefix, id);
  for (int k = 2; used_anchors.count(a); ++k) a = make_anchor(prefix, id) + "-" + std::to_string(k);
  used_anchors.insert(a);
  return anchors.emplace(key, a).first->second;
}

Inline Builder::figure_link(const std::string& id) const {
  const auto it = figure_numbers.find(id);
  if (it == figure_numbers.end()) return {text("—")};
  // Built by appends: GCC 12 misreports `"#" + std::string` under -Werror=restrict.
  std::string html = "#";
  html += figure_anchor(id);
  std::string md = "figures/";
  md += id;
  md += ".svg";
  return {link(fmt::format("Figure {}", it->second), std::move(html), std::move(md))};
}

std::size_t Builder::failed_count() const {
  return static_cast<std::size_t>(
      std::count_if(reqs.begin(), reqs.end(), [](const auto& s) { return s.failed; }));
}

std::string Builder::campaign_size() const {
  const auto& c = in.campaign.info;
  std::string s = fmt::format("{} runs of {} s each (time step {} s", c.runs, shortest(c.duration),
                              shortest(c.dt));
  if (c.measure_every > 1) s += fmt::format(", a measurement every {} steps", c.measure_every);
  return s + ")";
}

void Builder::figures() {
  add_section(
      doc, 2, "figures", "Figures",
      {text(fmt::format("Bounds drawn on the figures are two-sided at level α = {} per point "
                        "(not adjusted for multiplicity); the pass/fail decisions are those of "
                        "the traceability matrix.",
                        shortest(alpha)))},
      "note");
  std::optional<FigureGroup> group;
  for (std::size_t i = 0; i < figure_blocks.size(); ++i) {
    const FigureGroup g = figure_set.figures[i].group;
    if (g == FigureGroup::kPower) continue;  // shown with the power study's table
    if (!group || *group != g) {
      group = g;
      doc.blocks.emplace_back(Heading{3, {}, group_title(g)});
    }
    doc.blocks.emplace_back(figure_blocks[i]);
  }
  if (!figure_set.omitted.empty()) {
    doc.blocks.emplace_back(Heading{3, {}, "Figures not drawn"});
    List l;
    for (const auto& o : figure_set.omitted) l.items.push_back({text(o)});
    doc.blocks.emplace_back(std::move(l));
  }
}

void Builder::power() {
  if (!in.power) return;
  const Power& p = *in.power;
  add_section(
      doc, 2, "power-study", "Power study",
      {text(fmt::format(
           "How often the verification fails: without a fault (false alarms: {} of {} "
           "campaigns, rate {}, interval {}; designed α_family = {}) and with injected faults "
           "of increasing magnitude, for campaigns of {} runs of {} s.",
           num(p.fa_alarms), num(p.fa_campaigns), num(p.fa_rate), region(p.fa_lower, p.fa_upper),
           num(p.alpha_family), num(p.runs), num(p.duration))),
       text(" See "), Span(figure_link(figure_ids::kPower).front()), text(".")});
  if (!p.false_alarms.empty()) {
    // Each correct filter (the fixed one, the adaptive one at the true model): its own rate.
    TableBlock fa{
        {"Correct filter", "Label", "Alarms / campaigns", "False-alarm rate", "Interval"}, {}, {}};
    for (const auto& c : p.false_alarms)
      fa.rows.push_back({cell(c.cls), cell(c.label),
                         cell(fmt::format("{} / {}", num(c.detections), num(c.campaigns)), "num"),
                         cell(num(c.rate), "num"), cell(region(c.lower, c.upper), "num")});
    doc.blocks.emplace_back(std::move(fa));
  }
  TableBlock t{
      {"Fault class", "Magnitude", "Label", "Detections / campaigns", "Detection rate", "Interval"},
      {},
      {}};
  for (const auto& c : p.classes)
    t.rows.push_back({cell(c.cls), cell(num(c.magnitude), "num"), cell(c.label),
                      cell(fmt::format("{} / {}", num(c.detections), num(c.campaigns)), "num"),
                      cell(num(c.rate), "num"), cell(region(c.lower, c.upper), "num")});
  doc.blocks.emplace_back(std::move(t));
  if (!p.thresholds.empty()) {
    // Where each curve crosses 0.5 and 0.99 (interpolated in log magnitude, with the crossings
    // of the Clopper-Pearson bounds as the interval).
    TableBlock th{
        {"Fault class", "Direction", "Detection probability", "Magnitude", "Interval", "Located"},
        {},
        {}};
    for (const auto& r : p.thresholds)
      th.rows.push_back({cell(r.cls), cell(r.direction + " 1"), cell(num(r.level), "num"),
                         cell(num(r.magnitude), "num"), cell(region(r.low, r.high), "num"),
                         cell(r.status)});
    doc.blocks.emplace_back(std::move(th));
  }
  for (std::size_t i = 0; i < figure_blocks.size(); ++i)
    if (figure_set.figures[i].group == FigureGroup::kPower)
      doc.blocks.emplace_back(figure_blocks[i]);
}

void Builder::files() {
  add_section(doc, 2, "files", "Input files and checksums",
              {text("The report rests on these files (SHA-256). manifest.sha256 beside this report "
                    "lists them together with the report files; check them with "),
               code("sha256sum -c manifest.sha256"), text(" in the campaign directory.")},
              "note");
  TableBlock t{{"File", "Bytes", "SHA-256"}, {}, {}};
  for (const auto& f : in.files)
    t.rows.push_back(
        {cell({code(f.relative)}), cell(std::to_string(f.bytes), "num"), cell({code(f.sha256)})});
  doc.blocks.emplace_back(std::move(t));
  const JsonView run = run_root();
  doc.blocks.emplace_back(Paragraph{
      {text(fmt::format("Campaign started {} and finished {} (run.json). Generated by "
                        "cmkf report from these files only: regenerating it gives the same "
                        "bytes.",
                        text_or(run.find("start_time"), kNotRecorded),
                        text_or(run.find("end_time"), kNotRecorded)))},
      "note"});
}

}  // namespace cmkf::reports::detail
