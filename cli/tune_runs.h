#pragma once
// What the tuning methods share in a run directory, and the run of the gradient methods
// (gradient, hybrid, lsq) beside tune_command's evolutionary run.

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "evovox/core/task.h"
#include "evovox/gradient/gradient_design.h"
#include "evovox/materials/voxel_layout.h"
#include "evovox/resonance/resonance_task.h"
#include "evovox/runs/distributed_evaluation.h"
#include "evovox/runs/tune_settings.h"
#include "evovox/runs/run_directory.h"
#include "evovox/runs/tune_settings.h"

namespace evovox::cli {

std::string format_percent(double relative);

// Writes config.json and, with --envelope, the voxelised part (envelope.json). Called once the
// checkpoint (if any) was accepted, so a refused resume leaves the directory as it was.
void record_run_config(const std::filesystem::path& dir, const runs::TuneSettings& settings,
                       const resonance::ResonanceSetup& setup);

// best_layout.json (recording its library), best.png, best_modes/*.png and best.vtu (the mode
// shapes at the default tight tolerances) of a run's resulting layout.
void write_layout_files(const std::filesystem::path& dir, const resonance::ResonanceSetup& setup, const VoxelLayout& layout);

// The per-mode table: target, achieved, error, and, when `graded_errors` holds one per mode, the
// continuous optimum's error beside it.
void print_mode_table(const std::vector<double>& targets_hz, const core::Evaluation& evaluation,
                      const std::vector<double>& graded_errors = {});

// What a gradient run tells about the targets: the best continuous optimum over the starts, the
// loss lost by making it printable, the modes whose error at the continuous optimum exceeds
// `reach_tolerance` (out of reach even with graded materials), targets outside the all-soft ..
// all-stiff range, and the printable layout against the limits and bands (`limits`, from
// ResonanceTask::limits_report; `modes_in_avoided_bands` lists its modes inside a band).
nlohmann::json reachability_report(const resonance::ResonanceTask& task, const gradient::GradientSummary& summary,
                                   const std::vector<std::string>& bound_warnings, double reach_tolerance = 0.005);

// The problem's warnings on stderr: targets outside the library's range, targets inside a band.
void print_warnings(const runs::TuneProblem& problem);

// The limits and bands of a limits report, one line each, when the run has any: stiff fraction
// and mass against their limits, each band clear (and of which mode it is nearest) or the modes
// inside it.
void print_limits(const nlohmann::json& limits);
// A warning on stderr (also under --quiet) when the result of the run in `dir` breaks a limit or
// a band: a script that keeps only the files must not take such a layout for a feasible one.
void warn_if_limits_broken(const std::filesystem::path& dir, const nlohmann::json& limits);

// A gradient, hybrid or lsq run in `dir` (gradient_tune.cpp).
// With `remote`, its evaluations and starts are shared with the worker ranks.
int run_design(const runs::TuneSettings& settings, const runs::TuneProblem& problem, const std::filesystem::path& dir,
               bool resume, runs::RankWorkers* remote = nullptr);

}  // namespace evovox::cli
