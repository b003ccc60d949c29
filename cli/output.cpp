// What the `cmkf` program prints (output.hpp).
#include "output.hpp"

#include <fmt/format.h>

#include <cmath>
#include <cstdio>

#include "cmkf/format/input_error.hpp"

namespace cmkf::cli {

namespace {

int g_rank = 0;  // MPI rank: only rank 0 reports errors

// The message as one printable line: a NUL, newline or other control byte from the input
// (a key, a file name, a --set value) is written as \xNN, so nothing is cut or split.
std::string one_line(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (const char ch : text) {
    const auto b = static_cast<unsigned char>(ch);
    if (b < 0x20 || b == 0x7f) {
      out += fmt::format("\\x{:02x}", b);
    } else {
      out.push_back(ch);
    }
  }
  return out;
}

std::string hms(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  const auto t = static_cast<long long>(s + 0.5);
  return t >= 3600 ? fmt::format("{}:{:02d}:{:02d}", t / 3600, (t / 60) % 60, t % 60)
                   : fmt::format("{}:{:02d}", t / 60, t % 60);
}

}  // namespace

void set_reporting_rank(int rank) { g_rank = rank; }

int report(const std::string& located) {
  if (g_rank == 0) std::fprintf(stderr, "cmkf: error: %s\n", one_line(located).c_str());
  return cmkf::io::kExitInputError;
}

void print_notes(const std::vector<std::string>& notes, bool quiet) {
  if (quiet) return;
  for (const auto& n : notes) std::fprintf(stderr, "cmkf: note: %s\n", n.c_str());
}

int finish(const cmkf::io::CommandSummary& s, bool quiet, const char* command) {
  print_notes(s.notes, quiet);
  if (!quiet) {
    for (const auto& w : s.warnings)
      std::fprintf(stderr, "cmkf %s: warning: %s\n", command, w.c_str());
    std::fputs(s.message.c_str(), stdout);
    std::fflush(stdout);
  }
  switch (s.outcome) {
    case cmkf::io::Outcome::Done:
      return 0;
    case cmkf::io::Outcome::VerdictFail:
      return kExitVerdictFail;
    case cmkf::io::Outcome::BadInput:
      return report(s.error);
    case cmkf::io::Outcome::Stopped:
      std::fprintf(stderr, "cmkf: interrupted: %s\n", s.error.c_str());
      return cmkf::io::kExitStopped;
    case cmkf::io::Outcome::ToolFailed:
      std::fprintf(stderr, "cmkf: error: %s\n", s.error.c_str());
      return kExitToolFailed;
  }
  return kExitToolFailed;
}

void draw_progress(const cmkf::mc::CampaignProgress& p) {
  if (p.finished) {
    std::fputs("\r\033[K", stderr);
  } else {
    std::fprintf(stderr, "\r\033[Kcampaign: %lld/%lld runs, %.3g run-steps/s, ETA %s",
                 static_cast<long long>(p.runs_done), static_cast<long long>(p.runs_total),
                 p.run_steps_per_second, hms(p.seconds_left).c_str());
  }
  std::fflush(stderr);
}

}  // namespace cmkf::cli
