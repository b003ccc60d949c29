// Fuzz harness: the campaign folder's JSON documents as `cmkf verify`, `report` and `--resume`
// read them: campaign.json (format, model, campaign fields and its file records) and
// evidence.json, from text a user may have altered (format/json_file.hpp).
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "cmkf/format/campaign_format.hpp"
#include "cmkf/format/evidence_format.hpp"
#include "cmkf/format/file_records.hpp"
#include "cmkf/format/json_file.hpp"
#include "fuzz_harness.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::vector<cmkf::fuzz::Source> where{{"campaign.json", cmkf::fuzz::count_lines(text)}};
  cmkf::fuzz::expect_accepted_or_located(where, [&] {
    const nlohmann::json j = cmkf::io::parse_json_text(text, "campaign.json");
    cmkf::fuzz::expect_accepted_or_located(
        where, [&] { (void)cmkf::io::campaign_info_from_json(j, "campaign.json"); });
    cmkf::fuzz::expect_accepted_or_located(
        where, [&] { (void)cmkf::io::file_records_from_json(j, "campaign.json"); });
    cmkf::fuzz::expect_accepted_or_located(
        where, [&] { (void)cmkf::io::evidence_from_json(j, "campaign.json"); });
  });
  return 0;
}
