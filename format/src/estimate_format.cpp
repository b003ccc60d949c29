#include "cmkf/format/estimate_format.hpp"

#include "cmkf/format/campaign_format.hpp"

namespace cmkf::io {

bool is_estimate_folder(const std::filesystem::path& dir) {
  std::error_code ec;
  return !std::filesystem::exists(dir / files::kCampaignJson, ec) &&
         std::filesystem::exists(dir / files::kEstimateJson, ec);
}

std::vector<std::string> innovations_header(const std::vector<std::string>& measurements) {
  std::vector<std::string> h{"t", "nis"};
  for (const char* prefix : {"w_", "nu_", "nu_sd_"})
    for (const auto& j : measurements) h.push_back(prefix + j);
  h.emplace_back("edited");
  return h;
}

}  // namespace cmkf::io
