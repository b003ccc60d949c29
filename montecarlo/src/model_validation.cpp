// The checks of a model file that need the whole model (docs/model-files.md, "Validation"):
// symmetric PSD Q0/Phi_i/P0 (the filter's P0 PD) and PD R, R against the measured signal's
// scale ("Conditioning"), the measurement interval against the duration, the input file, and
// per estimator the observability or detectability of the lifted pair (F^k, H) and the
// identifiability of theta. Each failure is an io::InputError at the offending key.
#include <fmt/format.h>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <string_view>

#include "cmkf/detectability.hpp"
#include "cmkf/estimator_registry.hpp"
#include "cmkf/fisher.hpp"
#include "cmkf/format/csv.hpp"
#include "cmkf/lifting.hpp"
#include "model_file.hpp"
#include "scenario_tables.hpp"

namespace cmkf::mc::detail {
namespace {

struct Context {
  ParsedModel& pm;
  const Scenario& s;
  const std::string& src;
  const toml::node& model_table;
};

// ---- matrices ------------------------------------------------------------------------------

// Name of a side's key for messages: "model.R" when the side uses the [model] key, else the
// override's "truth.R" / "filter.R".
std::string key_name(const toml::node* used, const toml::node* base, const char* side,
                     const std::string& key) {
  return fmt::format("{}.{}", used == base ? "model" : side, key);
}

void check_psd(const Context& c, const MatrixX& m, const toml::node* used, const toml::node* base,
               const char* side, const std::string& key, bool definite) {
  try {
    cmkf::detail::ensure_symmetric_psd(m, key_name(used, base, side, key), definite);
  } catch (const cmkf::Error& e) {
    fail_at_node(used, c.model_table, c.src, error_text(e));
  }
}

void check_side(const Context& c, const io::ModelMatrices& m, const MatrixX& P0,
                const SideNodes& at, const char* side) {
  const SideNodes& b = c.pm.base;
  check_psd(c, m.Q0, at.Q0, b.Q0, side, "Q0", false);
  for (std::size_t i = 0; i < m.Phi.size(); ++i)
    check_psd(c, m.Phi[i], at.Phi_i.empty() ? nullptr : at.Phi_i[i],
              b.Phi_i.empty() ? nullptr : b.Phi_i[i], side, fmt::format("Phi[{}]", i), false);
  check_psd(c, m.R, at.R, b.R, side, "R", true);
  // The filters refuse a P0 that is not positive definite (cmkf/kalman_filter.hpp,
  // multirate_filter.cpp): refused here at its key, not at <configuration>:0 once the campaign
  // starts. Definite to kPsdTolerance bounds its condition number by about 1e12. The truth
  // only draws x0 from it and may start on a known state.
  check_psd(c, P0, at.P0, b.P0, side, "P0", std::string_view(side) == "filter");
}

// ---- conditioning (docs/model-files.md, "Conditioning") ------------------------------------

// The largest ratio of the measured signal's prior variance to R's smallest eigenvalue: the
// first update computes P as a difference of terms that large, losing a relative eps times
// the ratio (2.2e-4 at 1e12), and NEES = e^T P^-1 e reads the rounding of e, eps |x| per
// component, against a P of R's size.
constexpr double kMaxRatioToR = 1e12;

void check_conditioning(const Context& c) {
  const ModelSpec& spec = c.pm.spec;
  DynamicModel lifted = [&]() -> DynamicModel {
    try {
      return lift_model(spec.filter_model(), spec.measure_every);
    } catch (const cmkf::Error&) {
      return spec.filter_model();  // the lift's own failure is reported by check_estimators
    }
  }();
  const auto eigenvalues = [](const MatrixX& m) {
    return Eigen::SelfAdjointEigenSolver<MatrixX>(0.5 * (m + m.transpose()), Eigen::EigenvaluesOnly)
        .eigenvalues();
  };
  // The prior variance of what is measured: P0 and one measurement interval of the filter's
  // process noise at theta0, seen through H.
  const MatrixX& H = lifted.H();
  const MatrixX signal = H * (spec.filter_P0 + lifted.Q(spec.filter.theta)) * H.transpose();
  const double r_min = eigenvalues(spec.filter.R).minCoeff();
  const double s_max = eigenvalues(signal).maxCoeff();
  if (s_max > kMaxRatioToR * r_min)
    fail_at_node(
        c.pm.filter.R, c.model_table, c.src,
        fmt::format("{}'s smallest eigenvalue {:.3g} is {:.3g} times below the largest eigenvalue "
                    "{:.3g} of H (P0 + Q(theta0)) H^T, the measured signal's prior variance; "
                    "beyond {:g} the filter's covariance update and NEES are rounding, not "
                    "statistics (docs/model-files.md, \"Conditioning\")",
                    key_name(c.pm.filter.R, c.pm.base.R, "filter", "R"), r_min, s_max / r_min,
                    s_max, kMaxRatioToR));
}

// ---- duration and measurement interval -------------------------------------------------

void check_intervals(const Context& c) {
  const std::int64_t steps = c.s.steps(), k = c.pm.spec.measure_every;
  const toml::node* at = c.pm.measure_every ? c.pm.measure_every : c.pm.duration;
  if (steps % k != 0)
    fail_at_node(at, c.model_table, c.src,
                 fmt::format("duration / dt = {} steps is not a whole number of measurement "
                             "intervals of model.measure_every = {} steps",
                             steps, k));
  if (steps / k < 2)
    fail_at_node(at, c.model_table, c.src,
                 fmt::format("duration / dt = {} steps holds {} measurement interval(s) of {} "
                             "steps; at least 2 are needed",
                             steps, steps / k, k));
}

// ---- the input file ------------------------------------------------------------------------

void load_input_file(const Context& c) {
  InputSequence& in = c.pm.spec.input;
  if (in.kind != InputSequence::Kind::File) return;
  std::vector<std::string> header{"t"};
  header.insert(header.end(), c.pm.spec.inputs.begin(), c.pm.spec.inputs.end());
  io::CsvTable t;
  try {
    t = io::read_csv(c.pm.input_path, header);
  } catch (const io::InputError& e) {
    // An unreadable file is the key's error; a bad line is the file's own.
    if (e.line() > 0) throw;
    fail_at_node(c.pm.input_file, c.model_table, c.src,
                 fmt::format("model.input.file: cannot read '{}'", c.pm.input_path));
  }
  const std::int64_t steps = c.s.steps();
  if (static_cast<std::int64_t>(t.rows.size()) < steps)
    fail_at_node(c.pm.input_file, c.model_table, c.src,
                 fmt::format("model.input.file '{}' has {} rows; the campaign needs one per step, "
                             "t = 0 .. {} s ({} rows)",
                             c.pm.input_path, t.rows.size(),
                             static_cast<double>(steps - 1) * c.s.dt, steps));
  in.samples.resize(steps, static_cast<Eigen::Index>(c.pm.spec.inputs.size()));
  for (std::int64_t k = 0; k < steps; ++k) {
    const auto& row = t.rows[static_cast<std::size_t>(k)];
    const double tk = static_cast<double>(k) * c.s.dt;
    // Times printed in decimal: a relative tolerance far below one step.
    if (!(std::abs(row[0] - tk) <= 1e-9 * std::max(c.s.dt, std::abs(tk))))
      throw io::InputError(c.pm.input_path, t.lines[static_cast<std::size_t>(k)],
                           fmt::format("t = {} s, expected step {} at t = {} s (rows are the "
                                       "steps k = 0, 1, ... at t = k dt)",
                                       row[0], k, tk));
    for (std::size_t i = 1; i < row.size(); ++i)
      in.samples(k, static_cast<Eigen::Index>(i - 1)) = row[i];
  }
}

// ---- per estimator: observability, detectability, identifiability ----------------------

struct EstimatorCheck {
  const Context& c;
  const std::string& estimator;
  const toml::node* estimator_node;  // filter.estimator (entry) or null for the default
  const DynamicModel& lifted;        // the filter's model at the measurement epochs
  const DetectabilityReport& det;
};

std::string interval_note(const Context& c) {
  return c.pm.spec.measure_every == 1
             ? std::string()
             : fmt::format(" (of the pair (F^{0}, H): a measurement every {0} steps)",
                           c.pm.spec.measure_every);
}

const toml::node* filter_H(const Context& c) { return c.pm.filter.H; }
const toml::node* filter_Phi(const Context& c) { return c.pm.filter.Phi; }

// A parameter whose basis never reaches the measurements cannot be estimated by anyone.
void require_parameters_reach(const EstimatorCheck& e) {
  const auto& reach = e.det.parameter_reaches_measurements;
  for (std::size_t i = 0; i < reach.size(); ++i) {
    if (reach[i]) continue;
    const auto& phi = e.c.pm.filter.Phi_i;
    fail_at_node(phi.empty() ? filter_Phi(e.c) : phi[i], e.c.model_table, e.c.src,
                 fmt::format("parameter {} (Phi[{}]) acts only on unobservable directions{}: it "
                             "is not identifiable (estimator \"{}\")",
                             e.c.pm.spec.parameters[i], i, interval_note(e.c), e.estimator));
  }
}

// The covariance-matching estimators ("cm", "gls") need an observable pair; the others accept
// a detectable one. Located at the estimator's entry.
void require_observable(const EstimatorCheck& e, const char* what) {
  if (!e.det.observable)
    fail_at_node(e.estimator_node ? e.estimator_node : filter_H(e.c), e.c.model_table, e.c.src,
                 fmt::format("{} (estimator \"{}\") needs an observable model, but {}{}; "
                             "\"ml\", \"als\", \"sage_husa\" and \"fixed\" accept a "
                             "detectable model",
                             what, e.estimator, e.det.message, interval_note(e.c)));
}

// What the estimators' constructors refuse (rank of the design, a Riccati solution, an
// inadmissible start), located at filter.Phi, where theta enters.
template <class Make>
void check_construction(const EstimatorCheck& e, const char* what, Make&& make) {
  try {
    make();
  } catch (const cmkf::Error& err) {
    fail_at_node(filter_Phi(e.c), e.c.model_table, e.c.src,
                 fmt::format("{} (estimator \"{}\") cannot estimate theta{}: {}", what, e.estimator,
                             interval_note(e.c), error_text(err)));
  }
}

// Theta's identifiability for the efficient estimator: the Whittle Fisher information at
// filter.theta0 (its theory, the Cramer-Rao bound, needs it); located at filter.F where it
// cannot be computed, at filter.Phi where it is singular.
void check_fisher_information(const EstimatorCheck& e, const char* what) {
  FisherInformation fi;
  try {
    fi = whittle_fisher_information(e.lifted, e.c.pm.spec.filter.theta);
  } catch (const cmkf::Error& err) {
    fail_at_node(e.c.pm.filter.F, e.c.model_table, e.c.src,
                 fmt::format("{} (estimator \"{}\"): {}", what, e.estimator, error_text(err)));
  }
  if (!fi.identifiable)
    fail_at_node(filter_Phi(e.c), e.c.model_table, e.c.src,
                 fmt::format("{} (estimator \"{}\") cannot identify theta{}: the "
                             "Whittle Fisher information at filter.theta0 has rank {} of {} "
                             "(weakest direction [{:.3g}])",
                             what, e.estimator, interval_note(e.c), fi.rank, fi.parameters,
                             fmt::join(fi.weakest_direction, ", ")));
}

// What a model file must satisfy for estimator `row` (cmkf/estimator_registry.hpp): nothing
// for one that keeps theta0; else an observable pair where it needs one, every parameter
// reaching the measurements, and theta identifiable: by the Fisher information for the
// efficient one, else by building the estimator as the campaign does (the estimators filtering
// from the prior build their start from filter.P0).
void check_estimator(const EstimatorCheck& e, const EstimatorInfo& row) {
  if (!row.estimates_theta) return;
  if (row.needs_observable) require_observable(e, row.what);
  require_parameters_reach(e);
  if (row.theory == AsymptoticTheory::cramer_rao) {
    check_fisher_information(e, row.what);
    return;
  }
  check_construction(e, row.what, [&] {
    const MultirateFilterOptions options = multirate_options(e.c.s.filter);
    row.make({e.lifted, e.c.pm.spec.filter.theta, e.c.pm.spec.filter_P0, options});
  });
}

void check_estimators(const Context& c) {
  const ModelSpec& spec = c.pm.spec;
  DynamicModel lifted = [&] {
    try {
      return lift_model(spec.filter_model(), spec.measure_every);
    } catch (const cmkf::Error& e) {
      // The lifted matrices are powers and sums of F: located at the filter's F.
      fail_at_node(c.pm.filter.F, c.model_table, c.src,
                   fmt::format("the filter's model over the measure_every = {} steps between "
                               "measurements (F^k and the summed noise): {}",
                               spec.measure_every, error_text(e)));
    }
  }();
  const DetectabilityReport det = [&] {
    try {
      return analyze_detectability(lifted.F(), lifted.H(),
                                   {lifted.Phi().begin(), lifted.Phi().end()});
    } catch (const cmkf::Error& e) {
      fail_at_node(filter_H(c), c.model_table, c.src, error_text(e));
    }
  }();
  if (!det.detectable)
    fail_at_node(filter_H(c), c.model_table, c.src, det.message + interval_note(c));
  const auto& names = c.s.filter.estimators;
  for (std::size_t i = 0; i < names.size(); ++i) {
    const EstimatorInfo* row = find_estimator(names[i]);
    if (!row)
      fail_at_node(c.pm.estimator, c.model_table, c.src,
                   fmt::format("estimator \"{}\" cannot run a model file", names[i]));
    const toml::node* at = c.pm.estimator ? &estimator_node(*c.pm.estimator, i) : nullptr;
    check_estimator(EstimatorCheck{c, names[i], at, lifted, det}, *row);
  }
}

}  // namespace

void validate_model(ParsedModel& m, const Scenario& s) {
  const Context c{m, s, s.source, *m.model_table};
  if (m.spec.truth_source == TruthSource::Lti)
    check_side(c, m.spec.truth, m.spec.P0, m.truth, "truth");
  check_side(c, m.spec.filter, m.spec.filter_P0, m.filter, "filter");
  check_intervals(c);
  check_conditioning(c);
  load_input_file(c);
  check_estimators(c);
}

}  // namespace cmkf::mc::detail
