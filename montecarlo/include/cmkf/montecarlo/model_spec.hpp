#pragma once
/// @file model_spec.hpp
/// A model file (TOML with a `[model]` table; docs/model-files.md): any linear time-invariant
/// model, its truth and its filter, resolved and validated. `cmkf campaign --scenario FILE.toml`
/// runs it through the generic kernel (model_kernel.hpp).
///
/// Truth:  x_{k+1} = F x_k + B u_k + xi_k,  z_k = H x_k + eta_k at steps k % measure_every == 0,
///         Cov(xi) = Q0 + sum theta_i Phi_i, Cov(eta) = R, x_0 ~ N(x0, P0).
/// Filter: the same form with [filter] overrides (mismatch), theta0 as the initial estimate.
#include <cstdint>
#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <vector>

#include "cmkf/format/campaign_format.hpp"
#include "cmkf/lti_model.hpp"
#include "cmkf/simulator.hpp"

namespace cmkf::mc {

/// The known input sequence u_k (`[model.input]`), u_k = the input over [t_k, t_k + dt).
struct InputSequence {
  enum class Kind { Zero, Constant, Sine, File };
  Kind kind = Kind::Zero;
  int inputs = 0;  ///< number of inputs (the model's `inputs`)
  /// Constant: u_i = offset_i. Sine: u_i(t_k) = offset_i + amplitude_i sin(2 pi t_k /
  /// period_i + phase_i), t_k = k dt; one entry per input (offset and phase default 0).
  std::vector<double> offset, amplitude, period, phase;
  /// File: the CSV `t,<inputs>` (path as given, resolved against the model file's folder);
  /// samples(k, i) = u_i at step k (row k has t = k dt); the file covers every step
  /// 0 .. steps-1 (checked at validation).
  std::string file;
  Eigen::MatrixXd samples;

  /// u_k (size `inputs`; empty for a model without inputs). @pre k >= 0, and for File
  /// k < samples.rows() (cmkf::Error otherwise).
  VectorX at(std::int64_t k, double dt) const;
};

/// Where the truth comes from.
enum class TruthSource {
  Lti,         ///< the model's own truth equations above (default)
  SeedPlanar,  ///< cmkf::seed::TruthSimulator (the seed's revolving table; seed-planar.toml)
};

struct ModelSpec {
  std::string source;  ///< the model file's path
  std::string name;    ///< its stem ("gnss-10hz")
  std::vector<std::string> states, state_units, inputs, measurements, parameters;
  double dt = 0.0;  ///< base step (s) the matrices are discrete at (Scenario::dt)
  int measure_every = 1;
  /// Per measurement component, its interval in base steps (`measure_every = [...]`): each a
  /// multiple of measure_every, their greatest common divisor. Empty: every component at every
  /// epoch. Recordings only (cmkf simulate, cmkf estimate): a campaign refuses it.
  std::vector<int> component_every;
  io::ModelMatrices truth;    ///< base-rate truth model; truth.theta the true theta
  io::ModelMatrices filter;   ///< base-rate filter model; filter.theta = theta0
  Eigen::VectorXd x0;         ///< truth's initial mean
  Eigen::MatrixXd P0;         ///< truth's initial covariance
  Eigen::VectorXd filter_x0;  ///< filter's prior mean (x0 unless [filter] overrides)
  Eigen::MatrixXd filter_P0;  ///< filter's prior covariance (P0 unless [filter] overrides)
  InputSequence input;
  TruthSource truth_source = TruthSource::Lti;
  /// TruthSource::SeedPlanar only: the simulator's parameters (dt mirrors `dt`). Then
  /// truth.theta = S_v and `truth` is the seed's LTI form with the truth's tau, sigma_ss and
  /// R_diag and the corrected Q_a (docs/math.md) (what the Cramer-Rao bound is computed from).
  seed::TruthParameters seed_truth;
  /// Extra raw columns of this model (empty for LTI truth).
  std::vector<std::string> raw_extra;

  /// The resolved model as JSON (campaign.json `config.model`): every key above, matrices as
  /// arrays of rows; model_spec_from_json(to_json()) gives an equal spec (merge and --resume
  /// rebuild the campaign from it).
  nlohmann::json to_json() const;
  /// The layout (names) of this model's campaign files.
  io::CampaignLayout layout() const;
  /// The base-rate models as library objects (validated again by LtiModel's constructor).
  DynamicModel truth_model() const;
  DynamicModel filter_model() const;
};

/// An io::ModelMatrices side as a cmkf::DynamicModel. @throws cmkf::Error if invalid.
DynamicModel to_model(const io::ModelMatrices& m);

/// Parses a model file's text (source = its path, for messages and for input files), applying
/// the `--set` overlays. Validates every key before any work: dimensions, finiteness, symmetric
/// PSD Q0/Phi_i/P0, PD R, observability or detectability, identifiability of theta (the rank),
/// each error an io::InputError at FILE:LINE of the offending key.
/// Fills dt/duration and the [campaign]/[filter] estimator keys through the scenario parser
/// (this is parse_scenario(...).model); a file without a `[model]` table is an InputError.
ModelSpec parse_model_spec(const std::string& toml_text, const std::string& source,
                           const std::vector<std::string>& sets = {});

/// Inverse of ModelSpec::to_json. @throws io::InputError naming `file` if it is malformed.
ModelSpec model_spec_from_json(const nlohmann::json& j, const std::string& file);

}  // namespace cmkf::mc
