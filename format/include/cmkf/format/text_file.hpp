#pragma once
/// @file text_file.hpp
/// The one way a user-given file is read whole (scenarios, model files, requirements, CSV,
/// JSON, campaign folders): a missing, unreadable or directory path is refused, located at
/// the path with line 0, before any of its content is interpreted.
#include <string>

namespace cmkf::io {

/// The file's bytes. @throws io::InputError `PATH:0: ...` if PATH is a directory (a stream
/// opened on one reads as empty, which would pass for an empty file) or cannot be opened.
std::string read_text_file(const std::string& path);

}  // namespace cmkf::io
