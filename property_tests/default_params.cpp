// Makes a plain `ctest` run deterministic: when RC_PARAMS is not set, RapidCheck would draw a
// fresh random seed per process; this sets the pull-request CI profile instead (README.md).
// An RC_PARAMS in the environment (CI, nightly, a replay) always wins. RapidCheck reads its
// configuration lazily, on the first property, so setting it during static initialisation
// is early enough.
#include <cstdlib>

namespace {

/// The CI profile: the pinned seed and case count of ci/test (keep the two equal).
constexpr const char* kDefaultParams = "seed=20261213 max_success=100 verbose_progress=0";

const bool kDefaultParamsSet = [] {
  return ::setenv("RC_PARAMS", kDefaultParams, /*overwrite=*/0) == 0;
}();

}  // namespace
