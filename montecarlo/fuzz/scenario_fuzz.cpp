// Fuzz harness: a scenario or model file (`--scenario FILE`) as the scenario parser reads it,
// every key validated before any work (montecarlo/scenario.hpp, model_spec.hpp). A refusal
// may also be located in a file the input names (a model's input profile, line 0 or in it).
#include <cstdint>
#include <string>

#include "cmkf/montecarlo/scenario.hpp"
#include "fuzz_harness.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  cmkf::fuzz::expect_accepted_or_located(
      {{"fuzz.toml", cmkf::fuzz::count_lines(text)}},
      [&] {
        const cmkf::mc::Scenario s = cmkf::mc::parse_scenario(text, "fuzz.toml");
        // What every command computes from an accepted scenario first.
        if (s.steps() < 1) cmkf::fuzz::fail("accepted a scenario without a step", text);
      },
      text);
  return 0;
}
