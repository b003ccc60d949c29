// Fuzz harness: a checkpoint folder's .chunks/config.json as `cmkf merge` reads it, from its
// JSON text to the campaign plan (campaign_engine.hpp, plan_from_checkpoint_config).
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "campaign_engine.hpp"
#include "cmkf/format/json_file.hpp"
#include "fuzz_harness.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  cmkf::fuzz::expect_accepted_or_located({{"config.json", cmkf::fuzz::count_lines(text)}}, [&] {
    const nlohmann::json doc = cmkf::io::parse_json_text(text, "config.json");
    const cmkf::mc::detail::Plan plan =
        cmkf::mc::detail::plan_from_checkpoint_config(doc, "config.json");
    if (plan.chunks < 1 || plan.K < 1) cmkf::fuzz::fail("accepted an empty plan", text);
  });
  // The same record made consistent by hand (its fingerprint recomputed: a checksum is not a
  // signature), so that the values themselves reach make_plan's preconditions.
  nlohmann::json forged;
  try {
    forged = nlohmann::json::parse(text);
    const auto s = cmkf::mc::detail::scenario_from_config(forged.at("config"), "config.json");
    forged["fingerprint"] = cmkf::mc::detail::plan_fingerprint(s, nullptr);
  } catch (const std::exception&) {
    return 0;  // refused before any value is used: the first part covers it
  }
  cmkf::fuzz::expect_accepted_or_located({{"config.json", 1}}, [&] {
    const auto plan = cmkf::mc::detail::plan_from_checkpoint_config(forged, "config.json");
    if (plan.chunks < 1 || plan.K < 1 || plan.runs < 2)
      cmkf::fuzz::fail("accepted an empty plan", text);
  });
  return 0;
}
