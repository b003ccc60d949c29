#pragma once
// Helpers shared by the verification tests: statistically derived rate checks and exception
// checks that print what was expected, what happened and the difference.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <functional>
#include <initializer_list>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "cmkf/error.hpp"
#include "cmkf/verification/statistics.hpp"

namespace cmkf::verification::testing {

/// Confidence of the Clopper-Pearson intervals used to judge simulated rates. 0.999 makes a
/// correct implementation fail a given rate check with probability <= 0.001 over seeds; the
/// seeds are fixed, so the outcome is deterministic.
inline constexpr double kRateConfidence = 0.999;

/// Passes iff `expected_rate` lies in the Clopper-Pearson interval of events / trials.
inline ::testing::AssertionResult RateConsistent(std::int64_t events, std::int64_t trials,
                                                 double expected_rate,
                                                 double confidence = kRateConfidence) {
  const Interval ci = clopper_pearson(events, trials, confidence);
  const std::string account = "events " + std::to_string(events) + " / " + std::to_string(trials) +
                              " = " + std::to_string(ci.estimate) + ", " +
                              std::to_string(confidence) + " Clopper-Pearson interval [" +
                              std::to_string(ci.lower) + ", " + std::to_string(ci.upper) +
                              "], expected rate " + std::to_string(expected_rate) +
                              ", difference " + std::to_string(ci.estimate - expected_rate);
  if (ci.contains(expected_rate)) {
    return ::testing::AssertionSuccess() << account;
  }
  return ::testing::AssertionFailure() << account;
}

/// Passes iff the Clopper-Pearson interval of events / trials lies entirely above `floor`.
inline ::testing::AssertionResult RateAbove(std::int64_t events, std::int64_t trials, double floor,
                                            double confidence = kRateConfidence) {
  const Interval ci = clopper_pearson(events, trials, confidence);
  const std::string account = "events " + std::to_string(events) + " / " + std::to_string(trials) +
                              ", interval lower end " + std::to_string(ci.lower) +
                              ", required above " + std::to_string(floor) + ", difference " +
                              std::to_string(ci.lower - floor);
  if (ci.lower > floor) {
    return ::testing::AssertionSuccess() << account;
  }
  return ::testing::AssertionFailure() << account;
}

/// Passes iff `call` throws cmkf::Error whose message contains every fragment.
inline ::testing::AssertionResult ThrowsInvalid(const std::function<void()>& call,
                                                std::initializer_list<std::string> fragments) {
  try {
    call();
  } catch (const cmkf::Error& e) {
    const std::string what = e.what();
    for (const std::string& f : fragments) {
      if (what.find(f) == std::string::npos) {
        return ::testing::AssertionFailure()
               << "message '" << what << "' lacks expected fragment '" << f << "'";
      }
    }
    return ::testing::AssertionSuccess() << what;
  } catch (const std::exception& e) {
    return ::testing::AssertionFailure()
           << "threw a different exception type with message '" << e.what() << "'";
  }
  return ::testing::AssertionFailure() << "did not throw";
}

/// How many of `trials` simulated tests reject: `rejects()` simulates one and says whether it
/// rejected.
template <class Trial>
std::int64_t count_rejected(int trials, Trial&& rejects) {
  std::int64_t rejections = 0;
  for (int t = 0; t < trials; ++t) {
    rejections += rejects() ? 1 : 0;
  }
  return rejections;
}

/// Fills `v` with draws of `dist`, in order.
template <class Distribution>
void draw_into(std::vector<double>& v, Distribution& dist, std::mt19937_64& rng) {
  for (double& x : v) {
    x = dist(rng);
  }
}

/// The average of `n` draws of `dist`, each multiplied by `scale` (a mis-scaled covariance).
template <class Distribution>
double mean_of_draws(std::mt19937_64& rng, Distribution& dist, int n, double scale = 1.0) {
  double sum = 0.0;
  for (int i = 0; i < n; ++i) {
    sum += scale * dist(rng);
  }
  return sum / n;
}

/// NEES of `steps` consecutive error vectors of dimension `dof`, each component a stationary
/// Gaussian AR(1) with coefficient phi and unit variance. Every NEES is exactly chi2(dof) but
/// consecutive values are correlated, corr(NEES_t, NEES_{t+h}) = phi^(2h), like the NEES of a
/// real filter. `scale` multiplies the NEES (a mis-scaled covariance).
inline std::vector<double> correlated_nees(std::mt19937_64& rng, int steps, int dof, double phi,
                                           double scale = 1.0) {
  std::normal_distribution<double> normal(0.0, 1.0);
  const double innovation_sd = std::sqrt(1.0 - phi * phi);
  std::vector<double> e(static_cast<std::size_t>(dof));
  for (double& v : e) {
    v = normal(rng);
  }
  std::vector<double> nees(static_cast<std::size_t>(steps));
  for (double& out : nees) {
    double sum = 0.0;
    for (double& v : e) {
      sum += v * v;
      v = phi * v + innovation_sd * normal(rng);
    }
    out = scale * sum;
  }
  return nees;
}

}  // namespace cmkf::verification::testing
