#pragma once
// Each sub-command registers its options on the application and returns the action to run.

#include <functional>

#include <CLI/CLI.hpp>

namespace evovox::cli {

// Exit codes shared by every command.
inline constexpr int kExitSuccess = 0;
inline constexpr int kExitComputationFailed = 1;
inline constexpr int kExitBadUsage = 2;

using Action = std::function<int()>;

// `body`'s exit code, with an error it throws reported as main reports it (input: exit 2;
// computation: exit 1) instead of ending the process: for one run of several across MPI ranks,
// which must all reach the end of the run queue together.
int run_catching_errors(const std::function<int()>& body);

Action register_modes_command(CLI::App& app);
Action register_tune_command(CLI::App& app);
Action register_profile_command(CLI::App& app);
Action register_stats_command(CLI::App& app);
Action register_export_command(CLI::App& app);
Action register_voxelize_command(CLI::App& app);
Action register_robot_command(CLI::App& app);
Action register_simulate_command(CLI::App& app);
Action register_calibrate_command(CLI::App& app);
Action register_modal_fit_command(CLI::App& app);
Action register_serve_command(CLI::App& app);
Action register_report_command(CLI::App& app);

}  // namespace evovox::cli
