#pragma once
// The checks a requirement can name: one function per check kind and one row of the table in
// checks.cpp. A check turns the campaign's data into tests (evaluated later at the family's
// Bonferroni level, then Holm-adjusted in evidence.cpp) or into "not applicable" entries, which
// are for method reasons only: missing data throws io::InputError.
#include <fmt/format.h>

#include <algorithm>
#include <cstddef>
#include <functional>
#include <iterator>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "adaptive_null.hpp"
#include "campaign_data.hpp"
#include "cmkf/format/evidence_format.hpp"
#include "cmkf/verification/evidence.hpp"
#include "cmkf/verification/statistics.hpp"
#include "predictions.hpp"

namespace cmkf::verification {

/// Relative error threshold of the exceedance check (requirements.toml, REQ-SV-03) and of the
/// exceedance probabilities evidence.json reports.
inline constexpr double kExceedanceEpsilon = 0.5;
/// The asymptotic regime of the parameter checks (REQ-SV-01 to REQ-SV-04): where the predicted
/// relative sd r of the estimate is at most kAsymptoticRelativeSd (kAsymptoticRuns / N)^(1/4),
/// so that the terms the asymptotic theory leaves out, of order r^2, stay the same fraction of
/// the checks' resolution, of order N^(-1/2) (docs/math.md, "The asymptotic regime").
inline constexpr double kAsymptoticRelativeSd = 0.1;
inline constexpr double kAsymptoticRuns = 200.0;
double asymptotic_relative_sd(int runs);
/// The adaptive filter's band: this many times the curvature term 1/2 tr(H Sigma), for that
/// term and a first-order term of the estimator's O(1/t) bias of the same order (docs/math.md,
/// "The adaptive filter's null").
inline constexpr double kAdaptiveMargin = 2.0;

/// A test whose p-value is known once evaluated; eval(alpha) also gives the display region.
struct PendingCheck {
  std::function<TestResult(double alpha)> eval;
  std::string id, requirement, window, figure;
};

/// What the checks produce.
class CheckSink {
 public:
  void test(const io::Requirement& r, std::string id, std::string window, std::string_view figure,
            std::function<TestResult(double)> eval);
  /// Not applicable to this kind of evidence (a recording has no truth, a fixed filter no
  /// estimate, no NIS between measurements).
  void not_applicable(const io::Requirement& r, std::string id, std::string window,
                      const std::string& why);
  /// Applies, but could not be made (the verdict is then at best "incomplete").
  void not_verified(const io::Requirement& r, std::string id, std::string window,
                    const std::string& why);

  std::vector<PendingCheck> pending;
  std::vector<io::CheckResult> skipped;  ///< the not-applicable and not-verified entries

 private:
  void skip(const io::Requirement& r, std::string id, std::string window, std::string note,
            bool not_verified);
};

/// A requirement's window clipped to the campaign.
struct Window {
  double start = 0, end = 0;
  std::string text;  ///< "[a, b] s"
  std::string id;    ///< "wA-B"
};

struct CheckInput {
  const CampaignData& data;
  const Prediction& prediction;
  const AdaptiveNull& null;         ///< an adaptive filter's NEES and NIS (adaptive_null.hpp)
  const std::string& requirements;  ///< the requirements file, as messages name it
};

using CheckFunction = void (*)(const io::Requirement&, const Window&, const CheckInput&,
                               CheckSink&);

struct CheckKind {
  std::string_view name;
  CheckFunction run;
  /// Evaluated in every window of the requirement; otherwise once, in its first window inside
  /// the campaign (checks on per-run statistics or on the checkpoints).
  bool per_window;
};

/// Why a check on the noise parameters does not apply to a filter that does not adapt them.
std::string not_adaptive(const io::CampaignInfo& c);

/// Calls run(w) for the requirement's windows clipped to `duration` (every one for a check
/// evaluated per window, else the first inside it); a window beyond it is not verified
/// ("window beyond the <subject>").
template <class F>
void for_each_window(const io::Requirement& r, double duration, bool per_window,
                     std::string_view subject, CheckSink& sink, F&& run) {
  for (auto [a, b0] : r.windows) {
    const double b = std::min(b0, duration);
    Window w{a, b, window_text(a, b), fmt::format("w{:g}-{:g}", a, b)};
    if (a >= b) {
      sink.not_verified(r, r.id + "." + w.id, w.text, fmt::format("window beyond the {}", subject));
      continue;
    }
    run(w);
    if (!per_window) break;
  }
}

/// The requirements and family-wise alpha of a verdict into `ev` (evidence.cpp).
/// @throws io::InputError for an unreadable requirements file or an alpha outside (0, 0.5).
RequirementSet start_evidence(const VerifyOptions& options, io::Evidence& ev);
/// The requirements' windows on a record of `duration` s, in `reqs` and in `ev` (what
/// evidence.json records: the windows as applied).
void fit_to_record(RequirementSet& reqs, io::Evidence& ev, double duration);
/// Evaluates the sink's tests at the Bonferroni level, applies Holm's procedure to the family
/// and writes the results, failed requirements, verdict and (for a non-empty family) message
/// into `ev` (evidence.cpp). Returns the family's size; an empty one is a failed verdict.
std::size_t decide_family(CheckSink sink, const RequirementSet& reqs, io::Evidence& ev);

/// The message of a verdict with an empty family: "fail", and why each requirement's checks
/// were not applicable to this `subject` ("campaign", "recording").
std::string nothing_verified(const io::Evidence& ev, std::string_view subject);

/// The table of check kinds.
std::span<const CheckKind> check_table();
/// The row named `name`, or nullptr.
const CheckKind* find_check(std::string_view name);
/// The names of the table's rows, in order.
std::vector<std::string> known_checks();

/// Throws the io::InputError, located at the requirements file, of a requirement whose check
/// has no `form` ("forecast", "form for a recording").
[[noreturn]] void no_form_of_check(const io::Requirement& r, const RequirementSet& reqs,
                                   std::string_view form);

/// A requirement's check in another table of check kinds (plan.cpp's forecasts, a recording's
/// checks) next to its row of the campaign check table.
template <class Row>
struct CheckForm {
  const Row* row;
  const CheckKind* check;
};

/// The rows of `table` (its name in `name`) and of the check table for r's check.
/// @throws io::InputError (no_form_of_check) when either table has none.
template <class Row, std::size_t N>
CheckForm<Row> find_check_form(const Row (&table)[N], std::string_view Row::*name,
                               const io::Requirement& r, const RequirementSet& reqs,
                               std::string_view form) {
  const Row* row = std::find_if(std::begin(table), std::end(table),
                                [&](const Row& k) { return k.*name == r.check; });
  const CheckKind* check = find_check(r.check);
  if (row == std::end(table) || check == nullptr) no_form_of_check(r, reqs, form);
  return {row, check};
}

}  // namespace cmkf::verification
