// Subcommand registration: each room's commands live in a source of their own.
#pragma once

#include <CLI/CLI.hpp>

namespace gptpolicy::cli {

//! `protocol validate|catalog|reasons`
void add_protocol_commands(CLI::App& app);

//! `motion profile|fk|plan`
void add_motion_commands(CLI::App& app);

//! `sim render`
void add_sim_commands(CLI::App& app);

//! `run`, `check`, `view`
void add_run_commands(CLI::App& app);

//! `tasks [--json]`, `tasks references`
void add_task_commands(CLI::App& app);

//! `demo prepare` (and `demo record` through add_demo_record_command)
void add_demo_commands(CLI::App& app);

//! `demo record`, registered under `demo` by add_demo_commands
void add_demo_record_command(CLI::App& demo);

//! `demo human`, registered under `demo` by add_demo_commands
void add_demo_human_command(CLI::App& demo);

//! `eval PLAN`, `eval merge`, `report DIR`
void add_eval_commands(CLI::App& app);

//! `geometry triangulate`, `geometry check-calibration`
void add_geometry_commands(CLI::App& app);

//! `mcp`: an episode served to an MCP client
void add_mcp_command(CLI::App& app);

//! `hardware serve`: real arms behind the robot bridge
void add_hardware_command(CLI::App& app);

}  // namespace gptpolicy::cli
