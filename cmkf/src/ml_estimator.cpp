#include "cmkf/ml_estimator.hpp"

#include <algorithm>
#include <cmath>

namespace cmkf {

namespace detail {

void validate(const MlEstimatorOptions& o) {
  CMKF_ENSURE(std::isfinite(o.prior_information) && o.prior_information > 0.0,
              "prior_information must be positive and finite, got {}", o.prior_information);
  CMKF_ENSURE(std::isfinite(o.max_step) && o.max_step > 0.0 && o.max_step <= 5.0,
              "max_step must be in (0, 5], got {}", o.max_step);
  CMKF_ENSURE(std::isfinite(o.log_bound) && o.log_bound > 0.0 && o.log_bound <= 300.0,
              "log_bound must be in (0, 300], got {}", o.log_bound);
  CMKF_ENSURE(std::isfinite(o.forgetting_initial) && o.forgetting_initial >= 0.0 &&
                  o.forgetting_initial < 1.0,
              "forgetting_initial must be in [0, 1), got {}", o.forgetting_initial);
  CMKF_ENSURE(
      std::isfinite(o.forgetting_rate) && o.forgetting_rate >= 0.0 && o.forgetting_rate < 1.0,
      "forgetting_rate must be in [0, 1), got {}", o.forgetting_rate);
  CMKF_ENSURE(std::isfinite(o.conservative_sigmas) && std::abs(o.conservative_sigmas) <= 10.0,
              "conservative_sigmas must be in [-10, 10], got {}", o.conservative_sigmas);
}

}  // namespace detail

}  // namespace cmkf
