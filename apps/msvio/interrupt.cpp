#include "interrupt.h"

#include <atomic>
#include <csignal>

#include <signal.h>

namespace msvio::cli {
namespace {

// A signal handler can only reach static storage, so this is global state — in the application,
// not the library. Lock-free, so safe in the handler.
std::atomic<int> g_received{0};
static_assert(std::atomic<int>::is_always_lock_free);
struct sigaction g_previous_int {}, g_previous_term {};

void onInterrupt(int sig) {
  g_received.store(sig);
  // Only the first signal asks politely; sigaction is async-signal-safe.
  struct sigaction dfl {};
  dfl.sa_handler = SIG_DFL;
  sigemptyset(&dfl.sa_mask);
  if (g_previous_int.sa_handler != SIG_IGN) sigaction(SIGINT, &dfl, nullptr);
  if (g_previous_term.sa_handler != SIG_IGN) sigaction(SIGTERM, &dfl, nullptr);
}

}  // namespace

InterruptGuard::InterruptGuard() {
  g_received.store(0);
  struct sigaction sa {};
  sa.sa_handler = &onInterrupt;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;  // blocking reads and writes carry on; the run loop polls the flag
  sigaction(SIGINT, &sa, &g_previous_int);
  sigaction(SIGTERM, &sa, &g_previous_term);
  // A signal the caller chose to ignore stays ignored (nohup, or SIGINT for a background job
  // of a non-interactive shell).
  if (g_previous_int.sa_handler == SIG_IGN) sigaction(SIGINT, &g_previous_int, nullptr);
  if (g_previous_term.sa_handler == SIG_IGN) sigaction(SIGTERM, &g_previous_term, nullptr);
}

InterruptGuard::~InterruptGuard() {
  sigaction(SIGINT, &g_previous_int, nullptr);
  sigaction(SIGTERM, &g_previous_term, nullptr);
}

int InterruptGuard::received() { return g_received.load(); }

}  // namespace msvio::cli
