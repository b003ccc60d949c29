#include "cmkf/format/text_file.hpp"

#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <system_error>

#include "cmkf/format/input_error.hpp"

namespace cmkf::io {

std::unique_ptr<std::ifstream> open_input_file(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw InputError(path, 0, "is a directory, not a file");
  auto in = std::make_unique<std::ifstream>(path, std::ios::binary);
  if (!*in) throw InputError(path, 0, "cannot open file (missing or unreadable)");
  return in;
}

namespace {

InputError too_large(const std::string& path, std::size_t max_bytes) {
  return InputError(
      path, 0, fmt::format("larger than {} bytes, the most a file read whole may hold", max_bytes));
}

}  // namespace

void check_file_size(const std::string& path, std::size_t max_bytes) {
  std::error_code ec;
  if (const auto n = std::filesystem::file_size(path, ec); !ec && n > max_bytes)
    throw too_large(path, max_bytes);
}

std::string read_text_file(const std::string& path, std::size_t max_bytes) {
  const auto stream = open_input_file(path);
  std::ifstream& in = *stream;
  std::error_code ec;
  std::string text;
  if (const auto n = std::filesystem::file_size(path, ec); !ec && n <= max_bytes)
    text.reserve(static_cast<std::size_t>(n));
  std::string block(std::size_t{1} << 20, '\0');
  while (in) {
    in.read(block.data(), static_cast<std::streamsize>(block.size()));
    const auto got = static_cast<std::size_t>(in.gcount());
    if (text.size() + got > max_bytes) throw too_large(path, max_bytes);
    text.append(block.data(), got);
  }
  if (in.bad()) throw InputError(path, 0, "read error");
  return text;
}

}  // namespace cmkf::io
