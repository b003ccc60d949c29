#pragma once
/// @file json_file.hpp
/// Reading a JSON file a user may have altered: a missing file and a syntax error are
/// io::InputErrors located at FILE:LINE (the line of the byte where parsing failed).
#include <nlohmann/json_fwd.hpp>
#include <string>

namespace cmkf::io {

/// @throws io::InputError `PATH:0: cannot open file` or `PATH:LINE: malformed JSON`.
nlohmann::json read_json_file(const std::string& path);
/// The same for text already read (`source` names it in messages).
/// @throws io::InputError `SOURCE:LINE: malformed JSON`.
nlohmann::json parse_json_text(const std::string& text, const std::string& source);

}  // namespace cmkf::io
