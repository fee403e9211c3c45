#pragma once
// The problem's options, shared by `tune` and `profile`.

#include <CLI/CLI.hpp>

#include "evovox/runs/tune_settings.h"

namespace evovox::cli {

void add_problem_options(CLI::App& command, runs::TuneSettings& settings);

// Throws InputError for a problem option given on `command` that `settings` (the command line
// merged with a --config file) make unused: --shape or --voxel-size beside a --layout or
// --envelope, --resolution or --envelope-unit without an --envelope, --profile-seed beside
// --targets, --band-modes without --avoid. Ignoring them would run another problem than asked.
void refuse_unused_problem_options(const runs::TuneSettings& settings, const CLI::App& command);

}  // namespace evovox::cli
