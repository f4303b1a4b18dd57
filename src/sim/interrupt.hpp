// Interruption (issue 11): SIGINT/SIGTERM set a flag that the driver reads
// where it checks its budgets (after every step), so a run stops at its next
// step and keeps what it computed (status `interrupted`).  The handler only
// stores to a volatile sig_atomic_t (async-signal-safe: POSIX.1-2017
// §2.4.3); a second signal while the first is pending restores the default
// action and re-raises it, so a stuck child process can still be killed.
#pragma once

#include <string>

namespace quadbench {

// The signal that asked for the stop, or 0.
int interrupt_signal() noexcept;
inline bool interrupt_requested() noexcept { return interrupt_signal() != 0; }

// Installs the handlers for SIGINT and SIGTERM (the command line calls this
// once, before any work).  Library users that do not call it never see an
// interruption.
void install_interrupt_handlers();

// What a handler does, callable from tests; clear_interrupt() resets it.
void request_interrupt(int signal) noexcept;
void clear_interrupt() noexcept;

// "SIGINT", "SIGTERM" or "signal N".
std::string signal_name(int signal);

// The shell's convention for a process ended by `signal`: 128 + signal
// (130 for SIGINT, 143 for SIGTERM).
inline int interrupted_exit_status(int signal) noexcept { return 128 + signal; }

}  // namespace quadbench
