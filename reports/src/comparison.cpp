// write_comparison / run_compare: the paired estimator comparison (comparison.hpp). Reads and
// pairs the campaigns (comparison_data.cpp), then writes the tables (comparison_tables.cpp),
// the figures (comparison_figures.cpp) and the documents (comparison_document.cpp).
#include "cmkf/reports/comparison.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cmath>
#include <map>

#include "cmkf/error.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/format/input_paths.hpp"
#include "comparison_model.hpp"
#include "outputs.hpp"

namespace cmkf::reports {

namespace fs = std::filesystem;
using namespace detail;

ComparisonResult write_comparison(const fs::path& out, const std::vector<fs::path>& campaign_dirs,
                                  const ComparisonOptions& o) {
  return compare_campaigns(out, campaign_dirs, o, EvidenceCheck::kRecomputed);
}

ComparisonResult detail::compare_campaigns(const fs::path& out,
                                           const std::vector<fs::path>& campaign_dirs,
                                           const ComparisonOptions& o, EvidenceCheck check) {
  if (!(o.confidence > 0.0 && o.confidence < 1.0))
    throw cmkf::Error(fmt::format(
        "write_comparison: ComparisonOptions::confidence = {} is not in (0, 1)", o.confidence));
  if (!(o.sd_ratio_target > 0.0) || !(o.bias_target > 0.0) || !std::isfinite(o.consistent_by))
    throw cmkf::Error(
        fmt::format("write_comparison: targets must be positive and finite (sd ratio {}, bias "
                    "{}, consistent by {})",
                    o.sd_ratio_target, o.bias_target, o.consistent_by));
  if (campaign_dirs.size() < 2)
    throw io::InputError("<command line>", 0,
                         fmt::format("compare needs at least two campaign directories, got {}",
                                     campaign_dirs.size()));
  for (std::size_t i = 0; i < campaign_dirs.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (io::path_identity(campaign_dirs[i]) == io::path_identity(campaign_dirs[j]))
        throw io::InputError(
            "<command line>", 0,
            fmt::format("campaign directory {} is given twice", campaign_dirs[i].string()));
  // The comparison's outputs must not land in a campaign it reads: `cmkf report` on that
  // campaign would later replace its figures/ and leave the comparison's links broken.
  std::vector<std::string> inputs;
  for (const auto& d : campaign_dirs) inputs.push_back(d.string());
  io::refuse_output_in_inputs(out.string(), inputs);

  ComparisonResult result;
  std::vector<Entry> entries;
  for (const auto& dir : campaign_dirs) {
    entries.push_back(load_entry(dir, out, o.confidence, result.warnings, check));
    if (entries.size() > 1) require_paired(entries.front(), entries.back());
  }
  // Labels: the estimator's name, with the directory when two campaigns ran the same one.
  std::map<std::string, int> uses;
  for (const auto& e : entries) ++uses[e.estimator];
  for (auto& e : entries) {
    e.label = uses[e.estimator] > 1 ? fmt::format("{} ({})", e.estimator, e.dir) : e.estimator;
    result.estimators.push_back(e.label);
  }

  const Common common = common_of(entries.front());
  if (common.checkpoints.empty())
    throw io::InputError(entries.front().in.campaign.info.file, 0,
                         "model.checkpoints is empty: nothing to compare");
  for (std::size_t i = 1; i < entries.size(); ++i)
    if (const auto w = crb_mismatch(entries.front(), entries[i], common))
      result.warnings.push_back(*w);

  // Figures.
  ComparisonFigures built = comparison_figures(common, entries, o);
  RenderOptions render_options;
  render_options.width = 960.0;
  render_options.panel_height = 320.0;
  std::vector<FigureBlock> blocks;
  for (std::size_t i = 0; i < built.figures.size(); ++i) {
    blocks.push_back(render_block(built.figures[i], static_cast<int>(i + 1), built.titles[i],
                                  render_options, result.render_warnings));
    result.figures.push_back(blocks.back().id);
  }

  const Document doc = comparison_document(common, entries, o, blocks, built.omitted);
  const std::string json = comparison_json(common, entries, o).dump(2) + "\n";
  const std::string csv = comparison_csv(entries);
  const std::string html = to_html(doc);
  const std::string md = to_markdown(doc);
  write_document_set(out, blocks,
                     {{"comparison.json", json},
                      {"comparison.csv", csv},
                      {"comparison.md", md},
                      {"comparison.html", html}});
  result.json = out / "comparison.json";
  result.csv = out / "comparison.csv";
  result.markdown = out / "comparison.md";
  result.html = out / "comparison.html";
  result.message =
      fmt::format("comparison {}: {} estimators ({}), {} checkpoints, {} warnings",
                  result.html.string(), entries.size(), fmt::join(result.estimators, ", "),
                  common.checkpoints.size(), result.warnings.size());
  return result;
}

io::CommandSummary run_compare(const CompareCommandOptions& o) {
  if (o.out.empty()) throw io::InputError("<command line>", 0, "compare: missing --out OUT");
  std::vector<fs::path> dirs(o.dirs.begin(), o.dirs.end());
  const ComparisonResult r = write_comparison(o.out, dirs, o.compare);
  io::CommandSummary summary;
  summary.warnings = r.warnings;
  summary.message = fmt::format("comparison: {}\n", r.html.string());
  return summary;
}

}  // namespace cmkf::reports
