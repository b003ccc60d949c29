#pragma once
/// @file command_summary.hpp
/// What a library command (run_campaign, run_verify, run_report, ...) hands back instead of
/// printing: an outcome, the lines a front end shows, the warnings (docs/architecture.md,
/// "Commands and the CLI"). Commands take an Options struct, return a Summary derived from
/// CommandSummary, and throw io::InputError for bad input; they print nothing and never choose
/// a process exit code. The `cmkf` executable (cli/) prints `message` on stdout unless --quiet,
/// the notes, warnings and `error` on stderr, and maps `outcome` to its exit code (docs/cli.md,
/// "Exit codes").
#include <string>
#include <vector>

namespace cmkf::io {

enum class Outcome {
  Done,         ///< the command did its work (a verdict: PASS)
  VerdictFail,  ///< a verdict was reached and it is FAIL; the outputs are complete
  /// The main outputs are written, but what was also asked for needs something the user must
  /// provide (`error`: FILE:LINE: what is wrong, as io::InputError says it)
  BadInput,
  Stopped,     ///< a stop (SIGINT, SIGTERM) ended the work; `error` says what is complete
  ToolFailed,  ///< a program the command called failed after the main outputs (`error`)
};

struct CommandSummary {
  Outcome outcome = Outcome::Done;
  /// What was done, in lines that each end in '\n' (empty: nothing to say).
  std::string message;
  /// Warnings about the inputs that did not stop the command, one line each, without '\n'.
  std::vector<std::string> warnings;
  /// Notes on how the input was read (an old name accepted for a new one), one line each.
  std::vector<std::string> notes;
  /// For BadInput, Stopped and ToolFailed: the one line that says what happened, without '\n'.
  std::string error;
};

}  // namespace cmkf::io
