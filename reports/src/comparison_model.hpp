#pragma once
/// @file comparison_model.hpp
/// The paired estimator comparison's data (internal to the reports module): what is compared
/// per estimator, noise parameter and checkpoint (comparison_data.cpp), and the pieces that
/// turn it into comparison.json / .csv (comparison_tables.cpp), the figures
/// (comparison_figures.cpp) and the documents (comparison_document.cpp).
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "cmkf/reports/comparison.hpp"
#include "cmkf/reports/svg_plot.hpp"
#include "cmkf/verification/statistics.hpp"
#include "document.hpp"
#include "inputs.hpp"

namespace cmkf::reports::detail {

/// comparison.json (3: covariance matching labelled "cm", format/.../estimator_name.hpp).
inline constexpr const char* kComparisonFormat = "cmkf-comparison-3";
inline constexpr const char* kSpreadFigureId = "compare_theta_spread";
inline constexpr const char* kEfficiencyFigureId = "compare_efficiency";

/// One checkpoint of one parameter of one estimator. Relative values are divided by the true
/// value (undefined where that is zero).
struct Point {
  double t = kNaN, runs = kNaN, truth = kNaN;
  double mean = kNaN, sd = kNaN;  ///< Monte Carlo over runs.csv's theta_raw_<p>@<t>
  double rel_bias = kNaN, rel_bias_se = kNaN;
  double rel_sd = kNaN, rel_sd_lower = kNaN, rel_sd_upper = kNaN;
  double crb_sd = kNaN, rel_crb = kNaN, sd_over_crb = kNaN;
  double efficiency = kNaN, efficiency_lower = kNaN, efficiency_upper = kNaN;
  double predicted_sd = kNaN, rel_predicted = kNaN;
};

struct ParameterResult {
  std::string parameter;
  std::vector<Point> points;                       ///< one per checkpoint
  std::optional<verification::SlopeResult> slope;  ///< log-log slope of the spread
};

/// How many runs the estimator lost (docs/baselines.md, "Comparing them"): runs in which a raw
/// estimate was refused (runs.csv inadmissible_steps > 0), the mean number of refused steps,
/// and divergent runs: the run's NEES or NIS is undefined (docs/math.md, "Divergent runs"), or at
/// the last checkpoint some parameter's raw estimate is not finite, not positive, or outside
/// [truth / kDivergenceFactor, kDivergenceFactor truth].
inline constexpr double kDivergenceFactor = 10.0;
struct RunHealth {
  std::int64_t runs = 0, with_refusals = 0, divergent = 0;
  double refused_steps_mean = kNaN;
};

struct Entry {
  std::string label;      ///< the estimator's name, made unique with the directory if repeated
  std::string estimator;  ///< as recorded
  std::string dir;        ///< relative to the output directory, '/'-separated
  Inputs in;
  std::vector<ParameterResult> parameters;  ///< in layout order
  RunHealth health;
};

/// What every compared campaign shares (checked by require_paired).
struct Common {
  nlohmann::json seed, runs;  ///< as recorded (a 64-bit seed does not survive a double)
  std::string seed_text, runs_text, model;
  double dt = kNaN, duration = kNaN;
  int measure_every = 1;
  std::vector<std::string> parameters;
  std::vector<double> truth;  ///< true theta, in parameter order
  std::vector<double> checkpoints;
  int n = 0, m = 0;  ///< NEES and NIS degrees of freedom
};

// comparison_data.cpp
bool same_value(double a, double b);
/// Reads one campaign and computes its points. @throws io::InputError.
Entry load_entry(const std::filesystem::path& dir, const std::filesystem::path& out,
                 double confidence, std::vector<std::string>& warnings, EvidenceCheck check);

// comparison.cpp
/// write_comparison with the campaigns' evidence taken as `check` says (write_comparison:
/// kRecomputed).
ComparisonResult compare_campaigns(const std::filesystem::path& out,
                                   const std::vector<std::filesystem::path>& campaign_dirs,
                                   const ComparisonOptions& o, EvidenceCheck check);
/// @throws io::InputError at the first value of `b`'s campaign.json that differs from `a`'s.
void require_paired(const Entry& a, const Entry& b);
Common common_of(const Entry& first);
/// A warning when `e`'s Cramér-Rao bound differs from the first campaign's.
std::optional<std::string> crb_mismatch(const Entry& first, const Entry& e, const Common& c);

// comparison_tables.cpp
std::string na_or(double v, const char* spec);
std::string percent(double v);
std::string bias_text(const Point& p);
std::string ratio(double v);
std::string seconds(double t);
/// f of every parameter's point i, "; "-separated in parameter order.
std::string per_parameter(const Entry& e, std::size_t i, std::string (*f)(const Point&));
std::string consistency_text(const io::ConsistencyOnset& c);
std::string health_text(const RunHealth& h);
nlohmann::ordered_json comparison_json(const Common& c, const std::vector<Entry>& entries,
                                       const ComparisonOptions& o);
std::string comparison_csv(const std::vector<Entry>& entries);

// comparison_figures.cpp
struct ComparisonFigures {
  std::vector<Figure> figures;
  std::vector<std::string> titles;
  std::vector<std::string> omitted;
};
ComparisonFigures comparison_figures(const Common& c, const std::vector<Entry>& entries,
                                     const ComparisonOptions& o);

// comparison_document.cpp
Document comparison_document(const Common& c, const std::vector<Entry>& entries,
                             const ComparisonOptions& o, const std::vector<FigureBlock>& figures,
                             const std::vector<std::string>& omitted);

}  // namespace cmkf::reports::detail
