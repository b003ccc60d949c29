// Innovation whiteness tests, streaming and batch (Bar-Shalom et al. 2001, sec. 5.4.2;
// docs/math.md, "Whiteness"). The batch function is a loop over the streaming accumulators so that
// both paths share one implementation.
#include "cmkf/verification/whiteness.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string_view>
#include <utility>
#include <vector>

#include "distributions.hpp"
#include "validate.hpp"

namespace cmkf::verification {
namespace {

void check_options(std::string_view fn, const WhitenessOptions& options) {
  if (options.max_lag < 1) {
    detail::fail(fn, "options.max_lag must be >= 1, got {}", options.max_lag);
  }
  for (const int k : options.ensemble_steps) {
    if (k < 0) {
      detail::fail(fn, "options.ensemble_steps must be >= 0, got {}", k);
    }
  }
  detail::require_probability(fn, "options.test_alpha", options.test_alpha);
  detail::require_probability(fn, "options.family_alpha", options.family_alpha);
}

std::vector<int> sorted_unique(std::vector<int> steps) {
  std::sort(steps.begin(), steps.end());
  steps.erase(std::unique(steps.begin(), steps.end()), steps.end());
  return steps;
}

// Union of [k, k + L] over the ensemble steps, sorted: the steps whose innovations the
// ensemble statistic needs.
std::vector<int> captured_steps_for(const std::vector<int>& ensemble_steps, int max_lag) {
  std::vector<int> captured;
  for (const int k : ensemble_steps) {
    for (int j = 0; j <= max_lag; ++j) {
      captured.push_back(k + j);
    }
  }
  return sorted_unique(std::move(captured));
}

// Index of `step` in the sorted captured list (present by construction).
Eigen::Index captured_index(const std::vector<int>& captured, int step) {
  return static_cast<Eigen::Index>(std::lower_bound(captured.begin(), captured.end(), step) -
                                   captured.begin());
}

int required_steps(const std::vector<int>& captured, int max_lag) {
  return std::max(max_lag + 1, captured.empty() ? 0 : captured.back() + 1);
}

WhitenessEntry make_entry(int lag, int step, int component, double value, double sigma,
                          double z_crit) {
  WhitenessEntry e;
  e.lag = lag;
  e.step = step;
  e.component = component;
  e.value = value;
  e.sigma = sigma;
  e.lower = -z_crit * sigma;
  e.upper = z_crit * sigma;
  e.p_value = detail::normal_two_sided_p(value / sigma);
  e.passed = value >= e.lower && value <= e.upper;
  return e;
}

}  // namespace

RunWhitenessAccumulator::RunWhitenessAccumulator(int components, const WhitenessOptions& options)
    : components_(components), max_lag_(options.max_lag) {
  constexpr std::string_view fn = "RunWhitenessAccumulator";
  detail::require_positive(fn, "components", components);
  check_options(fn, options);
  captured_steps_ = captured_steps_for(sorted_unique(options.ensemble_steps), max_lag_);
  history_ = Eigen::MatrixXd::Zero(components_, max_lag_ + 1);
  lagged_ = Eigen::MatrixXd::Zero(components_, max_lag_ + 1);
  captured_ = Eigen::MatrixXd::Zero(components_, static_cast<Eigen::Index>(captured_steps_.size()));
}

void RunWhitenessAccumulator::add(const Eigen::Ref<const Eigen::VectorXd>& innovation) {
  constexpr std::string_view fn = "RunWhitenessAccumulator::add";
  if (innovation.size() != components_) {
    detail::fail(fn, "innovation has {} components, expected {}", innovation.size(), components_);
  }
  if (!innovation.allFinite()) {
    detail::fail(fn, "innovation at step {} has a non-finite entry", steps_);
  }
  const int slots = max_lag_ + 1;
  history_.col(steps_ % slots) = innovation;
  const int top = std::min(max_lag_, steps_);
  for (int j = 0; j <= top; ++j) {
    lagged_.col(j) += history_.col((steps_ - j) % slots).cwiseProduct(innovation);
  }
  if (next_capture_ < captured_steps_.size() && captured_steps_[next_capture_] == steps_) {
    captured_.col(static_cast<Eigen::Index>(next_capture_)) = innovation;
    ++next_capture_;
  }
  ++steps_;
}

WhitenessAccumulator::WhitenessAccumulator(int components, WhitenessOptions options)
    : components_(components), options_(std::move(options)) {
  constexpr std::string_view fn = "WhitenessAccumulator";
  detail::require_positive(fn, "components", components);
  check_options(fn, options_);
  options_.ensemble_steps = sorted_unique(std::move(options_.ensemble_steps));
  captured_steps_ = captured_steps_for(options_.ensemble_steps, options_.max_lag);
  r_sum_ = Eigen::MatrixXd::Zero(components_, options_.max_lag);
  var_sum_ = Eigen::VectorXd::Zero(options_.max_lag);
  scatter_.assign(captured_steps_.size(), Eigen::MatrixXd::Zero(components_, components_));
  cross_ = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(options_.ensemble_steps.size()),
                                 options_.max_lag);
}

