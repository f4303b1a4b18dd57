// quadbench command line: one subcommand per file (src/app/cmd_*.cpp).
// Exit status: 0 success, 2 bad input (nothing written), 3 a run that failed
// (partial results kept, marked incomplete), 130/143 stopped by SIGINT/
// SIGTERM (what was computed written, marked interrupted), 1 an internal
// error.
#include "app/cli.hpp"
#include "sim/interrupt.hpp"

#include <iostream>

int main(int argc, char** argv) {
  using namespace quadbench::cli;
  CLI::App app{"quadbench: a benchmark for aggressive quadrotor flight (closed-loop control and ODE "
               "integrators on SO(3))"};
  app.require_subcommand(1);
  int status = kExitOk;
  add_run_command(app, status);
  add_list_command(app, status);
  add_compare_command(app, status);
  add_reproduce_command(app, status);
  add_lyapunov_command(app, status);
  add_sweep_command(app, status);
  add_schema_command(app, status);
  quadbench::install_interrupt_handlers();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kExitOk : kExitBadInput;
  } catch (const Exit& e) {
    if (!e.message.empty()) std::cerr << "quadbench: " << e.message << "\n";
    return e.status;
  } catch (const std::exception& e) {
    std::cerr << "quadbench: internal error: " << e.what() << "\n";
    return 1;
  }
  return status;
}
