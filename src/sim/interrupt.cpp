#include "sim/interrupt.hpp"

#include <csignal>

namespace quadbench {
namespace {

volatile std::sig_atomic_t g_signal = 0;

extern "C" void on_interrupt(int sig) {
  if (g_signal != 0) {
    // Asked twice: the user wants out now (default action: terminate).
    std::signal(sig, SIG_DFL);
    std::raise(sig);
    return;
  }
  g_signal = sig;
}

}  // namespace

int interrupt_signal() noexcept { return g_signal; }

void request_interrupt(int signal) noexcept { g_signal = signal; }
void clear_interrupt() noexcept { g_signal = 0; }

void install_interrupt_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_interrupt;
  sigemptyset(&sa.sa_mask);
  // SA_RESTART: a write or read in progress resumes instead of failing with
  // EINTR; the flag is read at the driver's next step.
  sa.sa_flags = SA_RESTART;
  ::sigaction(SIGINT, &sa, nullptr);
  ::sigaction(SIGTERM, &sa, nullptr);
}

std::string signal_name(int signal) {
  if (signal == SIGINT) return "SIGINT";
  if (signal == SIGTERM) return "SIGTERM";
  return "signal " + std::to_string(signal);
}

}  // namespace quadbench