void WhitenessAccumulator::require_compatible(const WhitenessOptions& other_options,
                                              int other_components, const char* what) const {
  std::vector<int> other_steps = sorted_unique(other_options.ensemble_steps);
  if (other_components != components_ || other_options.max_lag != options_.max_lag) {
    detail::fail(what, "components/max_lag {}/{} differ from this accumulator's {}/{}",
                 other_components, other_options.max_lag, components_, options_.max_lag);
  }
  if (captured_steps_for(other_steps, other_options.max_lag) != captured_steps_) {
    detail::fail(what, "ensemble steps [{}] differ from this accumulator's [{}]",
                 fmt::join(other_steps, ", "), fmt::join(options_.ensemble_steps, ", "));
  }
}

void WhitenessAccumulator::add_run(const RunWhitenessAccumulator& run) {
  constexpr const char* fn = "WhitenessAccumulator::add_run";
  if (run.components_ != components_ || run.max_lag_ != options_.max_lag ||
      run.captured_steps_ != captured_steps_) {
    detail::fail(fn, "run accumulator built with other options (components {}, max_lag {})",
                 run.components_, run.max_lag_);
  }
  const int needed = required_steps(captured_steps_, options_.max_lag);
  if (run.steps_ < needed) {
    detail::fail(fn, "run has {} steps; max_lag {} and the ensemble steps need at least {}",
                 run.steps_, options_.max_lag, needed);
  }
  for (Eigen::Index c = 0; c < components_; ++c) {
    if (!(run.lagged_(c, 0) > 0.0)) {
      detail::fail(fn, "component {} of the run's innovations is identically zero", c);
    }
  }
  const double k = static_cast<double>(run.steps_);
  for (int j = 1; j <= options_.max_lag; ++j) {
    r_sum_.col(j - 1) += run.lagged_.col(j).cwiseQuotient(run.lagged_.col(0));
    var_sum_(j - 1) += (k - static_cast<double>(j)) / (k * k);
  }
  for (std::size_t s = 0; s < captured_steps_.size(); ++s) {
    const auto v = run.captured_.col(static_cast<Eigen::Index>(s));
    scatter_[s] += v * v.transpose();
  }
  for (std::size_t e = 0; e < options_.ensemble_steps.size(); ++e) {
    const Eigen::Index base = captured_index(captured_steps_, options_.ensemble_steps[e]);
    for (int j = 1; j <= options_.max_lag; ++j) {
      cross_(static_cast<Eigen::Index>(e), j - 1) +=
          run.captured_.col(base).dot(run.captured_.col(base + j));
    }
  }
  min_steps_ = runs_ == 0 ? run.steps_ : std::min(min_steps_, run.steps_);
  ++runs_;
}

void WhitenessAccumulator::merge(const WhitenessAccumulator& other) {
  require_compatible(other.options_, other.components_, "WhitenessAccumulator::merge");
  if (other.runs_ == 0) {
    return;
  }
  r_sum_ += other.r_sum_;
  var_sum_ += other.var_sum_;
  for (std::size_t s = 0; s < scatter_.size(); ++s) {
    scatter_[s] += other.scatter_[s];
  }
  cross_ += other.cross_;
  min_steps_ = runs_ == 0 ? other.min_steps_ : std::min(min_steps_, other.min_steps_);
  runs_ += other.runs_;
}

