// Fixed-size Kalman filters for 7-9 states (see sized_kalman_core.hpp).
#include "sized_kalman_core.hpp"

namespace cmkf::detail {

std::vector<SizedKalmanEntry> sized_kalman_band_large() { return sized_band<7,8,9>(); }

}  // namespace cmkf::detail
