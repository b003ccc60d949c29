#pragma once
/// @file output.hpp
/// What the `cmkf` program prints. The library prints nothing: its commands return an
/// io::CommandSummary, and this is where it becomes lines on stdout and stderr and an exit code
/// (docs/architecture.md, "Commands and the CLI"; docs/cli.md, "Exit codes").
#include <CLI/CLI.hpp>

#include <map>
#include <string>
#include <vector>

#include "cmkf/format/command_summary.hpp"
#include "cmkf/montecarlo/campaign.hpp"

namespace cmkf::cli {

/// Exit codes besides 0, io::kExitInputError (2) and io::kExitStopped (130).
inline constexpr int kExitVerdictFail = 1;
inline constexpr int kExitToolFailed = 3;  ///< a program the command called (Chromium) failed

/// Under MPI only rank 0 prints errors.
void set_reporting_rank(int rank);

/// Prints `cmkf: error: LOCATED` (control bytes of the input written as \xNN, so the error stays
/// one line) and returns io::kExitInputError.
int report(const std::string& located);

/// Prints `notes` (how the input was read: io::CommandSummary::notes, mc::Scenario::notes) as
/// `cmkf: note: ...` lines on stderr, unless `quiet`.
void print_notes(const std::vector<std::string>& notes, bool quiet);

/// Prints a command's summary (its message on stdout and its warnings on stderr unless `quiet`;
/// an error always) and returns its outcome's exit code.
int finish(const io::CommandSummary& s, bool quiet, const char* command);

/// `cmkf campaign`'s progress line, drawn over itself on stderr (CampaignOptions::progress)
/// and cleared when the runs end.
void draw_progress(const mc::CampaignProgress& p);

// Each sub-command's --quiet, held here since the library prints nothing: quiet("campaign").
class QuietFlags {
 public:
  void add(CLI::App* sub, const char* help) {
    sub->add_flag("--quiet", flags_[sub->get_name()], help);
  }
  bool operator()(const std::string& command) const {
    const auto it = flags_.find(command);
    return it != flags_.end() && it->second;
  }

 private:
  std::map<std::string, bool> flags_;  // node-based: add_flag keeps a reference to the value
};

}  // namespace cmkf::cli
