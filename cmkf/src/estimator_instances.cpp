// The estimator templates compiled once for the whole suite, at the sizes their headers declare
// `extern` (CMKF_ESTIMATOR_INSTANCES, noise_estimator.hpp; docs/build.md).
#include "cmkf/als_estimator.hpp"
#include "cmkf/covariance_matching.hpp"
#include "cmkf/gls_estimator.hpp"
#include "cmkf/ml_estimator.hpp"
#include "cmkf/sage_husa_estimator.hpp"
#include "cmkf/seed_ml_estimator.hpp"
#include "cmkf/vb_estimator.hpp"

namespace cmkf {

CMKF_ESTIMATOR_INSTANCES(, CovarianceMatchingEstimator);
CMKF_ESTIMATOR_INSTANCES(, SageHusaEstimator);
CMKF_ESTIMATOR_INSTANCES(, VbEstimator);
CMKF_ESTIMATOR_INSTANCES(, GlsEstimator);
CMKF_ESTIMATOR_INSTANCES(, AlsEstimator);
CMKF_ESTIMATOR_INSTANCES(, MlEstimator);
template class MlEstimator<seed::kAxisStates, seed::kAxisMeasurements, seed::kAxisInputs>;

}  // namespace cmkf
