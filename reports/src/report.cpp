// write_report: reads the campaign directory, builds and renders the figures, assembles the
// document (report_builder.hpp) and writes report.html, report.md, figures/ and the manifest.
#include "cmkf/reports/report.hpp"

#include <fmt/format.h>

#include <cmath>
#include <map>
#include <set>

#include "cmkf/error.hpp"
#include "cmkf/format/sha256.hpp"
#include "outputs.hpp"
#include "report_builder.hpp"

namespace cmkf::reports {

namespace fs = std::filesystem;
using namespace detail;

namespace {

std::string document_title(const Inputs& in) {
  const auto& c = in.campaign.info;
  std::string s = "CMKF verification report: ";
  if (!in.campaign.is_seed()) s += fmt::format("model {}, ", c.name);
  s += fmt::format("seed {}, {} runs", c.seed, c.runs);
  return s;
}

// Removes figures/*.svg that a previous report wrote and this one does not (so figures/ never
// holds a stale figure of another campaign state).
void remove_stale_figures(const fs::path& fig_dir, const std::set<std::string>& keep) {
  std::error_code ec;
  if (!fs::is_directory(fig_dir, ec)) return;
  std::vector<fs::path> stale;
  for (const auto& entry : fs::directory_iterator(fig_dir, ec)) {
    const auto name = entry.path().filename().string();
    if (entry.path().extension() == ".svg" && name[0] != '.' && !keep.count(name))
      stale.push_back(entry.path());
  }
  for (const auto& p : stale) fs::remove(p, ec);
}

}  // namespace

ReportResult write_report(const fs::path& dir, const ReportOptions& options) {
  return write_campaign_report(dir, options, EvidenceCheck::kRecomputed);
}

ReportResult detail::write_campaign_report(const fs::path& dir, const ReportOptions& options,
                                           EvidenceCheck check) {
  if (!std::isnan(options.band_alpha) && !(options.band_alpha > 0.0 && options.band_alpha < 1.0))
    throw cmkf::Error(fmt::format("write_report: ReportOptions::band_alpha = {} is not in (0, 1)",
                                  options.band_alpha));

  const Inputs in = load_inputs(dir, options.max_raw_runs, check);
  ReportResult result;
  const double alpha = !std::isnan(options.band_alpha) ? options.band_alpha
                       : (in.evidence.alpha_family > 0.0 && in.evidence.alpha_family < 1.0)
                           ? in.evidence.alpha_family
                           : 0.01;

  // Figures: build, render, number.
  FigureSet fs_set = build_figures(in, {alpha});
  result.render_warnings = fs_set.warnings;
  std::vector<FigureBlock> blocks;
  std::map<std::string, int> numbers;
  for (std::size_t i = 0; i < fs_set.figures.size(); ++i) {
    const ReportFigure& rf = fs_set.figures[i];
    RenderOptions ro;
    ro.width = rf.width;
    ro.panel_height = rf.panel_height;
    FigureBlock fb = detail::render_block(rf.figure, static_cast<int>(i + 1), rf.title, ro,
                                          result.render_warnings);
    numbers[fb.id] = fb.number;
    result.figures.push_back(fb.id);
    blocks.push_back(std::move(fb));
  }

  const auto reqs = requirement_status(in, result.warnings);
  Builder b{in, alpha, reqs, numbers, blocks, fs_set, result.warnings};
  b.doc.title = document_title(in);
  b.banner();
  b.summary();
  b.contents();
  b.configuration();
  b.traceability();
  b.estimates();
  b.figures();
  b.power();
  b.files();

  const std::string html = to_html(b.doc);
  const std::string md = to_markdown(b.doc);

  // Manifest: inputs as read, then every output, sorted by path (sha256sum -c format).
  std::map<std::string, std::string> manifest;
  for (const auto& f : in.files) {
    manifest[f.relative] = f.sha256;
    result.inputs.push_back(f.relative);
  }
  for (const auto& fb : blocks) manifest[fb.md_path] = io::sha256_hex(fb.svg);
  manifest["report.html"] = io::sha256_hex(html);
  manifest["report.md"] = io::sha256_hex(md);
  std::string manifest_text;
  for (const auto& [path, hash] : manifest) manifest_text += hash + "  " + path + "\n";

  // Write everything to partial files, then move into place: figures first, so that a report
  // never links a figure that is missing.
  detail::write_document_set(
      dir, blocks, {{"report.html", html}, {"report.md", md}, {"manifest.sha256", manifest_text}});
  std::set<std::string> keep;
  for (const auto& fb : blocks) keep.insert(fb.id + ".svg");
  remove_stale_figures(dir / "figures", keep);
  // A report.pdf from an earlier run would no longer match report.html.
  std::error_code ec;
  fs::remove(dir / "report.pdf", ec);

  result.html = dir / "report.html";
  result.markdown = dir / "report.md";
  result.manifest = dir / "manifest.sha256";
  result.verdict = in.verdict();
  result.message = fmt::format(
      "report {}: verdict {}, {} requirements, {} tests, {} figures, {} "
      "input files, {} warnings",
      result.html.string(), result.verdict, reqs.size(), in.evidence.tests.size(), blocks.size(),
      in.files.size(), result.warnings.size());
  return result;
}

}  // namespace cmkf::reports
