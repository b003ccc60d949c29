#pragma once
/// @file fuzz_harness.hpp
/// What every fuzz harness asserts about a parser (docs/robustness.md, "Fuzzing"): for any
/// bytes it either accepts them or refuses them with an io::InputError located in the source
/// it was given (FILE is that source, LINE within [0, lines + 1], a non-empty reason). Any
/// other exception would reach the user as `cmkf: internal error` (exit 3), and a crash, a
/// hang, a leak or undefined behaviour is caught by libFuzzer and the sanitizers; each aborts.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "cmkf/format/input_error.hpp"

namespace cmkf::fuzz {

[[noreturn]] inline void fail(const char* what, const std::string& detail) {
  std::fprintf(stderr, "fuzz: %s: %s\n", what, detail.c_str());
  std::abort();
}

/// The sources (file names) an input's refusal may be located at, with their line counts.
struct Source {
  std::string name;
  long lines = 0;
};

inline long count_lines(std::string_view text) {
  return static_cast<long>(std::count(text.begin(), text.end(), '\n')) + 1;
}

/// Runs `parse`; returns normally if it accepted or refused the input as the contract says.
/// `input` (optional) is the input's text: a refusal located in a file whose path it names (a
/// model's input profile) is located too.
template <class Parse>
void expect_accepted_or_located(const std::vector<Source>& sources, Parse&& parse,
                                std::string_view input = {}) {
  try {
    parse();
  } catch (const io::InputError& e) {
    const auto it = std::find_if(sources.begin(), sources.end(),
                                 [&](const Source& s) { return s.name == e.file(); });
    if (it == sources.end()) {
      if (e.file().empty() || e.line() < 0 || e.reason().empty() ||
          input.find(std::filesystem::path(e.file()).filename().string()) == std::string_view::npos)
        fail("refusal located outside the input", e.what());
      return;
    }
    if (e.line() < 0 || e.line() > it->lines + 1)
      fail("refusal at a line outside the input", e.what());
    if (e.reason().empty()) fail("refusal without a reason", e.what());
  } catch (const std::exception& e) {
    fail("exception other than a located input error", e.what());
  }
}

/// Splits `data` at NUL bytes (a byte no command-line argument can hold) into at most `max`
/// parts; the last part keeps any further NULs.
inline std::vector<std::string> split_at_nul(const unsigned char* data, std::size_t size,
                                             std::size_t max) {
  std::vector<std::string> parts(1);
  for (std::size_t i = 0; i < size; ++i) {
    if (data[i] == '\0' && parts.size() < max)
      parts.emplace_back();
    else
      parts.back().push_back(static_cast<char>(data[i]));
  }
  return parts;
}

}  // namespace cmkf::fuzz
