// evovox profile: a target frequency profile as generated for tuning (section 7.3.4), with the
// all-soft and all-stiff bounds it is drawn between; with --check FILE, how far a target file
// can be reached, from a short gradient design, before a long run is spent on it.

#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "evovox/core/evaluation_pool.h"
#include "evovox/gradient/gradient_design.h"
#include "evovox/runs/tune_settings.h"
#include "option_use.h"
#include "tune_options.h"
#include "tune_runs.h"

namespace evovox::cli {
namespace {

struct CheckSettings {
  std::string file;
  long budget = 600;
  int starts = 2;
  int threads = 0;
};

int run_check(const runs::TuneSettings& settings, const CheckSettings& check, bool json_output) {
  // 1. The problem with the file's targets, and a short gradient design on it.
  runs::TuneSettings s = settings;
  s.targets = check.file;
  s.method = runs::TuneMethod::kGradient;
  s.budget = check.budget;
  s.starts = check.starts;
  {
    std::string error;  // the design's own limits, in this command's option names
    if (!s.gradient_options().IsValid(&error)) {
      throw InputError("--check-budget " + std::to_string(check.budget) + " with --check-starts " +
                       std::to_string(check.starts) + ": " + error);
    }
  }
  const runs::TuneProblem problem = runs::build_problem(s);
  core::EvaluationPool pool(*problem.task, check.threads);
  gradient::GradientDesign design(*problem.task, pool, problem.gradient);
  const gradient::GradientSummary summary = design.run();
  if (summary.termination == gradient::Termination::kFailed) {
    std::fprintf(stderr, "evovox: the check failed: %s\n", summary.message.c_str());
    return kExitComputationFailed;
  }
  // 2. The report.
  nlohmann::json report = reachability_report(*problem.task, summary, problem.warnings);
  report["targets_hz"] = problem.task->setup().targets_hz;
  report["soft_hz"] = problem.bounds.soft_hz;
  report["stiff_hz"] = problem.bounds.stiff_hz;
  report["printable_objectives"] =
      core::named_values(problem.task->description().objectives, summary.final_evaluation.objectives);
  report["modal_solves"] = summary.solves;
  report["seconds"] = summary.seconds;
  if (json_output) {
    std::cout << report.dump(2) << "\n";
    return kExitSuccess;
  }
  std::printf("check of %s: %ld modal solves, %.1f s\n", check.file.c_str(), summary.solves, summary.seconds);
  std::printf("%4s  %14s  %14s  %14s  %12s  %12s\n", "mode", "all soft (Hz)", "target (Hz)", "all stiff (Hz)",
              "graded err", "printable err");
  const auto& targets = problem.task->setup().targets_hz;
  for (std::size_t i = 0; i < targets.size(); ++i) {
    std::printf("%4zu  %14.3f  %14.3f  %14.3f  %12s  %12s\n", i + 1, problem.bounds.soft_hz[i], targets[i],
                problem.bounds.stiff_hz[i], format_percent(summary.continuous_objectives[i]).c_str(),
                format_percent(summary.final_evaluation.objectives[i]).c_str());
  }
  std::printf("weighted squared error: graded materials %.6g, printable %.6g\n", summary.best_continuous_loss,
              summary.final_loss);
  const auto& out = report["modes_out_of_reach"];
  if (out.empty()) {
    std::printf("every mode within %s with graded materials\n", format_percent(report["reach_tolerance"]).c_str());
  } else {
    std::printf("out of reach (error above %s even with graded materials): modes %s\n",
                format_percent(report["reach_tolerance"]).c_str(), out.dump().c_str());
  }
  print_limits(report["limits"]);
  print_warnings(problem);
  return kExitSuccess;
}

}  // namespace

Action register_profile_command(CLI::App& app) {
  auto settings = std::make_shared<runs::TuneSettings>();
  auto check = std::make_shared<CheckSettings>();
  auto json_output = std::make_shared<bool>(false);
  CLI::App* cmd = app.add_subcommand("profile", "Print a generated target profile and the all-soft / all-stiff bounds, "
                                                "or check how far a target file can be reached");
  add_problem_options(*cmd, *settings);
  cmd->add_option("--check", check->file,
                  "Target file to check: a short gradient design reports the reachable error per mode, the modes out "
                  "of reach and what printing costs")
      ->check(CLI::ExistingFile);
  cmd->add_option("--check-budget", check->budget, "Modal solves for --check")
      ->check(CLI::Range(10L, 1000000L))
      ->capture_default_str();
  cmd->add_option("--check-starts", check->starts, "Starts for --check")->check(CLI::Range(1, 100))->capture_default_str();
  cmd->add_option("--threads", check->threads, "Threads for --check (0 = all cores)")->check(CLI::Range(0, 1024));
  cmd->add_flag("--json", *json_output, "Machine-readable output");
  return [settings, check, json_output, cmd]() {
    refuse_unused_problem_options(*settings, *cmd);
    refuse_if_given(*cmd, {"--targets"}, !check->file.empty(),
                    "--check " + check->file + " gives the targets to check; give one of them");
    refuse_if_given(*cmd, {"--check-budget", "--check-starts", "--threads"}, check->file.empty(),
                    "sets the design of --check, which is not given");
    refuse_if_given(*cmd, {"--decoder", "--inputs"}, true,
                    "sets CPPN-NEAT's layouts; profile prints targets and bounds, and --check designs with the gradient "
                    "method");
    refuse_if_given(*cmd, {"--weights", "--match", "--match-reference", "--max-stiff-fraction", "--max-mass", "--band-modes"},
                    check->file.empty(), "applies to the design of --check FILE, which is not given");
    if (!check->file.empty()) return run_check(*settings, *check, *json_output);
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
    print_warnings(problem);
    return kExitSuccess;
  };
}

}  // namespace evovox::cli
