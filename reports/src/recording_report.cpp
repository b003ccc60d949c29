// `cmkf report ESTIMATE_DIR` (report.hpp): the auditor report of one recording: its verdict
// (evidence.json of `cmkf verify`), requirement -> check -> result, the innovations against
// time with their +-3 sigma bands, the NIS with its region, the innovations' autocorrelation
// with its bound, the parameter estimate with its 95% band, and the input and output files
// with their SHA-256. Every data file is checked against estimate.json's records before it is
// read (docs/architecture.md, "Integrity").
#include <fmt/format.h>

#include <boost/math/distributions/normal.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>

#include "allan_figure.hpp"
#include "cmkf/format/campaign_format.hpp"
#include "cmkf/format/csv.hpp"
#include "cmkf/format/estimate_format.hpp"
#include "cmkf/format/estimator_name.hpp"
#include "cmkf/format/evidence_format.hpp"
#include "cmkf/format/file_records.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/format/json_file.hpp"
#include "cmkf/format/sha256.hpp"
#include "cmkf/format/text_file.hpp"
#include "cmkf/reports/report.hpp"
#include "cmkf/reports/svg_plot.hpp"
#include "cmkf/verification/allan.hpp"
#include "cmkf/verification/evidence.hpp"
#include "cmkf/verification/statistics.hpp"
#include "document.hpp"
#include "outputs.hpp"
#include "recording_inputs.hpp"

