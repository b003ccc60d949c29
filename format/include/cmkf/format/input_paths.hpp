#pragma once
/// @file input_paths.hpp
/// Checks on the paths a command is given, made before anything is opened or written
/// (docs/robustness.md, "The contract"): an input read in several passes must be a regular
/// file, and an output folder must be neither one of the command's input folders nor inside
/// one. Each failure is an io::InputError at line 0.
#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "cmkf/format/input_error.hpp"

namespace cmkf::io {

/// For a reader that reads `path` more than once (`command` names it in the message): a FIFO,
/// a pipe (`<(zcat ...)`, `/dev/stdin`), a character device or a socket yields its bytes once,
/// so a second pass would see an empty stream; and opening a FIFO for reading blocks until a
/// writer appears. The type is taken with stat (std::filesystem::status, which follows
/// symbolic links and opens nothing). A missing path and a directory pass: the opener refuses
/// them with its own message. @throws InputError `PATH:0: not a regular file (...)`.
inline void require_regular_file(const std::string& path, std::string_view command) {
  std::error_code ec;
  const auto type = std::filesystem::status(path, ec).type();
  if (ec || type == std::filesystem::file_type::regular ||
      type == std::filesystem::file_type::directory ||
      type == std::filesystem::file_type::not_found)
    return;
  throw InputError(path, 0,
                   fmt::format("not a regular file (a pipe or FIFO cannot be read in the several "
                               "passes {} makes; write it to a file first)",
                               command));
}

/// A path as compared by the checks below: absolute, with symbolic links and `..` resolved as
/// far as the path exists.
inline std::filesystem::path path_identity(const std::filesystem::path& p) {
  std::error_code ec;
  const std::filesystem::path c =
      std::filesystem::weakly_canonical(std::filesystem::absolute(p), ec);
  return ec ? std::filesystem::absolute(p).lexically_normal() : c;
}

/// Whether `inner` is `outer` or lies below it (both as path_identity gives them).
inline bool path_within(const std::filesystem::path& inner, const std::filesystem::path& outer) {
  const auto strip = [](const std::filesystem::path& p) {  // "a/b/" has an empty last part
    std::vector<std::filesystem::path> parts;
    for (const auto& part : p)
      if (!part.empty()) parts.push_back(part);
    return parts;
  };
  const auto in = strip(inner), out = strip(outer);
  return in.size() >= out.size() && std::equal(out.begin(), out.end(), in.begin());
}

/// The output folder `out` of a command reading the folders `inputs` (`cmkf merge`, `cmkf
/// compare`): writing into an input would mix the outputs with the data they are computed from
/// (a later command on that input, e.g. `cmkf report`, would then replace or delete them). An
/// input inside `out` is allowed (a multi-estimator campaign compares OUT/<estimator> into
/// OUT). @throws InputError `<command line>:0: --out OUT is one of the inputs` / `... inside
/// the input IN`.
inline void refuse_output_in_inputs(const std::string& out,
                                    const std::vector<std::string>& inputs) {
  const std::filesystem::path o = path_identity(out);
  for (const std::string& in : inputs) {
    const std::filesystem::path i = path_identity(in);
    if (!path_within(o, i)) continue;
    if (path_within(i, o))
      throw InputError("<command line>", 0, fmt::format("--out {} is one of the inputs", out));
    throw InputError("<command line>", 0,
                     fmt::format("--out {} is inside the input {}: the outputs would be mixed "
                                 "with the data they are computed from",
                                 out, in));
  }
}

}  // namespace cmkf::io
