// evovox serve RUN_DIR...: the run viewer in the browser (serve/run_server.h).

#include <csignal>
#include <cstdio>
#include <string>
#include <vector>

#include "commands.h"
#include "option_use.h"
#include "serve_designs.h"

#include <nlohmann/json.hpp>

#include "evovox/materials/atomic_file.h"
#include "evovox/locomotion/locomotion_task.h"
#include "evovox/materials/material_library.h"
#include "evovox/materials/voxel_layout.h"
#include "evovox/serve/run_server.h"

namespace evovox::cli {

namespace {

serve::RunServer* g_server = nullptr;

// Ctrl-C or a TERM ends the server cleanly (httplib's stop() only flags the accept loop).
void stop_server(int) {
  if (g_server) g_server->stop();
}

struct ServeArgs {
  std::vector<std::string> runs;
  serve::ServeOptions options;
  std::string web_root;
  std::string session;
  std::string grid;
};

}  // namespace

Action register_serve_command(CLI::App& app) {
  auto args = std::make_shared<ServeArgs>();
  CLI::App* cmd = app.add_subcommand("serve", "Look at runs in the browser: fitness curves, layouts, mode shapes, robots");
  cmd->add_option("runs", args->runs, "Run directories (or directories of runs from --runs N)")->check(CLI::ExistingDirectory);
  cmd->add_option("--host", args->options.host, "Address to listen on (localhost only by default)")->capture_default_str();
  cmd->add_option("--port", args->options.port, "Port (0: any free port, printed)")->check(CLI::Range(0, 65535))->capture_default_str();
  cmd->add_option("--web-root", args->web_root, "The viewer's files (default: web/ beside the program)");
  cmd->add_option("--interactive", args->session,
                  "Interactive evolution (chapter 8) in this session directory, at /interactive (resumed if it holds one)");
  auto& session = args->options.session;
  cmd->add_option("--goal", session.goal, "Interactive: what to design (goal-directed, 8.6.3); empty: open-ended");
  cmd->add_option("--designs", session.designs, "Interactive: designs per iteration (3 x 5 in the seed)")
      ->check(CLI::Range(2, 100))
      ->capture_default_str();
  cmd->add_option("--kind", session.kind,
                  "Interactive: shapes (chapter 8's objects), robots (pick walking robots by their gait) or beams (pick "
                  "chapter 7's beams by their mode shapes)")
      ->check(CLI::IsMember({"shapes", "robots", "beams"}))
      ->capture_default_str();
  cmd->add_option("--grid", args->grid, "Interactive: the design space NXxNYxNZ (default 12x12x12; robots 5x5x5; beams 40x10x1)");
  cmd->add_option("--seed", session.seed, "Interactive: random seed of the first run")->capture_default_str();
  cmd->add_option("--dwell", session.dwell_limit_s, "Interactive: looking time (s) that ends an iteration")
      ->check(CLI::Range(0.01, 60.0))
      ->capture_default_str();
  return [cmd, args]() {
    if (!cmd->parsed()) return -1;
    refuse_if_given(*cmd, {"--goal", "--designs", "--kind", "--grid", "--seed", "--dwell"}, args->session.empty(),
                    "sets the interactive session of --interactive DIR, which is not given");
    if (!args->session.empty()) {
      if (const auto recorded = interactive::Session::recorded_options(args->session)) {
        // A resumed session keeps the settings it was started with: another one asked for is refused.
        const interactive::SessionOptions& given = args->options.session;
        const auto refuse_other = [&](const char* option, bool differs, const std::string& value) {
          refuse_if_given(*cmd, {option}, differs,
                          "the session in " + args->session + " was started with " + value +
                              " and resumes with its own settings; start a new one in another directory");
        };
        const std::string g = std::to_string(recorded->grid.nx) + "x" + std::to_string(recorded->grid.ny) + "x" +
                              std::to_string(recorded->grid.nz);
        refuse_other("--kind", given.kind != recorded->kind, recorded->kind);
        refuse_other("--designs", given.designs != recorded->designs, std::to_string(recorded->designs) + " designs");
        refuse_other("--goal", given.goal != recorded->goal, "the goal '" + recorded->goal + "'");
        refuse_other("--seed", given.seed != recorded->seed, "seed " + std::to_string(recorded->seed));
        refuse_other("--dwell", given.dwell_limit_s != recorded->dwell_limit_s,
                     "a dwell of " + nlohmann::json(recorded->dwell_limit_s).dump() + " s");
        refuse_other("--grid", !args->grid.empty() && !(parse_grid_size(args->grid, "--grid") == recorded->grid), "grid " + g);
      }
    }
    serve::ServeOptions options = args->options;
    for (const std::string& r : args->runs) options.run_dirs.emplace_back(r);
    options.web_root = args->web_root;
    if (!args->session.empty()) {
      options.session_dir = args->session;
      const std::string& kind = options.session.kind;
      const char* grid = kind == "robots" ? "5x5x5" : kind == "beams" ? "40x10x1" : "12x12x12";
      options.session.grid = parse_grid_size(args->grid.empty() ? grid : args->grid, "--grid");
      if (kind == "robots") options.session.voxel_size_m = 0.01;  // evosoro's and `evovox robot`'s
      if (kind == "beams") options.session.voxel_size_m = 0.001;  // `evovox tune`'s
      // A session resumed from its directory keeps its recorded kind, so every kind is wired.
      // Robots on the grid: a short gait (0.3 s settling, 4 cycles, 20 frames/s) so 15 take
      // seconds; their closer look: the locomotion task's whole evaluation at 30 frames/s.
      auto robots = std::make_shared<const MaterialLibrary>(MaterialLibrary::builtin("soft-robot"));
      options.describers["robots"] = [robots](const VoxelLayout& l) { return robot_gait(l, *robots, 0.3, 4, 0.05); };
      options.detail_describers["robots"] = [robots](const VoxelLayout& l) {
        const locomotion::LocomotionOptions task;
        return robot_gait(l, *robots, task.settle_time_s, task.actuation_cycles, 1.0 / 30.0);
      };
      // Beams: three modes on the grid, ten in the closer look (chapter 7's count).
      auto beams = std::make_shared<const MaterialLibrary>(MaterialLibrary::builtin("paper-two"));
      options.describers["beams"] = [beams](const VoxelLayout& l) { return beam_modes(l, *beams, 3); };
      options.detail_describers["beams"] = [beams](const VoxelLayout& l) { return beam_modes(l, *beams, 10); };
      options.exporter = export_design;
    }
    serve::RunServer server(options);
    const int port = server.bind();
    std::printf("serving %zu run%s at http://%s:%d/ (Ctrl-C stops)\n", server.runs().size(),
                server.runs().size() == 1 ? "" : "s", options.host.c_str(), port);
    if (options.session_dir) {
      std::printf("interactive evolution at http://%s:%d/interactive (session %s)\n", options.host.c_str(), port,
                  options.session_dir->c_str());
    }
    std::fflush(stdout);
    g_server = &server;
    std::signal(SIGINT, stop_server);
    std::signal(SIGTERM, stop_server);
    server.listen();
    g_server = nullptr;
    return kExitSuccess;
  };
}

Action register_report_command(CLI::App& app) {
  struct ReportArgs {
    std::vector<std::string> runs;
    std::string html;
    std::string web_root;
  };
  auto args = std::make_shared<ReportArgs>();
  CLI::App* cmd = app.add_subcommand("report", "One self-contained HTML page of runs (the viewer of `evovox serve`, no server needed)");
  cmd->add_option("runs", args->runs, "Run directories (or directories of runs)")->required()->check(CLI::ExistingDirectory);
  cmd->add_option("--html", args->html, "The page to write")->required();
  cmd->add_option("--web-root", args->web_root, "The viewer's files (default: web/ beside the program)");
  return [cmd, args]() {
    if (!cmd->parsed()) return -1;
    serve::ServeOptions options;
    for (const std::string& r : args->runs) options.run_dirs.emplace_back(r);
    options.web_root = args->web_root;
    prepare_output_file(args->html, "--html");
    const serve::RunServer server(options);
    serve::write_report(server, args->html);
    std::printf("report: %s (%zu run%s)\n", args->html.c_str(), server.runs().size(), server.runs().size() == 1 ? "" : "s");
    return kExitSuccess;
  };
}

}  // namespace evovox::cli
