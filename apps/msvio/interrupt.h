#pragma once
/// @file SIGINT/SIGTERM for the commands that write outputs over a long time (`msvio run`,
/// `msvio demo`'s run). The library installs no handler and keeps no global state: it polls a
/// stop callback (runEstimatorOnDataset's stop_requested); this is where the signal meets it.

namespace msvio::cli {

/// While alive: the first SIGINT or SIGTERM is recorded and the command stops at its next
/// check, finishing its outputs; a second one of either kind ends the process at once (the
/// default action, for a user who does not want to wait). The previous handlers come back on
/// destruction. One at a time.
class InterruptGuard {
 public:
  InterruptGuard();
  ~InterruptGuard();
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;

  /// The signal received since construction (SIGINT, SIGTERM), or 0. Safe from any thread.
  static int received();
  /// The exit status of a process ended by `signal`, as a shell reports it: 128 + signal
  /// (130 for SIGINT, 143 for SIGTERM).
  static int exitCode(int signal) { return 128 + signal; }
};

}  // namespace msvio::cli
