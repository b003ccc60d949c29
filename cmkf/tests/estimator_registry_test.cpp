// The estimator registry (cmkf/estimator_registry.hpp): the names and their order, which the
// configuration's messages list, and the kinds the upper layers dispatch on.
#include "cmkf/estimator_registry.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "cmkf/error.hpp"
#include "lti_fixtures.hpp"

namespace {

TEST(EstimatorRegistry, NamesInTableOrder) {
  const std::vector<std::string> expected{"cm", "fixed", "ml", "gls", "als", "sage_husa", "vb"};
  EXPECT_EQ(cmkf::estimator_names(), expected);
  EXPECT_EQ(cmkf::multirate_estimators(), expected);
  ASSERT_EQ(cmkf::estimator_registry().size(), expected.size());
  for (const auto& name : expected) {
    const cmkf::EstimatorInfo* e = cmkf::find_estimator(name);
    ASSERT_NE(e, nullptr) << name;
    EXPECT_EQ(e->name, name);
    EXPECT_EQ(&cmkf::estimator_info(name), e);
  }
  EXPECT_EQ(cmkf::find_estimator("sage-husa"), nullptr);
  try {
    cmkf::estimator_info("magic");
    ADD_FAILURE() << "no error for an unknown name";
  } catch (const cmkf::Error& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "unknown estimator \"magic\" (known: cm, fixed, ml, gls, als, sage_husa, vb)"),
              std::string::npos)
        << e.what();
  }
}

TEST(EstimatorRegistry, KindsTheUpperLayersDispatchOn) {
  using cmkf::AsymptoticTheory;
  EXPECT_EQ(cmkf::estimator_info("cm").theory, AsymptoticTheory::covariance_matching);
  EXPECT_EQ(cmkf::estimator_info("gls").theory, AsymptoticTheory::gls_sandwich);
  EXPECT_EQ(cmkf::estimator_info("ml").theory, AsymptoticTheory::cramer_rao);
  for (const char* name : {"fixed", "als", "sage_husa", "vb"})
    EXPECT_EQ(cmkf::estimator_info(name).theory, AsymptoticTheory::none) << name;
  for (const auto& e : cmkf::estimator_registry()) {
    const std::string name = e.name;
    EXPECT_EQ(e.needs_observable, name == "cm" || name == "gls") << name;
    EXPECT_EQ(e.filters_from_prior, name == "ml" || name == "sage_husa" || name == "vb") << name;
    EXPECT_EQ(e.estimates_theta, name != "fixed") << name;
  }
}

// Every row's two factories build its estimator: on a model file's (lifted) model and on the
// seed scenario's 6-state model.
TEST(EstimatorRegistry, EveryRowBuildsOnBothModels) {
  const cmkf::DynamicModel model = cmkf::testing::system_with_index(2);
  const cmkf::VectorX theta = cmkf::VectorX::Constant(2, 0.01);
  const cmkf::MatrixX P0 = cmkf::MatrixX::Identity(model.states(), model.states());
  const cmkf::MultirateFilterOptions options;
  const cmkf::seed::FilterParameters fp;
  const cmkf::seed::Model seed_model = cmkf::seed::make_model(fp);
  const cmkf::VectorX seed_theta = cmkf::VectorX::Constant(2, 1e-4);
  for (const auto& e : cmkf::estimator_registry()) {
    EXPECT_NO_THROW(e.make({model, theta, P0, options})) << e.name;
    EXPECT_NO_THROW(e.make_seed({fp, seed_model, seed_theta, options})) << e.name;
  }
}

}  // namespace