namespace cmkf::reports {

namespace {

namespace fs = std::filesystem;
using namespace detail;

RecordingInputs load(const fs::path& dir) {
  RecordingInputs in;
  const std::string where = (dir / io::files::kEstimateJson).string();
  const std::string estimate_text = io::read_text_file(where);
  in.estimate = io::parse_json_text(estimate_text, where);
  const std::string tag =
      in.estimate.is_object() ? in.estimate.value("format", std::string()) : std::string();
  if (tag != io::kEstimateFormat && tag != io::kEstimateFormatOldEstimatorName &&
      tag != io::kModelEstimateFormat)
    throw io::InputError(where, 0,
                         fmt::format("not a cmkf estimate folder: \"format\" must be \"{}\" or "
                                     "\"{}\"",
                                     io::kEstimateFormat, io::kModelEstimateFormat));
  io::check_file_records(dir, in.estimate, where);
  io::check_run_tie(dir, "estimate_json_sha256", io::files::kEstimateJson,
                    io::sha256_hex(estimate_text));
  // Shown as the current format names it (estimator_name.hpp); the records hold the bytes.
  if (tag == io::kEstimateFormatOldEstimatorName && in.estimate.contains("estimator") &&
      in.estimate["estimator"].is_string())
    in.estimate["estimator"] =
        io::current_estimator_name(in.estimate["estimator"].get<std::string>());
  const std::string ev_path = (dir / io::files::kEvidenceJson).string();
  if (!fs::exists(ev_path))
    throw io::InputError(ev_path, 0,
                         "missing: run `cmkf verify` on the folder first (the report shows its "
                         "verdict)");
  const std::string ev_text = io::read_text_file(ev_path);
  // The verdict shown is the one the checked data give, never the file's word for it.
  in.evidence = verification::checked_evidence(dir);
  if (in.evidence.model_kind != "recording")
    throw io::InputError(ev_path, 0, "the evidence is not of a recording (model_kind)");
  in.files.emplace_back(std::string(io::files::kEstimateJson), io::sha256_hex(estimate_text));
  in.files.emplace_back(std::string(io::files::kEvidenceJson), io::sha256_hex(ev_text));
  // history.csv and innovations.csv: read as they stream by (recording_inputs.hpp).
  read_recording_data(dir, in);
  return in;
}

std::vector<double> column_of(const std::vector<std::vector<double>>& rows, std::size_t c) {
  std::vector<double> v;
  v.reserve(rows.size());
  for (const auto& r : rows) v.push_back(r[c]);
  return v;
}

// Column `name` of innovations.csv in `rows` (its rows kept, or its edited ones).
std::vector<double> innovation_column(const RecordingInputs& in,
                                      const std::vector<std::vector<double>>& rows,
                                      const std::string& name) {
  return column_of(rows, column_index(in.innovations_header, name, "innovations.csv"));
}

// The caption's note for a figure drawn from a long record's rows reduced (RowReducer).
std::string reduced_note(bool reduced, std::uintmax_t rows) {
  if (!reduced) return {};
  return fmt::format(
      " The record's {} rows are drawn through, per run of consecutive rows far narrower than a "
      "pixel column, its first, its last, and each curve's lowest and highest.",
      rows);
}

Figure innovations_figure(const RecordingInputs& in) {
  const auto& names = in.names;
  const std::size_t rows = (names.size() + 1) / 2;
  Figure fig("innovations", rows, 2);
  const auto t = innovation_column(in, in.innovations, "t");
  const auto et = innovation_column(in, in.edited, "t");
  for (std::size_t k = 0; k < names.size(); ++k) {
    const auto nu = innovation_column(in, in.innovations, "nu_" + names[k]);
    const auto sd = innovation_column(in, in.innovations, "nu_sd_" + names[k]);
    std::vector<double> lo(sd.size()), hi(sd.size());
    for (std::size_t i = 0; i < sd.size(); ++i) {
      lo[i] = -3.0 * sd[i];
      hi[i] = 3.0 * sd[i];
    }
    Plot& p = fig.panel(k / 2, k % 2);
    p.set_title(fmt::format("innovation {}", names[k]));
    p.set_x_axis({"time [s]"});
    p.set_y_axis({names[k]});
    p.add_band(t, lo, hi, {.legend = "±3σ (the filter's S)"});
    p.add_line(t, nu, {.legend = "ν", .width = 0.8});
    if (!in.edited.empty())
      p.add_markers(et, innovation_column(in, in.edited, "nu_" + names[k]),
                    {.legend = "edited by the gate", .color = Color::kVermillion});
  }
  fig.set_caption(fmt::format(
      "Each fix component's innovation ν = z − H x⁻ against time, with the ±3√S_jj band the "
      "filter predicts. A consistent filter keeps about 99.7% of the points inside. Fixes the "
      "innovation gate edited, if any, are marked: their innovation is the prediction's, and "
      "the filter did not use them.{}{}",
      reduced_note(in.innovations_reduced, in.updates),
      in.edited_count > in.edited.size()
          ? fmt::format(" The first {} of the {} edited fixes are marked.", in.edited.size(),
                        in.edited_count)
          : std::string()));
  return fig;
}

Figure nis_figure(const RecordingInputs& in, double alpha) {
  const int m = static_cast<int>(in.names.size());
  Figure fig("recording_nis");
  Plot& p = fig.panel();
  const auto tm = column_of(in.nis_average, 0);
  const auto avg = column_of(in.nis_average, 1);
  p.set_x_axis({"time [s]"});
  p.set_y_axis({"NIS"});
  if (!tm.empty()) {
    // The region of an average of kNisAverage chi2(m) values: chi2(m N) / N.
    const auto region = verification::chi2_average_region(static_cast<int>(kNisAverage), m, alpha);
    std::vector<double> lo(tm.size(), region.lower), hi(tm.size(), region.upper);
    p.add_band(tm, lo, hi,
               {.legend = fmt::format("{:g}% region of the average", 100 * (1 - alpha))});
    p.add_line(tm, avg, {.legend = fmt::format("moving average over {} updates", kNisAverage)});
  }
  p.add_hline(m, {.legend = fmt::format("m = {}", m)});
  fig.set_caption(fmt::format(
      "The NIS averaged over the last {} updates, against the two-sided {:g}% region of such an "
      "average for white innovations (chi2({} × {}) / {}). The verdict's NIS check is the "
      "average over each requirement window (REQ-NIS-01).{}",
      kNisAverage, 100 * (1 - alpha), m, kNisAverage, kNisAverage,
      reduced_note(in.innovations_reduced, in.updates)));
  return fig;
}

Figure autocorrelation_figure(const RecordingInputs& in, double alpha) {
  const auto& names = in.names;
  Figure fig("recording_whiteness", (names.size() + 1) / 2, 2);
  const std::uintmax_t n = in.updates;
  for (std::size_t k = 0; k < names.size(); ++k) {
    // Sums over the whole record, taken as its rows were read (load_recording).
    const double den = in.w_square_sum[k];
    std::vector<double> lags, r;
    for (std::size_t L = 1; L <= in.w_lag_sum[k].size(); ++L) {
      lags.push_back(static_cast<double>(L));
      r.push_back(den > 0.0 ? in.w_lag_sum[k][L - 1] / den : 0.0);
    }
    Plot& p = fig.panel(k / 2, k % 2);
    p.set_title(fmt::format("normalised innovation {}", names[k]));
    p.set_x_axis({"lag"});
    p.set_y_axis({"autocorrelation"});
    p.add_stems(lags, r, {.legend = "r(L)"});
    const double bound =
        boost::math::quantile(boost::math::complement(boost::math::normal(), alpha / 2.0)) /
        std::sqrt(static_cast<double>(n));
    p.add_hline(bound, {.legend = fmt::format("±z/√n, {:g}%", 100 * (1 - alpha))});
    p.add_hline(-bound);
  }
  fig.set_caption(fmt::format(
      "Autocorrelation of each normalised innovation component (w = L⁻¹ν, S = L Lᵀ) over the "
      "whole record ({} updates) at lags 1-{}, with the two-sided {:g}% bound of white "
      "innovations. The verdict tests lags 1-5 and a Ljung-Box portmanteau (REQ-WHITE-01) in "
      "the requirement's window.",
      n, kFigureLags, 100 * (1 - alpha)));
  return fig;
}

Figure estimate_figure(const RecordingInputs& in) {
  const std::size_t p = in.parameters.size();
  Figure fig("recording_estimate", (p + 1) / 2, std::min<std::size_t>(p, 2));
  const auto t = column_of(in.history, 0);
  for (std::size_t a = 0; a < p; ++a) {
    const auto s = column_of(in.history, 1 + 2 * a);  // RecordingInputs::history's columns
    const auto sd = column_of(in.history, 2 + 2 * a);
    std::vector<double> bt, lo, hi;
    for (std::size_t i = 0; i < t.size(); ++i)
      if (std::isfinite(sd[i])) {
        bt.push_back(t[i]);
        lo.push_back(s[i] - kZ95 * sd[i]);
        hi.push_back(s[i] + kZ95 * sd[i]);
      }
    Plot& pl = fig.panel(a / 2, a % 2);
    const std::string& name = in.parameters[a];
    pl.set_title(in.model_file ? name : fmt::format("S_v, axis {}", a ? "y" : "x"));
    pl.set_x_axis({"time [s]"});
    pl.set_y_axis({in.model_file ? name : std::string("S_v [m²/s³]")});
    if (!bt.empty()) pl.add_band(bt, lo, hi, {.legend = "95% interval"});
    pl.add_line(t, s, {.legend = "estimate in force"});
  }
  fig.set_caption(fmt::format(
      "The filter's {} against time (estimator \"{}\"), with its 95% normal interval from the "
      "estimator's theory at the current estimate (history.csv sd_*; none where the estimator "
      "has no theory or the estimate is inadmissible).{}",
      in.model_file ? "noise-parameter estimates" : "VRW PSD estimate S_v",
      in.estimate.value("estimator", std::string()),
      reduced_note(in.history_reduced, in.history_rows)));
  return fig;
}

// The Allan deviation of each IMU axis (verification/allan.hpp) with the -1/2 line of its
// fitted VRW coefficient N, whose square is comparable with the filter's S_v.
struct AllanResult {
  std::vector<verification::AllanCurve> curves;
  Figure figure{"recording_allan"};
};

AllanResult allan(const ReportOptions::ImuSamples& imu) {
  AllanResult r;
  const auto factors = verification::allan_factors(imu.dv.front().size());
  for (const auto& dv : imu.dv)
    r.curves.push_back(verification::overlapping_allan(dv, imu.dt, factors));
  r.figure = allan_figure("recording_allan", r.curves, {"x", "y"});
  r.figure.set_caption(
      "Overlapping Allan deviation of each accelerometer axis of the recording's IMU file with "
      "its 95% interval, and the -1/2 line fitted to its white-noise region (`cmkf allan`): N² is "
      "comparable with the estimate S_v. On a moving recording the curve is that of the motion, "
      "not of the sensor: only a static recording gives the sensor's N.");
  return r;
}

std::string number(double v) { return std::isfinite(v) ? fmt::format("{:.6g}", v) : "—"; }

Document build(const RecordingInputs& in, const std::vector<FigureBlock>& figures,
               const std::optional<AllanResult>& allan_result) {
  Document doc;
  const auto& e = in.evidence;
  const auto& j = in.estimate;
  doc.title = fmt::format("Recording verification report: {}",
                          j.value(in.model_file ? "measurements_file" : "imu", std::string()));
  Banner b;
  b.pass = e.pass;
  b.headline = "VERDICT: " + io::verdict_label(e);
  b.lines.push_back({text(e.message)});
  b.lines.push_back({text(fmt::format(
      "One recording (no truth, one run): only the checks that need neither are applicable. "
      "Family-wise α = {}: the designed probability that a consistent filter fails.",
      e.alpha_family))});
  doc.blocks.push_back(b);

  doc.blocks.push_back(Heading{2, "configuration", "Recording and filter"});
  TableBlock cfg;
  cfg.header = {"item", "value"};
  const auto row = [&](std::string k, std::string v) {
    cfg.rows.push_back({cell(std::move(k)), cell(std::move(v))});
  };
  const auto text_of = [&j](const char* key) {
    const auto it = j.find(key);
    return it != j.end() && it->is_string() ? it->get<std::string>() : std::string("—");
  };
  if (in.model_file) {
    row("model", text_of("model"));
    row("measurement file", text_of("measurements_file"));
    row("measurement SHA-256", text_of("measurements_sha256"));
    row("input file", text_of("inputs_file"));
    row("input SHA-256", text_of("inputs_sha256"));
    row("base step dt [s]", number(j.value("dt", NAN)));
    row("base steps per measurement epoch", fmt::format("{}", j.value("measure_every", 1)));
    row("rows with some components not measured",
        fmt::format("{}", j.value("partial_rows", std::int64_t{0})));
  } else {
    row("IMU file", text_of("imu"));
    row("IMU SHA-256", text_of("imu_sha256"));
    row("fix file", text_of("fixes"));
    row("fix SHA-256", text_of("fixes_sha256"));
    row("IMU period dt [s]", number(j.value("dt", NAN)));
    row("IMU rows per fix", fmt::format("{}", j.value("measure_every", 1)));
  }
  row("updates", fmt::format("{}", in.updates));
  row("fixes missing from the grid", fmt::format("{}", e.editing.missing_fixes));
  row("innovation gate",
      e.editing.gate_probability > 0.0
          ? fmt::format("on: a fix is edited when its NIS exceeds the chi-square quantile 1 − {:g}",
                        e.editing.gate_probability)
          : std::string("off"));
  row("fixes edited by the gate", fmt::format("{}", e.editing.edited_t.size()));
  row("duration [s]", number(j.value("duration", NAN)));
  row("estimator", j.value("estimator", std::string()));
  if (in.model_file && j["theta"].is_array())
    for (std::size_t a = 0; a < in.parameters.size() && a < j["theta"].size(); ++a)
      row(in.parameters[a], j["theta_sd"].is_array()
                                ? fmt::format("{} ± {} (1σ)", number(j["theta"][a].get<double>()),
                                              number(j["theta_sd"][a].get<double>()))
                                : number(j["theta"][a].get<double>()));
  if (j.contains("S_v") && j.contains("S_v_sd") && j["S_v_sd"].is_array())
    for (int a = 0; a < 2; ++a)
      row(fmt::format("S_v{} [m²/s³]", a ? "y" : "x"),
          fmt::format("{} ± {} (1σ)", number(j["S_v"][a].get<double>()),
                      number(j["S_v_sd"][a].get<double>())));
  if (allan_result) {
    for (std::size_t a = 0; a < allan_result->curves.size(); ++a) {
      const auto& c = allan_result->curves[a];
      row(fmt::format("Allan N² axis {} [m²/s³]", a ? "y" : "x"),
          fmt::format("{} [{}, {}] (95%)", number(c.N * c.N), number(c.N_low * c.N_low),
                      number(c.N_high * c.N_high)));
    }
  } else if (!in.model_file) {
    // (A model file's recording has no IMU file: its inputs are the model's own.)
    row("Allan deviation", fmt::format("not computed: the IMU file {} was not available",
                                       j.value("imu", std::string())));
  }
  doc.blocks.push_back(cfg);

  doc.blocks.push_back(Heading{2, "traceability", "Requirements, checks and results"});
  TableBlock tr;
  tr.header = {"requirement", "check", "window", "statistic", "region", "p", "Holm p", "result"};
  for (const auto& c : e.tests) {
    const std::string result = c.not_verified  ? "NOT VERIFIED"
                               : !c.applicable ? "n/a"
                               : c.passed      ? "pass"
                                               : "FAIL";
    const std::string cls = c.not_verified  ? "fail"
                            : !c.applicable ? "na"
                            : c.passed      ? "pass"
                                            : "fail";
    tr.rows.push_back({cell(c.requirement), cell(c.id), cell(c.window),
                       cell(c.applicable ? number(c.statistic) : "", "num"),
                       cell(c.applicable && c.lower && c.upper
                                ? fmt::format("[{}, {}]", number(*c.lower), number(*c.upper))
                                : ""),
                       cell(c.applicable ? fmt::format("{:.3g}", c.p_value) : "", "num"),
                       cell(c.applicable ? fmt::format("{:.3g}", c.p_adjusted) : "", "num"),
                       cell(c.applicable ? result : result + ": " + c.note, cls)});
  }
  doc.blocks.push_back(tr);

  add_section(
      doc, 2, "editing", "Missing and edited fixes",
      {text(fmt::format(
          "{} epochs of the fixes' grid had no fix: the filter and the estimator predicted "
          "through them. {} fixes were edited by the innovation gate{}. Every check above uses "
          "every innovation, an edited fix's included (its innovation was formed before the gate "
          "decided), so editing never hides an inconsistency from the verdict.",
          e.editing.missing_fixes, e.editing.edited_t.size(),
          e.editing.gate_probability > 0.0
              ? fmt::format(" (a correct filter's fixes are edited at the rate {:g})",
                            e.editing.gate_probability)
              : std::string(" (the gate was off)")))});
  if (!in.edited.empty()) {
    TableBlock et;
    et.header = {"edited fix", "t [s]", "NIS"};
    const auto t = innovation_column(in, in.edited, "t");
    const auto nis = innovation_column(in, in.edited, "nis");
    for (std::size_t i = 0; i < t.size() && i < kEditedListed; ++i)
      et.rows.push_back({cell(fmt::format("{}", i + 1), "num"),
                         cell(fmt::format("{:.12g}", t[i]), "num"), cell(number(nis[i]), "num")});
    doc.blocks.push_back(et);
    if (in.edited_count > kEditedListed)
      doc.blocks.push_back(Paragraph{
          {text(fmt::format("The first {} of {} are listed; innovations.csv's edited column "
                            "marks every one.",
                            kEditedListed, in.edited_count))},
          {}});
  }

  doc.blocks.push_back(Heading{2, "figures", "Figures"});
  for (const auto& f : figures) doc.blocks.push_back(f);

  doc.blocks.push_back(Heading{2, "files", "Files"});
  TableBlock files;
  files.header = {"file", "SHA-256"};
  for (const auto& [name, hash] : in.files) files.rows.push_back({cell(name), cell(hash)});
  doc.blocks.push_back(files);
  doc.blocks.push_back(Paragraph{
      {text("To regenerate: "),
       code(fmt::format("cmkf estimate --imu {} --fixes {} ... --out DIR && cmkf verify DIR && "
                        "cmkf report DIR",
                        j.value("imu", std::string()), j.value("fixes", std::string()))),
       text(" with the configuration estimate.json records; "),
       code("sha256sum -c manifest.sha256"), text(" checks every file.")},
      {}});
  return doc;
}

}  // namespace

ReportResult write_recording_report(const fs::path& dir, const ReportOptions& options) {
  const RecordingInputs in = load(dir);
  ReportResult result;
  const double alpha = !std::isnan(options.band_alpha) ? options.band_alpha
                       : (in.evidence.alpha_family > 0.0 && in.evidence.alpha_family < 1.0)
                           ? in.evidence.alpha_family
                           : 0.01;
  std::vector<std::pair<std::string, Figure>> figs{{"Innovations", innovations_figure(in)},
                                                   {"NIS", nis_figure(in, alpha)},
                                                   {"Whiteness", autocorrelation_figure(in, alpha)},
                                                   {"Parameter estimate", estimate_figure(in)}};
  std::optional<AllanResult> allan_result;
  if (options.imu) {
    if (options.imu->sha256 != in.estimate.value("imu_sha256", std::string()))
      throw io::InputError(options.imu->path, 0,
                           "differs from the IMU file the estimate was made from (its SHA-256 "
                           "is not estimate.json's imu_sha256)");
    if (options.imu->dv.empty() || options.imu->dv.front().size() < 3)
      throw io::InputError(options.imu->path, 0, "too few IMU rows for an Allan deviation");
    allan_result = allan(*options.imu);
    figs.emplace_back("Allan deviation", allan_result->figure);
  }
  std::vector<FigureBlock> blocks;
  for (std::size_t i = 0; i < figs.size(); ++i) {
    RenderOptions ro;
    ro.panel_height = 260.0;
    blocks.push_back(render_block(figs[i].second, static_cast<int>(i + 1), figs[i].first, ro,
                                  result.render_warnings));
    result.figures.push_back(blocks.back().id);
  }
  const Document doc = build(in, blocks, allan_result);
  const std::string html = to_html(doc);
  const std::string md = to_markdown(doc);
  std::map<std::string, std::string> manifest;
  for (const auto& [name, hash] : in.files) {
    manifest[name] = hash;
    result.inputs.push_back(name);
  }
  if (options.imu) result.inputs.push_back(options.imu->path);
  for (const auto& fb : blocks) manifest[fb.md_path] = io::sha256_hex(fb.svg);
  manifest["report.html"] = io::sha256_hex(html);
  manifest["report.md"] = io::sha256_hex(md);
  std::string manifest_text;
  for (const auto& [path, hash] : manifest) manifest_text += hash + "  " + path + "\n";
  write_document_set(
      dir, blocks, {{"report.html", html}, {"report.md", md}, {"manifest.sha256", manifest_text}});
  result.html = dir / "report.html";
  result.markdown = dir / "report.md";
  result.manifest = dir / "manifest.sha256";
  result.verdict = io::verdict_name(in.evidence);
  result.message = fmt::format("recording report: verdict {}", result.verdict);
  return result;
}

}  // namespace cmkf::reports
