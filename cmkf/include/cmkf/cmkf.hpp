#pragma once
/// @file cmkf.hpp
/// Convenience header: the whole public API of the filter library.
#include "cmkf/adaptive_filter.hpp"
#include "cmkf/covariance_matching.hpp"
#include "cmkf/det_math.hpp"
#include "cmkf/error.hpp"
#include "cmkf/fisher.hpp"
#include "cmkf/kalman_filter.hpp"
#include "cmkf/least_squares.hpp"
#include "cmkf/lti_model.hpp"
#include "cmkf/moving_average.hpp"
#include "cmkf/noise_estimator.hpp"
#include "cmkf/observability.hpp"
#include "cmkf/random.hpp"
#include "cmkf/seed_model.hpp"
#include "cmkf/simulator.hpp"
#include "cmkf/types.hpp"