WhitenessResult WhitenessAccumulator::result() const {
  constexpr std::string_view fn = "WhitenessAccumulator::result";
  if (runs_ == 0) {
    detail::fail(fn, "no run was added");
  }
  if (!options_.ensemble_steps.empty() && runs_ < 2) {
    detail::fail(fn, "the ensemble statistic needs at least 2 runs, got {}", runs_);
  }
  const double n = static_cast<double>(runs_);
  const double z_crit = detail::z_critical(options_.test_alpha);
  WhitenessResult result;
  result.runs = runs_;
  result.components = components_;
  result.max_lag = options_.max_lag;
  result.min_steps = min_steps_;

  // (a) Ensemble statistic; null variance tr(S_a S_b) / (N tr S_a tr S_b) (= 1/N for m = 1).
  for (std::size_t e = 0; e < options_.ensemble_steps.size(); ++e) {
    const int k = options_.ensemble_steps[e];
    const std::size_t a = static_cast<std::size_t>(captured_index(captured_steps_, k));
    const double tr_a = scatter_[a].trace();
    if (!(tr_a > 0.0)) {
      detail::fail(fn, "innovations at step {} are zero in every run", k);
    }
    for (int j = 1; j <= options_.max_lag; ++j) {
      const std::size_t b = a + static_cast<std::size_t>(j);
      const double tr_b = scatter_[b].trace();
      if (!(tr_b > 0.0)) {
        detail::fail(fn, "innovations at step {} are zero in every run", k + j);
      }
      const double rho = cross_(static_cast<Eigen::Index>(e), j - 1) / std::sqrt(tr_a * tr_b);
      const double variance = scatter_[a].cwiseProduct(scatter_[b]).sum() / (n * tr_a * tr_b);
      result.ensemble.push_back(make_entry(j, k, -1, rho, std::sqrt(variance), z_crit));
    }
  }
  // (b) Time-averaged statistic per lag and component, averaged over runs.
  for (int j = 1; j <= options_.max_lag; ++j) {
    const double sigma = std::sqrt(var_sum_(j - 1)) / n;
    for (int c = 0; c < components_; ++c) {
      result.time_average.push_back(make_entry(j, -1, c, r_sum_(c, j - 1) / n, sigma, z_crit));
    }
  }

  std::vector<double> p_values;
  p_values.reserve(result.ensemble.size() + result.time_average.size());
  std::size_t outside = 0;
  const WhitenessEntry* worst = nullptr;
  for (const auto* list : {&result.ensemble, &result.time_average}) {
    for (const WhitenessEntry& entry : *list) {
      p_values.push_back(entry.p_value);
      outside += entry.passed ? 0U : 1U;
      if (worst == nullptr || entry.p_value < worst->p_value) {
        worst = &entry;
      }
    }
  }
  result.family = holm_family(p_values, options_.family_alpha);
  result.passed = result.family.passed;
  result.message = fmt::format(
      "{} runs, {} components, lags 1..{}, shortest run {} steps: {} of {} entries outside their "
      "{:g} bounds; Holm at family alpha {:g} rejects {}; smallest p {:.3g} ({} lag {}, {} {}, "
      "value {:.4g}, sigma {:.3g})",
      runs_, components_, options_.max_lag, min_steps_, outside, p_values.size(),
      1.0 - options_.test_alpha, options_.family_alpha, result.family.rejections, worst->p_value,
      worst->step >= 0 ? "ensemble" : "time-average", worst->lag,
      worst->step >= 0 ? "step" : "component", worst->step >= 0 ? worst->step : worst->component,
      worst->value, worst->sigma);
  return result;
}

WhitenessResult innovation_whiteness(std::span<const Eigen::MatrixXd> runs,
                                     const WhitenessOptions& options) {
  constexpr std::string_view fn = "innovation_whiteness";
  if (runs.empty()) {
    detail::fail(fn, "runs must not be empty");
  }
  check_options(fn, options);
  const auto components = static_cast<int>(runs[0].cols());
  if (components < 1) {
    detail::fail(fn, "runs[0] has no columns (components)");
  }
  const std::vector<int> captured =
      captured_steps_for(sorted_unique(options.ensemble_steps), options.max_lag);
  const int needed = required_steps(captured, options.max_lag);
  WhitenessAccumulator accumulator(components, options);
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const Eigen::MatrixXd& run = runs[i];
    if (run.cols() != components) {
      detail::fail(fn, "runs[{}] has {} columns, runs[0] has {}", i, run.cols(), components);
    }
    if (run.rows() < needed) {
      detail::fail(fn, "runs[{}] has {} steps; max_lag {} and the ensemble steps need {}", i,
                   run.rows(), options.max_lag, needed);
    }
    if (!run.allFinite()) {
      detail::fail(fn, "runs[{}] has a non-finite entry", i);
    }
    RunWhitenessAccumulator one(components, options);
    for (Eigen::Index t = 0; t < run.rows(); ++t) {
      one.add(run.row(t).transpose());
    }
    accumulator.add_run(one);
  }
  return accumulator.result();
}

}  // namespace cmkf::verification
