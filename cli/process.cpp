// The process around a command: allocator settings, worker count, signals (process.hpp).
#include "process.hpp"

#include <sched.h>
#include <signal.h>
#include <unistd.h>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include <algorithm>
#include <cstdlib>
#include <thread>

#include "cmkf/format/output_dir.hpp"

namespace cmkf::cli {

namespace {

// Set by the stop thread (stop_cleanly_on_signal) at SIGINT or SIGTERM, before it calls
// io::stop_on_signal. A campaign polls it within its runs and stops with its checkpoints
// intact; the commands a campaign runs after its commit (verify, report) are not begun once
// it is set.
std::atomic<bool> g_interrupted{false};

}  // namespace

const std::atomic<bool>& interrupted() { return g_interrupted; }

// Fixed glibc malloc thresholds: a block of 4 MiB or more is mapped on its own and returned when
// freed, and a heap whose free top passes 4 MiB is trimmed. By default glibc raises both after
// the first large free (up to 32 and 64 MiB), and the megabyte blobs a campaign's workers free
// then stay resident in their arenas, a third of a 1000-run campaign's peak memory
// (docs/architecture.md, "Memory"). 1 MiB measured slower (strings growing past it are copied
// by mmap); 4 MiB costs no time. An explicit MALLOC_MMAP_THRESHOLD_ / MALLOC_TRIM_THRESHOLD_
// in the environment is left to rule.
void tune_allocator() {
#if defined(__GLIBC__)
  constexpr int kThreshold = 4 << 20;
  if (std::getenv("MALLOC_MMAP_THRESHOLD_") == nullptr) mallopt(M_MMAP_THRESHOLD, kThreshold);
  if (std::getenv("MALLOC_TRIM_THRESHOLD_") == nullptr) mallopt(M_TRIM_THRESHOLD, kThreshold);
#endif
}

// The default worker count of `cmkf campaign`: the CPUs this process may run on (its affinity
// mask, as `nproc` counts them: a batch job's cpuset, not the whole node), shared among the MPI
// ranks on this node. Results do not depend on it (docs/cli.md, "Monte Carlo campaigns":
// exactness).
int default_threads() {
  int cpus = 0;
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) == 0) cpus = CPU_COUNT(&set);
  if (cpus < 1) cpus = static_cast<int>(std::thread::hardware_concurrency());
  int local_ranks = 1;
  for (const char* v : {"OMPI_COMM_WORLD_LOCAL_SIZE", "MPI_LOCALNRANKS"})
    if (const char* n = std::getenv(v); n != nullptr && std::atoi(n) > 0) {
      local_ranks = std::atoi(n);
      break;
    }
  return std::max(1, cpus / local_ranks);
}

static sigset_t stop_signals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  return set;
}

// Blocked from the first line of main, so that a signal sent while the command starts is held
// (not the default action, which would end the process without a word) until the command
// decides who takes it: the stop thread, or the campaign's handler (then unblocked).
void hold_stop_signals() {
  const sigset_t set = stop_signals();
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
}
void release_stop_signals() {
  const sigset_t set = stop_signals();
  pthread_sigmask(SIG_UNBLOCK, &set, nullptr);
}

// Every command outside MPI: SIGINT and SIGTERM are taken by a thread of their own, blocked in
// every other thread (the mask is set before any other thread starts and is inherited), from
// before the command reads its first input. Before the command puts an output in place, a stop
// ends it with one line, exit code 130 and the folders as they were; after, the command
// completes its outputs and ends with its own exit code (io::stop_on_signal;
// docs/robustness.md, "Signals"). A campaign's computation takes the stop itself
// (io::StopsTakenByWork): g_interrupted ends its runs within milliseconds, its checkpoints
// kept. The thread keeps taking signals, so that a second one is not left pending either (it
// ends the process at once).
void stop_cleanly_on_signal() {
  const sigset_t set = stop_signals();
  std::thread([set] {
    for (;;) {
      int sig = 0;
      sigwait(&set, &sig);
      g_interrupted.store(true);
      cmkf::io::stop_on_signal(sig == SIGTERM
                                   ? "cmkf: terminated: outputs not yet complete were removed"
                                   : "cmkf: interrupted: outputs not yet complete were removed");
    }
  }).detach();
}

}  // namespace cmkf::cli
