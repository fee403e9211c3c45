// evovox serve RUN_DIR...: the run viewer in the browser (serve/run_server.h).

#include <csignal>
#include <cstdio>
#include <string>
#include <vector>

#include "commands.h"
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
};

}  // namespace

Action register_serve_command(CLI::App& app) {
  auto args = std::make_shared<ServeArgs>();
  CLI::App* cmd = app.add_subcommand("serve", "Look at runs in the browser: fitness curves, layouts, mode shapes, robots");
  cmd->add_option("runs", args->runs, "Run directories (or directories of runs from --runs N)")->required()->check(CLI::ExistingDirectory);
  cmd->add_option("--host", args->options.host, "Address to listen on (localhost only by default)")->capture_default_str();
  cmd->add_option("--port", args->options.port, "Port (0: any free port, printed)")->check(CLI::Range(0, 65535))->capture_default_str();
  cmd->add_option("--web-root", args->web_root, "The viewer's files (default: web/ beside the program)");
  return [cmd, args]() {
    if (!cmd->parsed()) return -1;
    serve::ServeOptions options = args->options;
    for (const std::string& r : args->runs) options.run_dirs.emplace_back(r);
    options.web_root = args->web_root;
    serve::RunServer server(options);
    const int port = server.bind();
    std::printf("serving %zu run%s at http://%s:%d/ (Ctrl-C stops)\n", server.runs().size(),
                server.runs().size() == 1 ? "" : "s", options.host.c_str(), port);
    std::fflush(stdout);
    g_server = &server;
    std::signal(SIGINT, stop_server);
    std::signal(SIGTERM, stop_server);
    server.listen();
    g_server = nullptr;
    return kExitSuccess;
  };
}

}  // namespace evovox::cli
