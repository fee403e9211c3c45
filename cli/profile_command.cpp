// evovox profile: a target frequency profile as generated for tuning (section 7.3.4), with the
// all-soft and all-stiff bounds it is drawn between.

#include <cstdio>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "evovox/runs/tune_settings.h"
#include "tune_options.h"

namespace evovox::cli {

Action register_profile_command(CLI::App& app) {
  auto settings = std::make_shared<runs::TuneSettings>();
  auto json_output = std::make_shared<bool>(false);
  CLI::App* cmd = app.add_subcommand("profile", "Print a generated target profile and the all-soft / all-stiff bounds");
  add_problem_options(*cmd, *settings);
  cmd->add_flag("--json", *json_output, "Machine-readable output");
  return [settings, json_output]() {
    const runs::TuneProblem problem = runs::build_problem(*settings);
    const auto& targets = problem.task->setup().targets_hz;
    if (*json_output) {
      nlohmann::json doc;
      doc["soft_hz"] = problem.bounds.soft_hz;
      doc["stiff_hz"] = problem.bounds.stiff_hz;
      doc["targets_hz"] = targets;
      doc["profile_seed"] = settings->profile_seed;
      std::cout << doc.dump(2) << "\n";
    } else {
      std::printf("%4s  %14s  %14s  %14s\n", "mode", "all soft (Hz)", "target (Hz)", "all stiff (Hz)");
      for (std::size_t i = 0; i < targets.size(); ++i) {
        std::printf("%4zu  %14.3f  %14.3f  %14.3f\n", i + 1, problem.bounds.soft_hz[i], targets[i], problem.bounds.stiff_hz[i]);
      }
    }
    for (const std::string& w : problem.warnings) std::fprintf(stderr, "evovox: warning: %s\n", w.c_str());
    return kExitSuccess;
  };
}

}  // namespace evovox::cli
