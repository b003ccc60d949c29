#include "cmkf/format/json_file.hpp"

#include <algorithm>
#include <fstream>
#include <sstream>

#include "cmkf/format/input_error.hpp"
#include "cmkf/format/text_file.hpp"

namespace cmkf::io {

nlohmann::json read_json_file(const std::string& path) {
  const std::string text = read_text_file(path);
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    const auto upto = std::min<std::size_t>(e.byte, text.size());
    const long line = 1 + static_cast<long>(std::count(
                              text.begin(), text.begin() + static_cast<long>(upto), '\n'));
    throw InputError(path, line, "malformed JSON");
  }
}

}  // namespace cmkf::io
