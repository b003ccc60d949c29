// `cmkf report DIR [--pdf]` and PDF printing through headless Chromium.
#include <fcntl.h>
#include <fmt/format.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <thread>

#include "cmkf/format/campaign_format.hpp"
#include "cmkf/format/estimate_format.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/format/output_dir.hpp"
#include "cmkf/reports/report.hpp"

extern char** environ;

namespace cmkf::reports {

namespace fs = std::filesystem;

namespace {

// file:// URL of an absolute path, percent-encoding everything but unreserved characters and
// '/' (RFC 3986, section 2.3).
std::string file_url(const fs::path& p) {
  std::string out = "file://";
  for (const char ch : fs::absolute(p).lexically_normal().string()) {
    const auto u = static_cast<unsigned char>(ch);
    if (std::isalnum(u) != 0 || ch == '-' || ch == '.' || ch == '_' || ch == '~' || ch == '/')
      out += ch;
    else
      out += fmt::format("%{:02X}", u);
  }
  return out;
}

std::string last_line(const fs::path& log) {
  std::ifstream in(log);
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  return last.empty() ? "(no output)" : last;
}

// A private temporary folder, removed when this goes out of scope.
struct TempDir {
  fs::path path;
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "cmkf-report-XXXXXX").string();
    if (::mkdtemp(tmpl.data()) == nullptr)
      throw std::runtime_error(
          fmt::format("cannot create a temporary folder: {}", std::strerror(errno)));
    path = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
};

}  // namespace

std::string print_pdf(const std::string& chromium, const fs::path& html, const fs::path& pdf,
                      double timeout_s) {
  if (!fs::exists(chromium)) return fmt::format("{} does not exist", chromium);
  if (!(timeout_s > 0.0)) return fmt::format("timeout {} s is not positive", timeout_s);
  const TempDir tmp;
  const fs::path profile = tmp.path / "profile";
  const fs::path log = tmp.path / "chromium.log";
  const fs::path partial = pdf.parent_path() / fmt::format(".{}.partial", pdf.filename().string());
  std::error_code ec;
  fs::remove(partial, ec);

  std::vector<std::string> args = {chromium,
                                   "--headless",
                                   "--no-sandbox",
                                   "--disable-gpu",
                                   "--disable-background-networking",
                                   "--no-first-run",
                                   "--disable-component-update",
                                   "--disable-sync",
                                   "--disable-extensions",
                                   "--disable-default-apps",
                                   "--no-default-browser-check",
                                   "--disable-crash-reporter",
                                   "--no-pdf-header-footer",
                                   "--user-data-dir=" + profile.string(),
                                   "--crash-dumps-dir=" + tmp.path.string(),
                                   "--print-to-pdf=" + fs::absolute(partial).string(),
                                   file_url(html)};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0600);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  // Own process group, so that Chromium's helper processes can be ended together (and only
  // they) on a timeout.
  // With no signal blocked: `cmkf` blocks SIGINT and SIGTERM in its own threads (they go to
  // its stop thread), and a spawned process would inherit that mask.
  sigset_t none;
  sigemptyset(&none);
  posix_spawnattr_setsigmask(&attr, &none);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP | POSIX_SPAWN_SETSIGMASK);
  posix_spawnattr_setpgroup(&attr, 0);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, chromium.c_str(), &actions, &attr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  if (rc != 0) return fmt::format("cannot start {}: {}", chromium, std::strerror(rc));

  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  int status = 0;
  bool timed_out = false;
  for (;;) {
    const pid_t w = ::waitpid(pid, &status, WNOHANG);
    if (w == pid) break;
    if (w < 0 && errno != EINTR) return fmt::format("waitpid failed: {}", std::strerror(errno));
    if (io::stop_pending()) {  // report.html is in place; the PDF is given up (io::stop_on_signal)
      ::kill(-pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      fs::remove(partial, ec);
      return "stopped by a signal";
    }
    if (std::chrono::steady_clock::now() > deadline) {
      timed_out = true;
      ::kill(-pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  // Helpers that outlive the browser process (crash handler) belong to its group.
  ::kill(-pid, SIGKILL);

  if (timed_out) {
    fs::remove(partial, ec);
    return fmt::format("Chromium did not finish within {} s", timeout_s);
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    fs::remove(partial, ec);
    return fmt::format("Chromium failed ({} {}): {}", WIFEXITED(status) ? "exit code" : "signal",
                       WIFEXITED(status) ? WEXITSTATUS(status) : WTERMSIG(status), last_line(log));
  }
  std::ifstream check(partial, std::ios::binary);
  char magic[5] = {};
  check.read(magic, 4);
  if (!check || std::string_view(magic, 4) != "%PDF") {
    fs::remove(partial, ec);
    return fmt::format("Chromium wrote no PDF: {}", last_line(log));
  }
  check.close();
  fs::rename(partial, pdf, ec);
  if (ec) return fmt::format("cannot move the PDF into place: {}", ec.message());
  return {};
}

io::CommandSummary run_report(const ReportCommandOptions& o) {
  if (o.dir.empty())
    throw io::InputError("<command line>", 0, "report: missing the campaign directory DIR");
  const fs::path dir(o.dir);
  const bool recording = io::is_estimate_folder(dir);
  const ReportResult r =
      recording ? write_recording_report(dir, o.report) : write_report(o.dir, o.report);
  io::CommandSummary summary;
  summary.warnings = r.warnings;
  summary.message = fmt::format("report: {}\n", r.html.string());
  if (!o.pdf) return summary;
  if (!fs::exists(o.chromium)) {
    summary.outcome = io::Outcome::BadInput;
    summary.error = fmt::format(
        "{}:0: --pdf needs Chromium, which is not installed (as root: apt-get install chromium); "
        "report.html was written",
        o.chromium);
    return summary;
  }
  const fs::path pdf = fs::path(o.dir) / "report.pdf";
  const std::string err = print_pdf(o.chromium, r.html, pdf, o.pdf_timeout_s);
  if (!err.empty() && io::stop_pending()) {
    summary.outcome = io::Outcome::Stopped;
    summary.error = fmt::format("{} was not made ({} is complete)", pdf.string(), r.html.string());
  } else if (!err.empty()) {
    summary.outcome = io::Outcome::ToolFailed;
    summary.error = fmt::format("{}:0: printing the PDF failed: {}", pdf.string(), err);
  } else {
    summary.message += fmt::format("report: {}\n", pdf.string());
  }
  return summary;
}

}  // namespace cmkf::reports
