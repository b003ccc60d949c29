// Fuzz harness: `--set KEY=VALUE` overlays (up to 8, separated by NUL bytes, which no argument
// can hold) on the built-in seed scenario and on a shipped model file (montecarlo/scenario.hpp).
#include <cstdint>
#include <string>

#include "cmkf/format/text_file.hpp"
#include "cmkf/montecarlo/scenario.hpp"
#include "fuzz_harness.hpp"

namespace {

std::vector<cmkf::fuzz::Source> sources(const std::string& base, const std::string& base_text,
                                        std::size_t sets) {
  std::vector<cmkf::fuzz::Source> s{{base, cmkf::fuzz::count_lines(base_text)}};
  for (std::size_t i = 1; i <= sets; ++i) s.push_back({cmkf::mc::override_source(i), 1});
  return s;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string model_path = CMKF_FUZZ_MODEL_FILE;
  static const std::string model_text = cmkf::io::read_text_file(model_path);
  const std::vector<std::string> sets = cmkf::fuzz::split_at_nul(data, size, 8);
  const std::string& seed_text = cmkf::mc::seed_scenario_toml();
  cmkf::fuzz::expect_accepted_or_located(sources("seed", seed_text, sets.size()), [&] {
    (void)cmkf::mc::parse_scenario(seed_text, "seed", sets);
  });
  cmkf::fuzz::expect_accepted_or_located(sources(model_path, model_text, sets.size()), [&] {
    (void)cmkf::mc::parse_scenario(model_text, model_path, sets);
  });
  return 0;
}
