#pragma once
/// @file report.hpp
/// The auditor report generator: reads a campaign directory written by
/// `cmkf campaign` and `cmkf verify` and writes, into the same directory,
///   - report.html: one self-contained file (inline CSS and SVG, no scripts, no network
///     references), readable on screen and printable (figures never split across pages);
///   - report.md: the same content as GitHub-flavoured Markdown, figures linked as SVG files;
///   - figures/<id>.svg: every figure as a standalone SVG;
///   - manifest.sha256: `sha256sum -c`-compatible SHA-256 of every input file the report rests
///     on and of the files above (report.pdf excluded: Chromium stamps it with the time).
/// Same inputs give the same bytes: nothing depends on the clock, the locale, the host or the
/// order of a directory listing; the only timestamps are those recorded in campaign.json.
///
/// Inputs (the one campaign format, cmkf/format/campaign_format.hpp and evidence_format.hpp):
/// campaign.json, ensemble.csv, runs.csv, evidence.json (required); blocks.csv,
/// raw/run_NNNN.csv, power/power.json (optional: their figures are replaced by a note when
/// absent). Every name and size (states, measured components, noise parameters, lags) comes
/// from campaign.json's model description, so the report works for the seed scenario and for
/// any model file; the seed paper's Figs. 2-6 are drawn for the seed scenario only. Bad input
/// (missing required file, wrong format, missing column, non-numeric cell, wrong JSON type) throws
/// cmkf::io::InputError located at FILE:LINE, before any output file is touched; on any failure no
/// partial output is left behind.
#include <cstddef>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "cmkf/format/command_summary.hpp"

namespace cmkf::reports {

struct ReportOptions {
  /// Raw runs read: the single-run figures use the lowest-numbered one (the seed's Figs. 2-5,
  /// a model's per-state errors), the seed's Fig. 6 all of them, as in the seed paper's 20
  /// simulations.
  std::size_t max_raw_runs = 20;
  /// Two-sided level of the per-step bounds drawn on the figures (chi-square regions,
  /// whiteness bounds, window regions). When NaN, evidence.json's alpha_family, or 0.01 if that
  /// is not recorded. Must otherwise lie in (0, 1).
  double band_alpha = std::numeric_limits<double>::quiet_NaN();
  /// A recording's IMU samples, for the Allan deviation beside the estimate in its report: read
  /// by the caller from estimate.json's `imu` and checked against its `imu_sha256`. Without
  /// them the report says that the IMU file was not available.
  struct ImuSamples {
    std::string path, sha256;
    double dt = 0.0;
    std::vector<std::vector<double>> dv;  ///< per axis (x, y), m/s
  };
  std::optional<ImuSamples> imu;
};

struct ReportResult {
  std::filesystem::path html;        ///< DIR/report.html
  std::filesystem::path markdown;    ///< DIR/report.md
  std::filesystem::path manifest;    ///< DIR/manifest.sha256
  std::vector<std::string> figures;  ///< figure ids in report order (figures/<id>.svg)
  std::vector<std::string> inputs;   ///< input files hashed, relative to DIR
  std::string verdict;               ///< evidence.json's verdict, "pass" or "fail"
  /// Non-fatal content issues an auditor should hear about: evidence that refers to a figure
  /// or requirement the report does not have, a verdict that disagrees with the tests.
  std::vector<std::string> warnings;
  /// Drawing notes from the plotting module: points skipped (NaN, non-positive on a log axis)
  /// or clipped at manual axis limits. Expected in normal use (e.g. NIS is undefined at step 0).
  std::vector<std::string> render_warnings;
  std::string message;  ///< one-line summary
};

/// Generates the report of campaign directory `dir` (see the file comment).
/// @throws cmkf::io::InputError for bad input; cmkf::Error for bad options.
ReportResult write_report(const std::filesystem::path& dir, const ReportOptions& options = {});
/// The report of a recording's estimate folder (`cmkf estimate`, then `cmkf verify`): verdict,
/// requirement -> check -> result, the innovations with their +-3 sigma bands, the NIS with its
/// region, the autocorrelation with its bound, the estimate with its 95% band, the files and
/// their SHA-256, into DIR (report.html, report.md, figures/, manifest.sha256).
/// @throws io::InputError for a missing, altered or foreign file, or a missing evidence.json.
ReportResult write_recording_report(const std::filesystem::path& dir,
                                    const ReportOptions& options = {});

/// Options of the `cmkf report DIR [--pdf]` subcommand.
struct ReportCommandOptions {
  std::string dir;     ///< the campaign directory
  bool pdf = false;    ///< also print report.html to DIR/report.pdf with headless Chromium
  /// Chromium executable used for --pdf; when it does not exist, --pdf ends in BadInput.
  std::string chromium = "/usr/bin/chromium";
  double pdf_timeout_s = 180.0;  ///< Chromium is killed after this long
  ReportOptions report{};
};

/// `cmkf report`: writes the report. The summary's message names report.html (and report.pdf),
/// its warnings are the content warnings (ReportResult::warnings). Outcome Done; BadInput when
/// --pdf is asked for and Chromium is not installed (the HTML report is still written; `error`
/// says how to install Chromium); ToolFailed when Chromium fails to print; Stopped when a stop
/// ended the printing.
/// @throws cmkf::io::InputError for bad input.
io::CommandSummary run_report(const ReportCommandOptions& options);

/// Prints `html` to `pdf` with headless Chromium (private profile under a fresh temporary
/// folder, no network services, no sandbox, no GPU). Writes to a partial file and renames it on
/// success. Returns an empty string on success, else a one-line description of the failure.
/// A stop (io::stop_pending()) ends Chromium and its helpers and removes the partial file.
std::string print_pdf(const std::string& chromium, const std::filesystem::path& html,
                      const std::filesystem::path& pdf, double timeout_s);

}  // namespace cmkf::reports
