// The gptpolicy command: one subcommand per room (ARCHITECTURE.md, "Contracts").
#include <iostream>

#include "gptpolicy/cli/commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"gptpolicy: in-context robot learning with VLM agents"};
  app.require_subcommand(1);
  gptpolicy::cli::add_protocol_commands(app);
  gptpolicy::cli::add_motion_commands(app);
  gptpolicy::cli::add_sim_commands(app);
  gptpolicy::cli::add_run_commands(app);
  gptpolicy::cli::add_task_commands(app);
  gptpolicy::cli::add_demo_commands(app);
  gptpolicy::cli::add_eval_commands(app);
  gptpolicy::cli::add_geometry_commands(app);
  gptpolicy::cli::add_mcp_command(app);
  gptpolicy::cli::add_hardware_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::RuntimeError& e) {
    return e.get_exit_code();  // a command's own failure; it already printed why
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  } catch (const std::exception& e) {
    std::cerr << "gptpolicy: " << e.what() << "\n";
    return 2;
  }
  return 0;
}
