// Fixed-size Kalman filters for 4-6 states (see sized_kalman_core.hpp).
#include "sized_kalman_core.hpp"

namespace cmkf::detail {

std::vector<SizedKalmanEntry> sized_kalman_band_medium() { return sized_band<4,5,6>(); }

}  // namespace cmkf::detail
