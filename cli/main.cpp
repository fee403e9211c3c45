// evovox: evolutionary design of multi-material voxel structures.

#include <iostream>
#include <memory>

#include "commands.h"
#include "unknown_options.h"
#include "evovox/cluster/job.h"
#include "evovox/materials/input_error.h"

int main(int argc, char** argv) {
  // One process, or one rank of an MPI job (mpirun / srun): see docs/cluster.md.
  std::unique_ptr<evovox::cluster::Job> job;
  try {
    job = std::make_unique<evovox::cluster::Job>(&argc, &argv);
  } catch (const std::exception& e) {
    std::cerr << "evovox: error: " << e.what() << "\n";
    return evovox::cli::kExitComputationFailed;
  }
  CLI::App app{"evovox: design multi-material voxel structures (modal FEM; CPPN-NEAT and gradient design)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "evovox 0.1.0");
  const evovox::cli::Action modes = evovox::cli::register_modes_command(app);
  const evovox::cli::Action tune = evovox::cli::register_tune_command(app);
  const evovox::cli::Action profile = evovox::cli::register_profile_command(app);
  const evovox::cli::Action stats = evovox::cli::register_stats_command(app);
  const evovox::cli::Action exporter = evovox::cli::register_export_command(app);
  const evovox::cli::Action voxelize = evovox::cli::register_voxelize_command(app);
  const evovox::cli::Action robot = evovox::cli::register_robot_command(app);
  const evovox::cli::Action simulate = evovox::cli::register_simulate_command(app);
  const evovox::cli::Action calibrate = evovox::cli::register_calibrate_command(app);
  const evovox::cli::Action modal_fit = evovox::cli::register_modal_fit_command(app);
  const evovox::cli::Action serve = evovox::cli::register_serve_command(app);
  const evovox::cli::Action report = evovox::cli::register_report_command(app);
  if (const auto unknown = evovox::cli::unknown_long_option(app, argc, argv)) {
    std::cerr << "evovox: error: " << *unknown << "\n";
    return evovox::cli::kExitBadUsage;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ExtrasError& e) {
    if (const auto hint = evovox::cli::value_after_flag(app, argc, argv, app.remaining(true))) {
      std::cerr << "evovox: error: " << *hint << "\n";
    } else {
      app.exit(e);
    }
    return evovox::cli::kExitBadUsage;
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return evovox::cli::kExitBadUsage;
  }
  // Under mpirun only tune and robot share work between ranks; every other command runs once,
  // on rank 0, so that ranks do not write the same files.
  if (job->distributed() && job->rank() != 0 && !app.got_subcommand("tune") && !app.got_subcommand("robot")) {
    return evovox::cli::kExitSuccess;
  }
  try {
    if (app.got_subcommand("modes")) return modes();
    if (app.got_subcommand("tune")) return tune();
    if (app.got_subcommand("profile")) return profile();
    if (app.got_subcommand("stats")) return stats();
    if (app.got_subcommand("export")) return exporter();
    if (app.got_subcommand("voxelize")) return voxelize();
    if (app.got_subcommand("robot")) return robot();
    if (app.got_subcommand("simulate")) return simulate();
    if (app.got_subcommand("calibrate")) return calibrate();
    if (app.got_subcommand("modal-fit")) return modal_fit();
    if (app.got_subcommand("serve")) return serve();
    if (app.got_subcommand("report")) return report();
  } catch (const evovox::InputError& e) {
    std::cerr << "evovox: error: " << e.what() << "\n";
    return evovox::cli::kExitBadUsage;
  } catch (const std::exception& e) {
    // Numerical failures that end a command; files already written stay as they are.
    std::cerr << "evovox: computation failed: " << e.what() << "\n";
    return evovox::cli::kExitComputationFailed;
  }
  return evovox::cli::kExitBadUsage;
}
