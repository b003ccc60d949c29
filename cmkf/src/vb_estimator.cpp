#include "cmkf/vb_estimator.hpp"

namespace cmkf::detail {

void validate(const VbOptions& o) {
  CMKF_ENSURE(std::isfinite(o.tau) && o.tau > 0.0 && o.tau <= 1e12,
              "vb tau must be in (0, 1e12], got {}", o.tau);
  CMKF_ENSURE(std::isfinite(o.rho) && o.rho > 0.0 && o.rho <= 1.0,
              "vb rho must be in (0, 1], got {}", o.rho);
  CMKF_ENSURE(o.iterations >= 1 && o.iterations <= 1000,
              "vb iterations must be in [1, 1000], got {}", o.iterations);
}

}  // namespace cmkf::detail
