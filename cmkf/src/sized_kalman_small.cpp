// Fixed-size Kalman filters for 1-3 states (see sized_kalman_core.hpp).
#include "sized_kalman_core.hpp"

namespace cmkf::detail {

std::vector<SizedKalmanEntry> sized_kalman_band_small() { return sized_band<1,2,3>(); }

}  // namespace cmkf::detail
