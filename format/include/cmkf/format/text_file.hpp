#pragma once
/// @file text_file.hpp
/// The one way a user-given file is read whole (scenarios, model files, requirements, CSV,
/// JSON, campaign folders): a missing, unreadable or directory path is refused, located at
/// the path with line 0, before any of its content is interpreted.
#include <cstddef>
#include <fstream>
#include <memory>
#include <string>

namespace cmkf::io {

/// The largest file read whole (1 GiB): a path such as /dev/zero, or a runaway file, is refused
/// once this many bytes have been read instead of exhausting memory.
inline constexpr std::size_t kMaxTextFileBytes = std::size_t{1} << 30;

/// The file's bytes. @throws io::InputError `PATH:0: ...` if PATH is a directory (a stream
/// opened on one reads as empty, which would pass for an empty file), cannot be opened, or
/// holds more than `max_bytes`.
std::string read_text_file(const std::string& path, std::size_t max_bytes = kMaxTextFileBytes);

/// For readers that stream a file into a structure as large as the file (csv.hpp's tables):
/// read_text_file's limit checked on the file's size before reading. A size that cannot be
/// known (a pipe) passes. @throws io::InputError `PATH:0: larger than ...`.
void check_file_size(const std::string& path, std::size_t max_bytes = kMaxTextFileBytes);

/// The file opened for reading in binary mode under the same rules (for readers that stream a
/// file instead of holding it whole). @throws io::InputError `PATH:0: ...`.
std::unique_ptr<std::ifstream> open_input_file(const std::string& path);

}  // namespace cmkf::io
