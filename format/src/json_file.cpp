#include "cmkf/format/json_file.hpp"

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cmkf/format/input_error.hpp"
#include "cmkf/format/text_file.hpp"

namespace cmkf::io {

nlohmann::json read_json_file(const std::string& path) {
  return parse_json_text(read_text_file(path), path);
}

nlohmann::json parse_json_text(const std::string& text, const std::string& source) {
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    const auto upto = std::min<std::size_t>(e.byte, text.size());
    const long line = 1 + static_cast<long>(std::count(
                              text.begin(), text.begin() + static_cast<long>(upto), '\n'));
    throw InputError(source, line, "malformed JSON");
  } catch (const nlohmann::json::exception& e) {
    // A number beyond double's range (1e999) is refused as out_of_range, without a position.
    throw InputError(source, 0, fmt::format("malformed JSON: {}", e.what()));
  }
}

}  // namespace cmkf::io
