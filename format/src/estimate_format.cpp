#include "cmkf/format/estimate_format.hpp"

#include <algorithm>

namespace cmkf::io {

std::vector<std::string> innovations_header(const std::vector<std::string>& measurements) {
  std::vector<std::string> h{"t", "nis"};
  for (const char* prefix : {"w_", "nu_", "nu_sd_"})
    for (const auto& j : measurements) h.push_back(prefix + j);
  h.emplace_back("edited");
  return h;
}

RecordedWriter& RecordedWriter::write(std::string_view text) {
  out_ << text;
  hash_.update(text);
  record_.bytes += text.size();
  record_.lines += static_cast<std::uintmax_t>(std::count(text.begin(), text.end(), '\n'));
  return *this;
}

FileRecord RecordedWriter::record() {
  record_.sha256 = hash_.hex_digest();
  return record_;
}

}  // namespace cmkf::io
