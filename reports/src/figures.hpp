#pragma once
/// @file figures.hpp
/// The report's figures, built from the campaign inputs (internal to the reports module). Every
/// name and size comes from the campaign's layout: per-state panels over layout.states,
/// whiteness over layout.measurements, parameter panels over layout.parameters, chi-square
/// regions with n and m degrees of freedom. The seed paper's Figs. 2-6 are drawn for the seed
/// scenario only (CampaignInfo kind "seed").
#include <string>
#include <vector>

#include "cmkf/reports/svg_plot.hpp"
#include "inputs.hpp"

namespace cmkf::reports::detail {

/// Figure ids, also the names of figures/<id>.svg and the values evidence.json's
/// `tests[].figure` refers to.
namespace figure_ids {
inline constexpr const char* kPosition = "fig2-position";
inline constexpr const char* kVelocity = "fig3-velocity";
inline constexpr const char* kBias = "fig4-bias";
inline constexpr const char* kAcceleration = "fig5-acceleration";
inline constexpr const char* kQaError = "fig6-qa-error";
inline constexpr const char* kStateErrors = "state-errors";
inline constexpr const char* kNees = "nees";
inline constexpr const char* kNis = "nis";
inline constexpr const char* kNeesComponents = "nees_comp";
inline constexpr const char* kWindowAverages = "window-averages";
inline constexpr const char* kWhiteness = "whiteness";
inline constexpr const char* kTheta = "theta";
inline constexpr const char* kThetaRate = "theta_rate";
inline constexpr const char* kThetaExceedance = "theta_exceedance";
inline constexpr const char* kPower = "power";
}  // namespace figure_ids

/// The figure a `tests[].figure` value names: the id itself, or for the names the seed's
/// evidence used for the parameter figures (sv, sv_rate, sv_exceedance) the generic id.
std::string resolve_figure_id(const std::string& id);

enum class FigureGroup { kSeed, kStates, kConsistency, kWhiteness, kConvergence, kPower };

struct ReportFigure {
  FigureGroup group = FigureGroup::kConsistency;
  Figure figure;
  std::string title;  ///< short title for captions and links
  double width = 960.0;
  double panel_height = 300.0;
};

struct FigureSettings {
  double alpha = 0.01;  ///< two-sided level of the per-step bounds drawn
};

struct FigureSet {
  std::vector<ReportFigure> figures;
  /// Figures left out and why (shown in the report), e.g. "no raw runs recorded".
  std::vector<std::string> omitted;
  std::vector<std::string> warnings;
};

FigureSet build_figures(const Inputs& in, const FigureSettings& settings);

// The figure families (one file each), appending to `out`.
void seed_figures(const Inputs& in, FigureSet& out);
void state_error_figure(const Inputs& in, FigureSet& out);
void consistency_figures(const Inputs& in, const FigureSettings& st, FigureSet& out);
void window_average_figure(const Inputs& in, const FigureSettings& st, FigureSet& out);
void whiteness_figure(const Inputs& in, const FigureSettings& st, FigureSet& out);
void parameter_figures(const Inputs& in, FigureSet& out);
void power_figures(const Inputs& in, FigureSet& out);

/// ||Q_a_hat - Q_a||_F for the seed's two-axis model: sqrt(sum_a (S_hat_a - S_a)^2) ||B||_F with
/// the per-axis basis B = [c T^3  T^2/2  0; T^2/2  T  0; 0 0 0], c = 1/4 (qa_form "note",
/// docs/math.md, "The seed model and the Q_a correction") or 1/3 ("paper", the paper's Q_a).
double qa_error_norm(double s_hat_x, double s_hat_y, double s_x, double s_y, double dt,
                     bool paper_form);

/// Group heading text.
const char* group_title(FigureGroup g);

}  // namespace cmkf::reports::detail
