#pragma once
// What the tuning methods share in a run directory, and the run of the gradient methods
// (gradient, hybrid, lsq) beside tune_command's evolutionary run.

#include <filesystem>
#include <string>
#include <vector>

#include "evovox/core/task.h"
#include "evovox/materials/voxel_layout.h"
#include "evovox/resonance/resonance_task.h"
#include "evovox/runs/tune_settings.h"

namespace evovox::cli {

std::string format_percent(double relative);

// best_layout.json (recording its library), best.png, best_modes/*.png and best.vtu (the mode
// shapes at the default tight tolerances) of a run's resulting layout.
void write_layout_files(const std::filesystem::path& dir, const resonance::ResonanceSetup& setup, const VoxelLayout& layout);

// The per-mode table: target, achieved, error.
void print_mode_table(const std::vector<double>& targets_hz, const core::Evaluation& evaluation);

// A gradient, hybrid or lsq run in `dir` (gradient_tune.cpp).
int run_design(const runs::TuneSettings& settings, const runs::TuneProblem& problem, const std::filesystem::path& dir,
               bool resume);

}  // namespace evovox::cli
