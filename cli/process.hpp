#pragma once
/// @file process.hpp
/// What the `cmkf` process sets up around a command: glibc's allocator thresholds, the default
/// worker count, and who takes SIGINT and SIGTERM (docs/robustness.md, "Signals").
#include <atomic>

namespace cmkf::cli {

/// Fixed glibc malloc thresholds (4 MiB), unless the environment sets its own.
void tune_allocator();

/// The default worker count of `cmkf campaign`: this process's CPUs (its affinity mask) shared
/// among the MPI ranks on this node.
int default_threads();

/// Blocks SIGINT and SIGTERM in this thread (and every thread it starts): the first line of main.
void hold_stop_signals();
/// Unblocks them (under MPI, where the launcher's signals end every rank).
void release_stop_signals();

/// Starts the thread that takes SIGINT and SIGTERM: it sets interrupted(), then calls
/// io::stop_on_signal, which removes outputs not yet complete and ends the process before the
/// command's first commit, or returns after it.
void stop_cleanly_on_signal();

/// True once a stop signal arrived (a campaign polls it within its runs).
const std::atomic<bool>& interrupted();

}  // namespace cmkf::cli
