#include "cmkf/format/estimate_format.hpp"

namespace cmkf::io {

std::vector<std::string> innovations_header(const std::vector<std::string>& measurements) {
  std::vector<std::string> h{"t", "nis"};
  for (const char* prefix : {"w_", "nu_", "nu_sd_"})
    for (const auto& j : measurements) h.push_back(prefix + j);
  h.emplace_back("edited");
  return h;
}

}  // namespace cmkf::io
