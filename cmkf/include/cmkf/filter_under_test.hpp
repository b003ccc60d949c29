#pragma once
/// @file filter_under_test.hpp
/// The interface through which any filter — the library's adaptive Kalman filter or a user's
/// own, linear or not — runs in a Monte Carlo campaign against a truth model and receives the
/// same verification and report (docs/verify-your-filter.md).
///
/// Call order in one run with a measurement every `measure_every` base steps:
///   start(context)                      once, before step 0
///   update(z_0)                         step 0 is always a measurement step
///   for k = 1 .. K:  predict(u_{k-1});  update(z_k) if k % measure_every == 0
/// On a recording an epoch may instead be update_rows(z_k, rows) (some components) or skip()
/// (none).
/// After each call the campaign reads state() and covariance() (NEES against the truth, every
/// step) and, after update(), innovation() and innovation_covariance() (NIS and whiteness).
/// parameters() is the noise-parameter estimate in force (empty for a filter that estimates
/// none: then the parameter checks are reported as not applicable for that reason).
///
/// @pre Implementations keep covariance() symmetric positive definite and
///      innovation_covariance() positive definite; the campaign refuses (cmkf::Error) otherwise.
#include <cstdint>
#include <functional>
#include <memory>
#include <string_view>

#include "cmkf/error.hpp"
#include "cmkf/types.hpp"

namespace cmkf {

/// What the campaign tells a filter about the problem at the start of a run.
struct FilterContext {
  double dt = 0.0;        ///< base step, s
  int measure_every = 1;  ///< a measurement every k-th base step
  VectorX x0;             ///< the filter's prior mean (the model file's x0, or filter.x0)
  MatrixX P0;             ///< its covariance (P0, or filter.P0)
  VectorX theta0;         ///< initial noise parameters (filter.theta0)
  std::uint64_t seed = 0;  ///< campaign seed and run index, for filters that draw random
  std::uint64_t run = 0;   ///< numbers (e.g. particle filters): use cmkf::RandomStream
};

class FilterUnderTest {
 public:
  virtual ~FilterUnderTest() = default;
  /// Identifier recorded as the campaign's estimator ("cm", "ml", "fixed" or the user's).
  virtual std::string_view name() const = 0;
  virtual void start(const FilterContext& context) = 0;
  /// Propagates one base step with the known input u (size: the model's inputs, maybe 0).
  virtual void predict(const VectorX& u) = 0;
  /// Measurement update with z.
  virtual void update(const VectorX& z) = 0;
  /// On a recording (docs/model-files.md, "Recordings"): the epoch closing the current interval
  /// measures only the components `rows` of z (the others are NaN). Default: refused;
  /// handles_partial_measurements() says whether a filter takes them (checked before any work).
  virtual void update_rows(const VectorX& z, const MeasurementRows& rows) {
    (void)z;
    (void)rows;
    CMKF_ENSURE(false, "filter \"{}\" does not take partial measurements", name());
  }
  virtual bool handles_partial_measurements() const { return false; }
  /// On a recording: the epoch closing the current interval has no measurement (missing, or
  /// edited by the innovation gate), in place of update(). Default: nothing (the filter keeps
  /// its prediction), which is right for a filter without an estimator of its own.
  virtual void skip() {}
  virtual bool handles_missing_measurements() const { return true; }
  virtual const VectorX& state() const = 0;
  virtual const MatrixX& covariance() const = 0;
  /// nu = z - h(x^-) of the last update, and its covariance S.
  virtual const VectorX& innovation() const = 0;
  virtual const MatrixX& innovation_covariance() const = 0;
  /// theta in force (used for the next prediction); empty if the filter estimates none.
  virtual const VectorX& parameters() const {
    static const VectorX none;
    return none;
  }
  /// Latest raw estimate (NaN until the first one); defaults to parameters().
  virtual const VectorX& parameters_raw() const { return parameters(); }
  /// Raw estimates refused so far (admissibility rule), 0 if the filter has none.
  virtual std::int64_t inadmissible_steps() const { return 0; }
};

/// Makes a fresh filter for each run (called concurrently from worker threads: it must not
/// share mutable state between the filters it returns).
using FilterFactory = std::function<std::unique_ptr<FilterUnderTest>()>;

}  // namespace cmkf
