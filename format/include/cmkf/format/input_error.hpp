#pragma once
/// @file input_error.hpp
/// Errors in what a user gave (files, options): always located as FILE:LINE so the CLI can print
/// the one-line `cmkf: error: FILE:LINE: what is wrong` and exit with code 2 (docs/cli.md,
/// "Bad input"). For command-line options FILE is `<command line>` or `--set[i]` and LINE the
/// position; for a whole-file problem LINE is 0.
#include <fmt/format.h>

#include <stdexcept>
#include <string>

namespace cmkf::io {

class InputError : public std::runtime_error {
 public:
  InputError(std::string file, long line, const std::string& what)
      : std::runtime_error(fmt::format("{}:{}: {}", file, line, what)),
        file_(std::move(file)),
        line_(line),
        reason_(what) {}
  const std::string& file() const { return file_; }
  long line() const { return line_; }
  /// What is wrong, without the location.
  const std::string& reason() const { return reason_; }

 private:
  std::string file_;
  long line_;
  std::string reason_;
};

/// Exit code for bad input (usage errors included).
inline constexpr int kExitInputError = 2;
/// Exit code of a command ended by SIGINT or SIGTERM: 128 + SIGINT, as shells report it.
inline constexpr int kExitStopped = 130;

}  // namespace cmkf::io
